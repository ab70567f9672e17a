#include "watch_reactor.h"

#include <thread>
#include <utility>

#include "absl/time/clock.h"
#include "actioncache/cache_proto/replica_convert.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/status.h"

namespace actioncache::cache_grpc {

using cache_proto::ToMessages;
using cache_proto::ToProto;

namespace {

constexpr int kMaxChanges = 256;                // per read of the log
constexpr size_t kMaxMessageBytes = 4u << 20;   // of snapshot entries

}  // namespace

void WatchCount::Enter() {
  absl::MutexLock lock(&mu_);
  ++running_;
}

void WatchCount::Leave() {
  absl::MutexLock lock(&mu_);
  --running_;
}

void WatchCount::AwaitNone(absl::Duration limit) {
  absl::MutexLock lock(&mu_);
  // Runs under mu_, as absl::Mutex evaluates conditions.
  auto none = +[](int* running) { return *running == 0; };
  mu_.AwaitWithTimeout(absl::Condition(none, &running_), limit);
}

WatchReactor::WatchReactor(const v1::WatchNamespaceRequest& request,
                           cache::Cache* cache, Admit admit, WatchCount* count)
    : request_(request), cache_(cache), admit_(std::move(admit)), count_(count) {
  count_->Enter();
  std::thread([this] { Feed(); }).detach();
}

void WatchReactor::OnWriteDone(bool ok) {
  absl::MutexLock lock(&mu_);
  written_ = true;
  write_ok_ = ok;
}

void WatchReactor::OnCancel() {
  absl::MutexLock lock(&mu_);
  cancelled_ = true;
}

void WatchReactor::OnDone() { Release(); }

void WatchReactor::Release() {
  if (refs_.fetch_sub(1) == 1) delete this;
}

void WatchReactor::Feed() {
  const absl::Status status = Loop();
  Finish(rpc::ToGrpcStatus(status));
  WatchCount* count = count_;
  Release();  // may delete this
  count->Leave();
}

absl::Status WatchReactor::Loop() {
  cache::ChangeCursor cursor{request_.epoch(), request_.sequence()};
  for (;;) {
    RETURN_IF_ERROR(admit_());
    ASSIGN_OR_RETURN(cache::ChangeBatch batch,
                     cache_->ReadChanges(request_.namespace_name(),
                                         request_.key_space_fingerprint(),
                                         cursor, kMaxChanges,
                                         cache::kReplicaHeartbeat));
    const int64_t now = absl::ToUnixMicros(absl::Now());
    for (v1::NamespaceChanges& m : ToMessages(batch, kMaxMessageBytes, now)) {
      RETURN_IF_ERROR(Write(std::move(m)));
    }
    cursor = batch.cursor;
  }
}

absl::Status WatchReactor::Write(v1::NamespaceChanges message) {
  {
    absl::MutexLock lock(&mu_);
    if (cancelled_) return absl::CancelledError("the replica went away");
    written_ = false;
  }
  // Not under mu_, in case gRPC runs OnWriteDone at once; message_ is this
  // thread's until the write finishes.
  message_ = std::move(message);
  StartWrite(&message_);
  absl::MutexLock lock(&mu_);
  mu_.Await(absl::Condition(&written_));
  if (!write_ok_) return absl::CancelledError("the replica went away");
  return absl::OkStatus();
}

}  // namespace actioncache::cache_grpc
