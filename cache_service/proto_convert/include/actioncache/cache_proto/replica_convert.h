// Conversions of the read-replica types (actioncache/cache/replica.h) to
// and from cache_service.proto's messages, for the service and for the
// replicas that follow it.
//
// Thread-safety: free functions without state; safe from any thread.
#ifndef ACTIONCACHE_CACHE_PROTO_REPLICA_CONVERT_H_
#define ACTIONCACHE_CACHE_PROTO_REPLICA_CONVERT_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/cache/replica.h"
#include "actioncache/v1/cache_service.pb.h"

namespace actioncache::cache_proto {

void ToProto(const cache::ReplicaEntry& entry, v1::ReplicaEntry* out);
// INVALID_ARGUMENT for a malformed tensor (the dims are the caller's to
// check against its namespace).
absl::StatusOr<cache::ReplicaEntry> FromProto(const v1::ReplicaEntry& proto);
void ToProto(const cache::NamespaceChange& change, v1::NamespaceChange* out);
absl::StatusOr<cache::NamespaceChange> FromProto(
    const v1::NamespaceChange& proto);

// `batch` as stream messages: a snapshot's entries split so that no
// message carries more than about `max_bytes` of them; an empty batch is
// one heartbeat. Each message is stamped `sent_unix_micros`.
std::vector<v1::NamespaceChanges> ToMessages(const cache::ChangeBatch& batch,
                                             size_t max_bytes,
                                             int64_t sent_unix_micros);

void ToProto(const cache::ReportedLookup& lookup, v1::ReportedLookup* out);
cache::ReportedLookup FromProto(const v1::ReportedLookup& proto);

}  // namespace actioncache::cache_proto

#endif  // ACTIONCACHE_CACHE_PROTO_REPLICA_CONVERT_H_
