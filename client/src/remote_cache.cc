#include "actioncache/client/remote_cache.h"


#include "absl/container/flat_hash_map.h"
#include "absl/synchronization/mutex.h"

#include "actioncache/cache_proto/proto_convert.h"
#include "actioncache/cache_proto/replica_convert.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/status.h"
#include "actioncache/rpc/tensor_codec.h"
#include "actioncache/v1/cache_service.grpc.pb.h"
#include "retry.h"

namespace actioncache::client {
namespace {

using cache_proto::FromProto;
using cache_proto::ToProto;

void SetKey(absl::Span<const float> key, v1::Tensor* out) {
  const int64_t d = static_cast<int64_t>(key.size());
  rpc::EncodeFloat32(key, {d}, out);
}

// Thread-safety: the stub and options are immutable after construction;
// the namespace-layout memo is guarded by layout_mu_.
class RemoteCache final : public cache::Cache {
 public:
  explicit RemoteCache(const RemoteCacheOptions& o)
      : options_(o), stub_(v1::CacheService::NewStub(MakeChannel(o.channel))) {}

  absl::StatusOr<cache::NamespaceInfo> CreateNamespace(
      absl::string_view name, const cache::NamespaceConfig& config) override {
    v1::CreateNamespaceRequest req;
    req.set_name(std::string(name));
    ToProto(config, req.mutable_config());
    v1::Namespace resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::CreateNamespace, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<cache::NamespaceInfo> GetNamespace(
      absl::string_view name) override {
    v1::GetNamespaceRequest req;
    req.set_name(std::string(name));
    v1::Namespace resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::GetNamespace, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<std::vector<cache::NamespaceInfo>> ListNamespaces() override {
    v1::ListNamespacesResponse resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::ListNamespaces,
                         v1::ListNamespacesRequest(), &resp));
    std::vector<cache::NamespaceInfo> out;
    for (const v1::Namespace& ns : resp.namespaces()) {
      ASSIGN_OR_RETURN(cache::NamespaceInfo info, FromProto(ns));
      out.push_back(std::move(info));
    }
    return out;
  }

  absl::StatusOr<cache::NamespaceInfo> UpdateNamespace(
      absl::string_view name, const cache::NamespaceUpdate& u) override {
    v1::UpdateNamespaceRequest req;
    req.set_name(std::string(name));
    if (u.default_t_hit) req.set_default_t_hit(*u.default_t_hit);
    if (u.read_only) req.set_read_only(*u.read_only);
    if (u.capacity) req.set_capacity(*u.capacity);
    v1::Namespace resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::UpdateNamespace, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<int64_t> DropNamespace(absl::string_view name) override {
    v1::DropNamespaceRequest req;
    req.set_name(std::string(name));
    v1::DropNamespaceResponse resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::DropNamespace, req, &resp,
                         options_.timeout, /*attempts=*/1));
    return resp.entries_dropped();
  }

