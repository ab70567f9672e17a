// The near cache's state as Prometheus series (docs/METRICS.md):
//   actioncache_near_cache_synced              1 once a snapshot arrived
//   actioncache_near_cache_connected           1 while following the stream
//   actioncache_near_cache_staleness_seconds   0 while following
//   actioncache_near_cache_entries             entries in the replica
//   actioncache_near_cache_sequence            last change applied
//   actioncache_near_cache_snapshots_total, _reconnects_total,
//   _local_lookups_total, _unknown_episode_lookups_total,
//   _reported_lookups_total, _dropped_reports_total
//
// Thread-safety: Update from one thread at a time (the server's
// maintenance loop); the registry is read concurrently by the scraper.
#ifndef ACTIONCACHE_POLICY_GRPC_NEAR_CACHE_METRICS_H_
#define ACTIONCACHE_POLICY_GRPC_NEAR_CACHE_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/registry.h>

#include "actioncache/client/near_cache.h"

namespace actioncache::policy_grpc {

class NearCacheMetrics {
 public:
  // The registry must outlive this.
  explicit NearCacheMetrics(prometheus::Registry& registry);
  void Update(const client::ReplicaStatus& status);

 private:
  struct Total {
    prometheus::Counter* counter;
    int64_t seen = 0;
    void Set(int64_t now);
  };
  prometheus::Gauge& synced_;
  prometheus::Gauge& connected_;
  prometheus::Gauge& staleness_;
  prometheus::Gauge& entries_;
  prometheus::Gauge& sequence_;
  Total snapshots_, reconnects_, local_, unknown_episode_, reported_, dropped_;
};

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_NEAR_CACHE_METRICS_H_
