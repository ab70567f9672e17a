#include "actioncache/cache_grpc/cache_service_impl.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "actioncache/cache_proto/proto_convert.h"
#include "actioncache/cache_proto/replica_convert.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/status.h"
#include "actioncache/rpc/tensor_codec.h"
#include "watch_reactor.h"

namespace actioncache::cache_grpc {

using cache_proto::FromProto;
using cache_proto::ToProto;

namespace {

std::vector<int64_t> KeyShape(const cache::NamespaceInfo& info) {
  return {info.config.key_dim};
}

absl::StatusOr<std::vector<float>> DecodeKey(const v1::Tensor& key,
                                             const cache::NamespaceInfo& info) {
  return rpc::DecodeFloat32("key", key, KeyShape(info));
}

constexpr int kMaxReportedLookups = 65536;

// A WatchNamespace refused before it began: finished at once.
class RefusedWatch final
    : public grpc::ServerWriteReactor<v1::NamespaceChanges> {
 public:
  void OnDone() override { delete this; }
};

}  // namespace

CacheServiceImpl::CacheServiceImpl(const CacheServiceOptions& options)
    : options_(options),
      pool_(std::make_unique<ThreadPool>(std::max(1, options.io_threads))),
      watches_(std::make_unique<WatchCount>()) {}

CacheServiceImpl::~CacheServiceImpl() {
  // Each stream's thread notices the drain or the shutdown within a second.
  draining_.store(true);
  watches_->AwaitNone(absl::Seconds(30));
}

void CacheServiceImpl::SetCache(cache::Cache* cache) { cache_.store(cache); }

void CacheServiceImpl::StartDraining() { draining_.store(true); }

absl::Status CacheServiceImpl::Admit(grpc::CallbackServerContext* ctx,
                                     Access access) {
  if (options_.auth) {
    RETURN_IF_ERROR((access == Access::kAdmin
                         ? options_.auth->Authorize(*ctx, {})
                         : options_.auth->Authorize(
                               *ctx, {rpc::Role::kPolicyServer}))
                        .status());
  }
  if (draining_.load()) {
    return absl::UnavailableError("cache service is shutting down");
  }
  return absl::OkStatus();
}

absl::Status CacheServiceImpl::Run(grpc::CallbackServerContext* ctx,
                                   Access access, const Handler& fn) {
  if (access == Access::kCreate) {
    access = options_.admin_creates_namespaces ? Access::kAdmin : Access::kData;
  }
  RETURN_IF_ERROR(Admit(ctx, access));
  cache::Cache* cache = cache_.load();
  if (cache == nullptr) {
    return absl::UnavailableError("cache service is recovering");
  }
  if (ctx->IsCancelled() ||
      ctx->deadline() < std::chrono::system_clock::now()) {
    return absl::DeadlineExceededError("deadline passed before the call ran");
  }
  return fn(*cache);
}

grpc::ServerUnaryReactor* CacheServiceImpl::Inline(
    grpc::CallbackServerContext* ctx, Access access, Handler fn) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(rpc::ToGrpcStatus(Run(ctx, access, fn)));
  return reactor;
}

grpc::ServerUnaryReactor* CacheServiceImpl::Offload(
    grpc::CallbackServerContext* ctx, Access access, Handler fn) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  pool_->Schedule([this, ctx, access, reactor, fn = std::move(fn)] {
    reactor->Finish(rpc::ToGrpcStatus(Run(ctx, access, fn)));
  });
  return reactor;
}