  absl::StatusOr<cache::LookupResult> Lookup(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> key, const cache::LookupOptions& o) override {
    v1::LookupRequest req;
    req.set_namespace_name(std::string(ns));
    req.set_key_space_fingerprint(std::string(fingerprint));
    SetKey(key, req.mutable_key());
    ToProto(o, req.mutable_options());
    v1::LookupResponse resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::Lookup, req, &resp,
                         options_.lookup_timeout));
    return FromProto(resp);
  }

  absl::StatusOr<std::vector<cache::LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const cache::LookupOptions& o) override {
    ASSIGN_OR_RETURN(Layout layout, LayoutOf(ns));
    const size_t d = layout.key_dim;
    if (keys.empty() || keys.size() % d != 0) {
      return absl::InvalidArgumentError("keys must hold n x key_dim floats");
    }
    v1::LookupBatchRequest req;
    req.set_namespace_name(std::string(ns));
    req.set_key_space_fingerprint(std::string(fingerprint));
    for (size_t i = 0; i < keys.size(); i += d) {
      SetKey(keys.subspan(i, d), req.add_keys());
    }
    ToProto(o, req.mutable_options());
    ToProto(o.steps, &req);
    v1::LookupBatchResponse resp;
    RETURN_IF_ERROR(ForgetLayoutOnError(
        ns, Call(&v1::CacheService::Stub::LookupBatch, req, &resp,
                 options_.lookup_timeout)));
    std::vector<cache::LookupResult> out;
    for (const v1::LookupResponse& r : resp.results()) {
      ASSIGN_OR_RETURN(cache::LookupResult result, FromProto(r));
      out.push_back(std::move(result));
    }
    return out;
  }

  absl::StatusOr<cache::EpisodeInfo> OpenEpisode(
      absl::string_view ns, const cache::EpisodeStart& start) override {
    v1::OpenEpisodeRequest req;
    ToProto(ns, start, &req);
    v1::Episode resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::OpenEpisode, req, &resp));
    return FromProto(resp);
  }
  absl::StatusOr<int64_t> Stage(absl::string_view ns,
                                absl::string_view fingerprint,
                                const cache::EpisodeRef& episode,
                                std::vector<cache::StagedEntry> entries) override;
  absl::StatusOr<cache::CommitResult> Commit(
      absl::string_view ns, const cache::CommitRequest& request) override;
  absl::StatusOr<cache::AbortResult> Abort(
      absl::string_view ns, const cache::EpisodeRef& episode,
      absl::string_view request_id) override;

  absl::StatusOr<cache::EpisodeInfo> GetEpisode(
      absl::string_view ns, absl::string_view episode_id) override {
    v1::GetEpisodeRequest req;
    req.set_namespace_name(std::string(ns));
    req.set_episode_id(std::string(episode_id));
    v1::Episode resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::GetEpisode, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<cache::NamespaceStats> GetStats(absl::string_view ns) override {
    v1::GetStatsRequest req;
    req.set_namespace_name(std::string(ns));
    v1::NamespaceStats resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::GetStats, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<cache::EntryProvenance> GetEntry(absl::string_view ns,
                                                  cache::EntryId id) override {
    v1::GetEntryRequest req;
    req.set_namespace_name(std::string(ns));
    req.set_entry_id(id);
    v1::EntryInfo resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::GetEntry, req, &resp));
    return FromProto(resp);
  }

  absl::StatusOr<std::vector<cache::RobotStats>> ListRobotStats(
      absl::string_view ns) override {
    v1::ListRobotStatsRequest req;
    req.set_namespace_name(std::string(ns));
    v1::ListRobotStatsResponse resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::ListRobotStats, req, &resp));
    std::vector<cache::RobotStats> out;
    for (const v1::RobotStats& r : resp.robots()) out.push_back(FromProto(r));
    return out;
  }

  // Not retried: a purge repeated after a lost answer would remove
  // entries committed since.
  // Never retried: a report that arrived but whose answer was lost would
  // count twice.
  absl::Status ReportLookups(
      absl::string_view ns, absl::string_view fingerprint,
      const std::vector<cache::ReportedLookup>& lookups) override {
    v1::ReportLookupsRequest req;
    req.set_namespace_name(std::string(ns));
    req.set_key_space_fingerprint(std::string(fingerprint));
    for (const cache::ReportedLookup& l : lookups) {
      cache_proto::ToProto(l, req.add_lookups());
    }
    v1::ReportLookupsResponse resp;
    return Call(&v1::CacheService::Stub::ReportLookups, req, &resp,
                options_.timeout, /*attempts=*/1);
  }

  absl::StatusOr<std::vector<cache::EntryId>> Purge(
      absl::string_view ns, const cache::PurgeFilter& filter) override {
    v1::PurgeRequest req;
    ToProto(ns, filter, &req);
    v1::PurgeResponse resp;
    RETURN_IF_ERROR(Call(&v1::CacheService::Stub::Purge, req, &resp,
                         options_.timeout, /*attempts=*/1));
    return std::vector<cache::EntryId>(resp.entry_ids().begin(),
                                       resp.entry_ids().end());
  }

 private:
  // What encoding keys and values needs: immutable for a namespace's life.
  struct Layout {
    size_t key_dim = 0;
    std::vector<int64_t> value_shape;  // [levels] + value_shape
  };

  // Fetched once per namespace; a call refused with INVALID_ARGUMENT or
  // NOT_FOUND forgets it (the namespace may have been recreated).
  absl::StatusOr<Layout> LayoutOf(absl::string_view ns) {
    {
      absl::MutexLock lock(&layout_mu_);
      if (auto it = layouts_.find(ns); it != layouts_.end()) return it->second;
    }
    ASSIGN_OR_RETURN(cache::NamespaceInfo info, GetNamespace(ns));
    Layout layout{static_cast<size_t>(info.config.key_dim),
                  info.config.FullValueShape()};
    absl::MutexLock lock(&layout_mu_);
    layouts_[ns] = layout;
    return layout;
  }

  absl::Status ForgetLayoutOnError(absl::string_view ns, absl::Status s) {
    if (s.code() == absl::StatusCode::kInvalidArgument ||
        s.code() == absl::StatusCode::kNotFound) {
      absl::MutexLock lock(&layout_mu_);
      layouts_.erase(ns);
    }
    return s;
  }

  template <typename Req, typename Resp>
  using Method = grpc::Status (v1::CacheService::Stub::*)(grpc::ClientContext*,
                                                           const Req&, Resp*);

  // One deadline covers every attempt; only UNAVAILABLE is retried.
  template <typename Req, typename Resp>
  absl::Status Call(Method<Req, Resp> method, const Req& req, Resp* resp,
                    absl::Duration timeout = absl::ZeroDuration(),
                    int attempts = 0) {
    if (timeout == absl::ZeroDuration()) timeout = options_.timeout;
    RetryPolicy policy;
    policy.attempts = attempts == 0 ? options_.max_attempts : attempts;
    policy.timeout = timeout;
    policy.initial_backoff = options_.initial_backoff;
    return CallWithRetries(policy, [&](grpc::ClientContext* ctx) {
      return (stub_.get()->*method)(ctx, req, resp);
    });
  }

  const RemoteCacheOptions options_;
  std::unique_ptr<v1::CacheService::Stub> stub_;
  absl::Mutex layout_mu_;
  absl::flat_hash_map<std::string, Layout> layouts_ ABSL_GUARDED_BY(layout_mu_);
};

