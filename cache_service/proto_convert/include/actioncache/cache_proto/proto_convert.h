// Conversions between actioncache.v1 cache messages and cache:: types,
// for the cache service and its clients.
//
// Thread-safety: free functions without state; safe from any thread.
#ifndef ACTIONCACHE_CACHE_PROTO_PROTO_CONVERT_H_
#define ACTIONCACHE_CACHE_PROTO_PROTO_CONVERT_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "actioncache/cache/types.h"
#include "actioncache/v1/cache_service.pb.h"

namespace actioncache::cache_proto {

absl::StatusOr<cache::NamespaceConfig> FromProto(
    const v1::NamespaceConfig& proto);
void ToProto(const cache::NamespaceConfig& config, v1::NamespaceConfig* out);
void ToProto(const cache::NamespaceInfo& info, v1::Namespace* out);
absl::StatusOr<cache::NamespaceInfo> FromProto(const v1::Namespace& proto);

cache::LookupOptions FromProto(const v1::LookupOptions& proto);
void ToProto(const cache::LookupOptions& options, v1::LookupOptions* out);
void ToProto(const cache::LookupResult& result,
             const std::vector<int64_t>& value_shape,
             v1::LookupResponse* out);
absl::StatusOr<cache::LookupResult> FromProto(const v1::LookupResponse& proto);
void ToProto(const cache::NamespaceStats& stats, v1::NamespaceStats* out);
cache::NamespaceStats FromProto(const v1::NamespaceStats& proto);
void ToProto(const cache::EpisodeInfo& info, v1::Episode* out);
cache::EpisodeInfo FromProto(const v1::Episode& proto);

// Episodes: open, commit, abort and the lookups' episode steps.
cache::EpisodeStart FromProto(const v1::OpenEpisodeRequest& proto);
void ToProto(absl::string_view ns, const cache::EpisodeStart& start,
             v1::OpenEpisodeRequest* out);
// The stage wait is the service's to set, not the wire's.
cache::CommitRequest FromProto(const v1::CommitRequest& proto);
void ToProto(absl::string_view ns, const cache::CommitRequest& request,
             v1::CommitRequest* out);
void ToProto(const cache::CommitResult& result, v1::CommitResponse* out);
cache::CommitResult FromProto(const v1::CommitResponse& proto);
void ToProto(const cache::AbortResult& result, v1::AbortResponse* out);
cache::AbortResult FromProto(const v1::AbortResponse& proto);
std::vector<cache::EpisodeStep> FromProto(
    const google::protobuf::RepeatedPtrField<v1::EpisodeStep>& steps);
void ToProto(const std::vector<cache::EpisodeStep>& steps,
             v1::LookupBatchRequest* out);

// Provenance and purges.
void ToProto(const cache::EntryProvenance& entry, v1::EntryInfo* out);
cache::EntryProvenance FromProto(const v1::EntryInfo& proto);
void ToProto(const cache::RobotStats& stats, v1::RobotStats* out);
cache::RobotStats FromProto(const v1::RobotStats& proto);
cache::PurgeFilter FromProto(const v1::PurgeRequest& proto);
void ToProto(absl::string_view ns, const cache::PurgeFilter& filter,
             v1::PurgeRequest* out);

cache::PolicyKind FromProto(v1::ReplacementPolicy policy);
v1::ReplacementPolicy ToProto(cache::PolicyKind kind);

}  // namespace actioncache::cache_proto

#endif  // ACTIONCACHE_CACHE_PROTO_PROTO_CONVERT_H_
