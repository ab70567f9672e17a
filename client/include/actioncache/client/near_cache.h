// A near cache: a cache::Cache for a policy server that answers the
// lookups of one namespace from a read replica in its own memory, so a
// hit never crosses the network, while the cache_service stays the one
// owner of what is committed.
//
//   NearCacheOptions o;
//   o.remote.channel.target = "cache:50052";
//   o.ns = "pi05";
//   std::unique_ptr<NearCache> cache = NewNearCache(o);
//
// The replica follows the service's WatchNamespace stream (a snapshot,
// then every commit, eviction, purge, episode opened or closed and
// setting change, in sequence order) and applies the service's own lookup
// rule (actioncache/cache/lookup_rule.h) to the same exact index, so it
// answers what the service would have answered for the state it has
// seen. Lookups it answered are reported back every `report_interval`
// (ReportLookups), so the replacement policy, the counters and the
// episodes' steps see them, late by at most that much.
//
// Until the first snapshot has arrived, and for other namespaces, lookups
// go to the service. A replica that falls behind or loses the service
// keeps answering from what it has and says how stale it is
// (LookupResult::replica_staleness, status()). It reconnects with
// backoff, continuing from its last sequence when the service still has
// it, else from a new snapshot. A lookup whose step names an episode the
// replica has not seen open yet goes to the service, which knows. Everything
// but lookups (episodes, stages,
// commits, namespaces, stats) goes to the service as with RemoteCache.
//
// Thread-safety: every method may be called concurrently. Two threads of
// its own follow the stream and send the reports; the destructor stops
// both.
#ifndef ACTIONCACHE_CLIENT_NEAR_CACHE_H_
#define ACTIONCACHE_CLIENT_NEAR_CACHE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/cache/forwarding_cache.h"
#include "actioncache/client/remote_cache.h"

namespace actioncache::client {

struct NearCacheOptions {
  RemoteCacheOptions remote;  // the cache_service
  // The namespace to replicate. Lookups are local when they name it and
  // its key-space fingerprint (as the service has it bound).
  std::string ns;
  // How often lookups answered here are reported to the service. Shorter
  // keeps the service's recency and counters closer to the truth, at one
  // small RPC per interval.
  absl::Duration report_interval = absl::Milliseconds(100);
  // Reports held while the service is unreachable, at most; older ones
  // are dropped (counted in status()).
  int64_t max_held_reports = 65536;
  // Backoff between reconnections, doubling from min to max.
  absl::Duration reconnect_min = absl::Milliseconds(100);
  absl::Duration reconnect_max = absl::Seconds(5);
};

// Where the replica stands.
struct ReplicaStatus {
  bool synced = false;     // a snapshot has arrived; lookups are local
  bool connected = false;  // following the stream now
  uint64_t epoch = 0;
  uint64_t sequence = 0;
  int64_t entries = 0;
  // 0 while messages arrive on time; else how long since the last one.
  absl::Duration staleness;
  int64_t snapshots = 0;    // received, the first included
  int64_t reconnects = 0;
  int64_t lookups_local = 0;
  // Calls sent to the service because a step's episode was not yet
  // known open here (opened through another policy server).
  int64_t lookups_unknown_episode = 0;
  int64_t reports_sent = 0;
  int64_t reports_dropped = 0;
};

// Lookups of `ns` are the replica's; every other call is forwarded.
class NearCache : public cache::ForwardingCache {
 public:
  using Forwarding::Forwarding;
  virtual ReplicaStatus status() const = 0;
};

std::unique_ptr<NearCache> NewNearCache(const NearCacheOptions& options);

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_NEAR_CACHE_H_
