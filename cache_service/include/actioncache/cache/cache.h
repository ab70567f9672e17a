// Start here. The cache library: the semantics of ActionCache's shared
// cache (DESIGN section 6), embeddable in any process.
//
//   CacheOptions options;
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
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "actioncache/common/clock.h"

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

// Options of the embedded (local) cache.
struct CacheOptions {
  // SQLite database file holding committed entries; created if missing.
  // ":memory:" keeps nothing across restarts (tests, throwaway demos).
  std::string db_path = "actioncache.db";
  // synchronous=FULL: an acknowledged commit survives power loss. false
  // (NORMAL) survives process crashes only, for faster commits.
  bool sync_full = true;
  // Pending buffers untouched this long expire, unless a namespace sets
  // its own TTL. Longer keeps slow episodes alive; shorter frees memory
  // of robots that vanished sooner.
  absl::Duration default_pending_ttl = absl::Minutes(10);
  // Most entries one episode may stage, unless a namespace sets its own.
  int default_max_episode_entries = 4096;
  // Pending entries across all namespaces before Stage is refused with
  // RESOURCE_EXHAUSTED: bounds the memory abandoned episodes can hold.
  int64_t max_pending_entries = 1'000'000;
  // How long episode outcomes are remembered for idempotent replays and
  // for refusing Commit after Abort. Longer costs memory and disk.
  absl::Duration outcome_retention = absl::Hours(24);
  // Time source (TTL, outcome timestamps). nullptr: the system clock.
  // Not owned; must outlive the cache.
  const Clock* clock = nullptr;
  // Told the duration of every durable store write (metrics); empty: none.
  StoreObserver store_observer;
};

// Maintenance a long-running owner calls periodically.
class LocalCache : public Cache {
 public:
  // Drops pending buffers past their TTL; returns how many expired.
  virtual absl::StatusOr<int64_t> ExpirePending() = 0;
  // Saves every namespace's policy metadata and lookup counters, so a
  // restart resumes eviction order (committed entries never depend on it).
  virtual absl::Status Checkpoint() = 0;
};

// Opens the store, recovers every namespace (entries, policy checkpoint,
// outcomes) and returns a ready cache. Recovery cost is O(entries).
absl::StatusOr<std::unique_ptr<LocalCache>> OpenLocalCache(
    const CacheOptions& options);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_CACHE_H_
