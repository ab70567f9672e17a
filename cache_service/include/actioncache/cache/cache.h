// Start here. The cache interface: the semantics of ActionCache's shared
// cache (DESIGN section 6). This header and types.h, replica.h are the
// library ac_cache_api, all a user of a cache links (the engine does);
// local_cache.h opens the embedded implementation (ac_cache: SQLite).
//
//   CacheOptions options;                                // local_cache.h
//   options.db_path = "/var/lib/actioncache/cache.db";
//   ASSIGN_OR_RETURN(std::unique_ptr<Cache> cache, OpenLocalCache(options));
//   cache->CreateNamespace("pi05", config);
//   auto r = cache->Lookup("pi05", fingerprint, key, LookupOptions{});
//   cache->OpenEpisode("pi05", {"episode-17", "arm-3", "press_button", fingerprint});
//   cache->Stage("pi05", fingerprint, {"episode-17", "arm-3"}, {{step, key, value}});
//   CommitRequest commit{"episode-17", "arm-3", "request-1"};
//   commit.expected_steps = {{step}};                  // what the robot was told
//   cache->Commit("pi05", commit);                      // robot succeeded
//
// Lookup is an exact cosine top-1 search over committed entries; a hit is
// similarity >= T_hit. Episodes are the cache's: OpenEpisode records the
// owner robot, and Stage, Commit and Abort for anyone else are
// PERMISSION_DENIED. Staged entries stay invisible until their episode
// commits, all at once and durably; Abort discards them; untouched pending
// buffers expire after a TTL. The same interface is served over gRPC by
// cache_service and can be implemented by a remote or sharded client.
//
// Thread-safety: every method may be called concurrently from any thread.
// Lookups of a namespace run in parallel with each other and with the
// durable part of a Commit; commits of one namespace are serialised.
#ifndef ACTIONCACHE_CACHE_CACHE_H_
#define ACTIONCACHE_CACHE_CACHE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "actioncache/cache/replica.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache {

class Cache {
 public:
  virtual ~Cache() = default;

  // Idempotent for an identical config; ALREADY_EXISTS for another one.
  virtual absl::StatusOr<NamespaceInfo> CreateNamespace(
      absl::string_view name, const NamespaceConfig& config) = 0;
  virtual absl::StatusOr<NamespaceInfo> GetNamespace(
      absl::string_view name) = 0;
  virtual absl::StatusOr<std::vector<NamespaceInfo>> ListNamespaces() = 0;
  virtual absl::StatusOr<NamespaceInfo> UpdateNamespace(
      absl::string_view name, const NamespaceUpdate& update) = 0;
  // Returns the number of committed entries dropped.
  virtual absl::StatusOr<int64_t> DropNamespace(absl::string_view name) = 0;

  // `key` has key_dim floats, finite, non-zero (normalised here).
  virtual absl::StatusOr<LookupResult> Lookup(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> key, const LookupOptions& options) = 0;
  // `keys` holds n x key_dim floats, row-major.
  virtual absl::StatusOr<std::vector<LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const LookupOptions& options) = 0;

  // Registers an episode and its owner. Idempotent for the same robot;
  // ALREADY_EXISTS for another; FAILED_PRECONDITION once it has ended or
  // for another key space.
  virtual absl::StatusOr<EpisodeInfo> OpenEpisode(absl::string_view ns,
                                                  const EpisodeStart& start) = 0;
  // Returns the episode's pending entry count after staging. NOT_FOUND for
  // an episode never opened; PERMISSION_DENIED for another robot's.
  virtual absl::StatusOr<int64_t> Stage(absl::string_view ns,
                                        absl::string_view fingerprint,
                                        const EpisodeRef& episode,
                                        std::vector<StagedEntry> entries) = 0;
  virtual absl::StatusOr<CommitResult> Commit(absl::string_view ns,
                                              const CommitRequest& request) = 0;
  virtual absl::StatusOr<AbortResult> Abort(absl::string_view ns,
                                            const EpisodeRef& episode,
                                            absl::string_view request_id) = 0;
  virtual absl::StatusOr<EpisodeInfo> GetEpisode(
      absl::string_view ns, absl::string_view episode_id) = 0;
  virtual absl::StatusOr<NamespaceStats> GetStats(absl::string_view ns) = 0;

  // Provenance: where entry `id` came from (NOT_FOUND once it is gone).
  virtual absl::StatusOr<EntryProvenance> GetEntry(absl::string_view ns,
                                                   EntryId id) = 0;
  // Every robot that has opened an episode of the namespace, by id.
  virtual absl::StatusOr<std::vector<RobotStats>> ListRobotStats(
      absl::string_view ns) = 0;
  // Removes every committed entry matching `filter`, durably and at once
  // (one transaction, like a commit), and drops them from the replacement
  // policy. Returns their ids. INVALID_ARGUMENT for an empty filter.
  virtual absl::StatusOr<std::vector<EntryId>> Purge(
      absl::string_view ns, const PurgeFilter& filter) = 0;

  // ---- Read replicas (replica.h) ----
  // The changes of `ns` after `after` (at most `max_changes`), or a
  // snapshot and the changes after it when `after` cannot be continued.
  // With nothing new, waits up to `wait` for a change and then returns an
  // empty batch at the same cursor. UNIMPLEMENTED where not supported.
  virtual absl::StatusOr<ChangeBatch> ReadChanges(absl::string_view ns,
                                                  absl::string_view fingerprint,
                                                  const ChangeCursor& after,
                                                  int max_changes,
                                                  absl::Duration wait);
  // Applies lookups a replica answered as if the cache had answered them:
  // policy metadata of hits (unless read-only), hit and miss counters,
  // and the tagged episodes' steps (which also keep them from expiring).
  virtual absl::Status ReportLookups(absl::string_view ns,
                                     absl::string_view fingerprint,
                                     const std::vector<ReportedLookup>& lookups);
};

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_CACHE_H_
