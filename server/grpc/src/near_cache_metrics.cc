#include "actioncache/policy_grpc/near_cache_metrics.h"

#include "absl/time/time.h"

namespace actioncache::policy_grpc {
namespace {

prometheus::Gauge& GaugeOf(prometheus::Registry& r, const char* name,
                           const char* help) {
  return prometheus::BuildGauge().Name(name).Help(help).Register(r).Add({});
}

prometheus::Counter* CounterOf(prometheus::Registry& r, const char* name,
                               const char* help) {
  return &prometheus::BuildCounter().Name(name).Help(help).Register(r).Add({});
}

}  // namespace

void NearCacheMetrics::Total::Set(int64_t now) {
  if (now > seen) counter->Increment(static_cast<double>(now - seen));
  seen = now;
}

NearCacheMetrics::NearCacheMetrics(prometheus::Registry& r)
    : synced_(GaugeOf(r, "actioncache_near_cache_synced",
                      "1 once the near cache has its first snapshot")),
      connected_(GaugeOf(r, "actioncache_near_cache_connected",
                         "1 while the near cache follows the change stream")),
      staleness_(GaugeOf(r, "actioncache_near_cache_staleness_seconds",
                         "How stale the near cache may be; 0 while following")),
      entries_(GaugeOf(r, "actioncache_near_cache_entries",
                       "Entries in the near cache")),
      sequence_(GaugeOf(r, "actioncache_near_cache_sequence",
                        "Last change sequence the near cache applied")),
      snapshots_{CounterOf(r, "actioncache_near_cache_snapshots_total",
                           "Snapshots the near cache received")},
      reconnects_{CounterOf(r, "actioncache_near_cache_reconnects_total",
                            "Change streams the near cache reopened")},
      local_{CounterOf(r, "actioncache_near_cache_local_lookups_total",
                       "Lookups the near cache answered itself")},
      unknown_episode_{CounterOf(
          r, "actioncache_near_cache_unknown_episode_lookups_total",
          "Lookups sent to the cache service because their episode was not "
          "yet known open in the near cache")},
      reported_{CounterOf(r, "actioncache_near_cache_reported_lookups_total",
                          "Local lookups reported to the cache service")},
      dropped_{CounterOf(r, "actioncache_near_cache_dropped_reports_total",
                         "Local lookups whose report was lost or dropped")} {}

void NearCacheMetrics::Update(const client::ReplicaStatus& s) {
  synced_.Set(s.synced ? 1 : 0);
  connected_.Set(s.connected ? 1 : 0);
  staleness_.Set(absl::ToDoubleSeconds(s.staleness));
  entries_.Set(static_cast<double>(s.entries));
  sequence_.Set(static_cast<double>(s.sequence));
  snapshots_.Set(s.snapshots);
  reconnects_.Set(s.reconnects);
  local_.Set(s.lookups_local);
  unknown_episode_.Set(s.lookups_unknown_episode);
  reported_.Set(s.reports_sent);
  dropped_.Set(s.reports_dropped);
}

}  // namespace actioncache::policy_grpc