grpc::ServerUnaryReactor* CacheServiceImpl::CreateNamespace(
    grpc::CallbackServerContext* ctx, const v1::CreateNamespaceRequest* req,
    v1::Namespace* resp) {
  return Offload(ctx, Access::kCreate, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::NamespaceConfig config, FromProto(req->config()));
    ASSIGN_OR_RETURN(cache::NamespaceInfo info,
                     c.CreateNamespace(req->name(), config));
    ToProto(info, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::GetNamespace(
    grpc::CallbackServerContext* ctx, const v1::GetNamespaceRequest* req,
    v1::Namespace* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::NamespaceInfo info, c.GetNamespace(req->name()));
    ToProto(info, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::ListNamespaces(
    grpc::CallbackServerContext* ctx, const v1::ListNamespacesRequest*,
    v1::ListNamespacesResponse* resp) {
  return Inline(ctx, Access::kData, [resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(std::vector<cache::NamespaceInfo> all,
                     c.ListNamespaces());
    for (const auto& info : all) ToProto(info, resp->add_namespaces());
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::UpdateNamespace(
    grpc::CallbackServerContext* ctx, const v1::UpdateNamespaceRequest* req,
    v1::Namespace* resp) {
  return Offload(ctx, Access::kAdmin, [req, resp](cache::Cache& c) -> absl::Status {
    cache::NamespaceUpdate u;
    if (req->has_default_t_hit()) u.default_t_hit = req->default_t_hit();
    if (req->has_read_only()) u.read_only = req->read_only();
    if (req->has_capacity()) u.capacity = req->capacity();
    ASSIGN_OR_RETURN(cache::NamespaceInfo info,
                     c.UpdateNamespace(req->name(), u));
    ToProto(info, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::DropNamespace(
    grpc::CallbackServerContext* ctx, const v1::DropNamespaceRequest* req,
    v1::DropNamespaceResponse* resp) {
  return Offload(ctx, Access::kAdmin, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(int64_t dropped, c.DropNamespace(req->name()));
    resp->set_entries_dropped(dropped);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::Lookup(
    grpc::CallbackServerContext* ctx, const v1::LookupRequest* req,
    v1::LookupResponse* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::NamespaceInfo info,
                     c.GetNamespace(req->namespace_name()));
    ASSIGN_OR_RETURN(std::vector<float> key, DecodeKey(req->key(), info));
    ASSIGN_OR_RETURN(
        cache::LookupResult r,
        c.Lookup(req->namespace_name(), req->key_space_fingerprint(), key,
                 FromProto(req->options())));
    ToProto(r, info.config.FullValueShape(), resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::LookupBatch(
    grpc::CallbackServerContext* ctx, const v1::LookupBatchRequest* req,
    v1::LookupBatchResponse* resp) {
  const int max_keys = options_.max_batch_keys;
  return Inline(ctx, Access::kData, [req, resp, max_keys](cache::Cache& c) -> absl::Status {
    if (req->keys_size() == 0) {
      return absl::InvalidArgumentError("LookupBatch needs at least one key");
    }
    if (req->keys_size() > max_keys) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "LookupBatch takes at most ", max_keys, " keys (--max_batch_keys)"));
    }
    cache::LookupOptions options = FromProto(req->options());
    options.steps = FromProto(req->steps());
    ASSIGN_OR_RETURN(cache::NamespaceInfo info,
                     c.GetNamespace(req->namespace_name()));
    std::vector<float> keys;
    keys.reserve(static_cast<size_t>(req->keys_size()) * info.config.key_dim);
    for (const v1::Tensor& t : req->keys()) {
      ASSIGN_OR_RETURN(std::vector<float> key, DecodeKey(t, info));
      keys.insert(keys.end(), key.begin(), key.end());
    }
    ASSIGN_OR_RETURN(
        std::vector<cache::LookupResult> results,
        c.LookupBatch(req->namespace_name(), req->key_space_fingerprint(), keys,
                      options));
    const std::vector<int64_t> shape = info.config.FullValueShape();
    for (const auto& r : results) ToProto(r, shape, resp->add_results());
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::OpenEpisode(
    grpc::CallbackServerContext* ctx, const v1::OpenEpisodeRequest* req,
    v1::Episode* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::EpisodeInfo info,
                     c.OpenEpisode(req->namespace_name(), FromProto(*req)));
    ToProto(info, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::Stage(
    grpc::CallbackServerContext* ctx, const v1::StageRequest* req,
    v1::StageResponse* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::NamespaceInfo info,
                     c.GetNamespace(req->namespace_name()));
    const std::vector<int64_t> value_shape = info.config.FullValueShape();
    std::vector<cache::StagedEntry> entries;
    for (const v1::StagedEntry& e : req->entries()) {
      cache::StagedEntry staged;
      staged.step = e.step();
      ASSIGN_OR_RETURN(staged.key, DecodeKey(e.key(), info));
      ASSIGN_OR_RETURN(staged.value,
                       rpc::DecodeFloat32("value", e.value(), value_shape));
      entries.push_back(std::move(staged));
    }
    ASSIGN_OR_RETURN(int64_t pending,
                     c.Stage(req->namespace_name(), req->key_space_fingerprint(),
                             {req->episode_id(), req->robot_id()},
                             std::move(entries)));
    resp->set_pending_entries(pending);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::Commit(
    grpc::CallbackServerContext* ctx, const v1::CommitRequest* req,
    v1::CommitResponse* resp) {
  const absl::Duration wait = options_.stage_wait;
  return Offload(ctx, Access::kData, [ctx, req, resp, wait](cache::Cache& c) -> absl::Status {
    cache::CommitRequest commit = FromProto(*req);
    // Leave a tenth of the remaining deadline for the commit itself.
    const absl::Duration left =
        absl::FromChrono(ctx->deadline()) - absl::Now();
    commit.stage_wait = std::min(wait, left * 0.9);
    ASSIGN_OR_RETURN(cache::CommitResult r,
                     c.Commit(req->namespace_name(), commit));
    ToProto(r, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::Abort(
    grpc::CallbackServerContext* ctx, const v1::AbortRequest* req,
    v1::AbortResponse* resp) {
  return Offload(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::AbortResult r,
                     c.Abort(req->namespace_name(),
                             {req->episode_id(), req->robot_id()},
                             req->request_id()));
    ToProto(r, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::GetEpisode(
    grpc::CallbackServerContext* ctx, const v1::GetEpisodeRequest* req,
    v1::Episode* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::EpisodeInfo info,
                     c.GetEpisode(req->namespace_name(), req->episode_id()));
    ToProto(info, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::GetStats(
    grpc::CallbackServerContext* ctx, const v1::GetStatsRequest* req,
    v1::NamespaceStats* resp) {
  return Inline(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::NamespaceStats s,
                     c.GetStats(req->namespace_name()));
    ToProto(s, resp);
    resp->set_namespace_name(req->namespace_name());
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::GetEntry(
    grpc::CallbackServerContext* ctx, const v1::GetEntryRequest* req,
    v1::EntryInfo* resp) {
  // Reads the store: off the callback threads.
  return Offload(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(cache::EntryProvenance e,
                     c.GetEntry(req->namespace_name(), req->entry_id()));
    ToProto(e, resp);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::ListRobotStats(
    grpc::CallbackServerContext* ctx, const v1::ListRobotStatsRequest* req,
    v1::ListRobotStatsResponse* resp) {
  return Offload(ctx, Access::kData, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(std::vector<cache::RobotStats> robots,
                     c.ListRobotStats(req->namespace_name()));
    for (const cache::RobotStats& r : robots) ToProto(r, resp->add_robots());
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* CacheServiceImpl::Purge(
    grpc::CallbackServerContext* ctx, const v1::PurgeRequest* req,
    v1::PurgeResponse* resp) {
  return Offload(ctx, Access::kAdmin, [req, resp](cache::Cache& c) -> absl::Status {
    ASSIGN_OR_RETURN(std::vector<cache::EntryId> ids,
                     c.Purge(req->namespace_name(), FromProto(*req)));
    resp->set_purged_entries(static_cast<int64_t>(ids.size()));
    resp->mutable_entry_ids()->Assign(ids.begin(), ids.end());
    return absl::OkStatus();
  });
}

grpc::ServerWriteReactor<v1::NamespaceChanges>* CacheServiceImpl::WatchNamespace(
    grpc::CallbackServerContext* ctx, const v1::WatchNamespaceRequest* req) {
  cache::Cache* cache = cache_.load();
  absl::Status admitted = Admit(ctx, Access::kData);
  if (admitted.ok() && cache == nullptr) {
    admitted = absl::UnavailableError("cache service is recovering");
  }
  if (!admitted.ok()) {
    auto* refused = new RefusedWatch();
    refused->Finish(rpc::ToGrpcStatus(admitted));
    return refused;
  }
  return new WatchReactor(
      *req, cache, [this, ctx] { return Admit(ctx, Access::kData); },
      watches_.get());
}

grpc::ServerUnaryReactor* CacheServiceImpl::ReportLookups(
    grpc::CallbackServerContext* ctx, const v1::ReportLookupsRequest* req,
    v1::ReportLookupsResponse*) {
  return Inline(ctx, Access::kData, [req](cache::Cache& c) -> absl::Status {
    if (req->lookups_size() > kMaxReportedLookups) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "ReportLookups takes at most ", kMaxReportedLookups, " lookups"));
    }
    std::vector<cache::ReportedLookup> lookups;
    lookups.reserve(req->lookups_size());
    for (const v1::ReportedLookup& l : req->lookups()) {
      lookups.push_back(FromProto(l));
    }
    return c.ReportLookups(req->namespace_name(), req->key_space_fingerprint(),
                           lookups);
  });
}

}  // namespace actioncache::cache_grpc
