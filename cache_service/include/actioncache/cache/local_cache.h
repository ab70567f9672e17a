// The embedded cache: the Cache interface (cache.h) over namespaces in
// memory and a durable SQLite store, in the calling process. Library
// ac_cache; cache_service serves one over gRPC.
//
// Thread-safety: as cache.h; the options are read once, at open.
#ifndef ACTIONCACHE_CACHE_LOCAL_CACHE_H_
#define ACTIONCACHE_CACHE_LOCAL_CACHE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/cache/store.h"
#include "actioncache/common/clock.h"

namespace actioncache::cache {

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

#endif  // ACTIONCACHE_CACHE_LOCAL_CACHE_H_