absl::StatusOr<int64_t> RemoteCache::Stage(
    absl::string_view ns, absl::string_view fingerprint,
    const cache::EpisodeRef& episode, std::vector<cache::StagedEntry> entries) {
  ASSIGN_OR_RETURN(Layout layout, LayoutOf(ns));
  v1::StageRequest req;
  req.set_namespace_name(std::string(ns));
  req.set_key_space_fingerprint(std::string(fingerprint));
  req.set_episode_id(episode.episode_id);
  req.set_robot_id(episode.robot_id);
  for (const cache::StagedEntry& e : entries) {
    v1::StagedEntry* out = req.add_entries();
    out->set_step(e.step);
    SetKey(e.key, out->mutable_key());
    rpc::EncodeFloat32(e.value, layout.value_shape, out->mutable_value());
  }
  v1::StageResponse resp;
  RETURN_IF_ERROR(
      ForgetLayoutOnError(ns, Call(&v1::CacheService::Stub::Stage, req, &resp)));
  return resp.pending_entries();
}

absl::StatusOr<cache::CommitResult> RemoteCache::Commit(
    absl::string_view ns, const cache::CommitRequest& request) {
  v1::CommitRequest req;
  ToProto(ns, request, &req);
  v1::CommitResponse resp;
  // The service may wait for stages in flight: give it that long too.
  RETURN_IF_ERROR(Call(&v1::CacheService::Stub::Commit, req, &resp,
                       options_.timeout + request.stage_wait));
  return FromProto(resp);
}

absl::StatusOr<cache::AbortResult> RemoteCache::Abort(
    absl::string_view ns, const cache::EpisodeRef& episode,
    absl::string_view request_id) {
  v1::AbortRequest req;
  req.set_namespace_name(std::string(ns));
  req.set_episode_id(episode.episode_id);
  req.set_robot_id(episode.robot_id);
  req.set_request_id(std::string(request_id));
  v1::AbortResponse resp;
  RETURN_IF_ERROR(Call(&v1::CacheService::Stub::Abort, req, &resp));
  return FromProto(resp);
}

}  // namespace

std::unique_ptr<cache::Cache> NewRemoteCache(const RemoteCacheOptions& options) {
  return std::make_unique<RemoteCache>(options);
}

}  // namespace actioncache::client
