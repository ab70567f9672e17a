#include "near_follower.h"

#include <algorithm>

#include "absl/time/clock.h"
#include "actioncache/cache/replica.h"
#include "actioncache/cache_proto/proto_convert.h"
#include "actioncache/client/channel.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/status.h"

namespace actioncache::client {

NearFollower::NearFollower(const NearCacheOptions& options,
                           NearReplica* replica)
    : options_(options),
      replica_(replica),
      stub_(v1::CacheService::NewStub(MakeChannel(options.remote.channel))),
      thread_([this] { Run(); }) {}

NearFollower::~NearFollower() { Stop(); }

void NearFollower::Stop() {
  if (!stop_.HasBeenNotified()) stop_.Notify();
  {
    absl::MutexLock lock(&mu_);
    if (stream_ != nullptr) stream_->TryCancel();
  }
  if (thread_.joinable()) thread_.join();
}

void NearFollower::Watchdog(absl::Time now) {
  absl::MutexLock lock(&mu_);
  if (stream_ != nullptr && now - last_message_ > 3 * cache::kReplicaHeartbeat) {
    stream_->TryCancel();
  }
}

int64_t NearFollower::reconnects() const {
  absl::MutexLock lock(&mu_);
  return reconnects_;
}

void NearFollower::Run() {
  absl::Duration backoff = options_.reconnect_min;
  while (!stop_.HasBeenNotified()) {
    const int64_t snapshots = replica_->snapshots();
    const cache::ChangeCursor before = replica_->cursor();
    FollowOnce().IgnoreError();  // the replica's status says how it went
    const bool progressed = replica_->snapshots() != snapshots ||
                            replica_->cursor().sequence != before.sequence;
    backoff = progressed ? options_.reconnect_min
                         : std::min(2 * backoff, options_.reconnect_max);
    {
      absl::MutexLock lock(&mu_);
      ++reconnects_;
    }
    stop_.WaitForNotificationWithTimeout(backoff);
  }
}

absl::Status NearFollower::FetchLayout() {
  grpc::ClientContext ctx;
  ctx.set_deadline(absl::ToChronoTime(absl::Now() + options_.remote.timeout));
  v1::GetNamespaceRequest req;
  req.set_name(options_.ns);
  v1::Namespace resp;
  RETURN_IF_ERROR(rpc::FromGrpcStatus(stub_->GetNamespace(&ctx, req, &resp)));
  ASSIGN_OR_RETURN(cache::NamespaceInfo info, cache_proto::FromProto(resp));
  replica_->SetLayout(info.config.key_dim, info.config.ValueSize(),
                      info.config.key_space_fingerprint);
  return absl::OkStatus();
}

absl::Status NearFollower::FollowOnce() {
  RETURN_IF_ERROR(FetchLayout());
  grpc::ClientContext ctx;
  {
    absl::MutexLock lock(&mu_);
    if (stop_.HasBeenNotified()) return absl::CancelledError("stopping");
    stream_ = &ctx;
    last_message_ = absl::Now();
  }
  const cache::ChangeCursor cursor = replica_->cursor();
  v1::WatchNamespaceRequest req;
  req.set_namespace_name(options_.ns);
  req.set_key_space_fingerprint(replica_->fingerprint());
  req.set_epoch(cursor.epoch);
  req.set_sequence(cursor.sequence);
  std::unique_ptr<grpc::ClientReader<v1::NamespaceChanges>> reader =
      stub_->WatchNamespace(&ctx, req);
  replica_->SetConnected(true);
  v1::NamespaceChanges message;
  absl::Status applied;
  while (applied.ok() && reader->Read(&message)) {
    const absl::Time now = absl::Now();
    {
      absl::MutexLock lock(&mu_);
      last_message_ = now;
    }
    applied = replica_->Apply(message, now);
  }
  if (!applied.ok()) ctx.TryCancel();
  const grpc::Status finished = reader->Finish();
  replica_->SetConnected(false);
  absl::MutexLock lock(&mu_);
  stream_ = nullptr;
  return applied.ok() ? rpc::FromGrpcStatus(finished) : applied;
}

}  // namespace actioncache::client
