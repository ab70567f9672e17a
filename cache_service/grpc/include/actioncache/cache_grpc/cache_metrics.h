// The cache's state as Prometheus metrics, read at each scrape from
// Cache::ListNamespaces and GetStats (so they cost nothing between
// scrapes), one series per namespace:
//
//   actioncache_cache_entries{namespace}                  gauge
//   actioncache_cache_capacity{namespace}                 gauge
//   actioncache_cache_pending_episodes{namespace}         gauge
//   actioncache_cache_pending_entries{namespace}          gauge
//   actioncache_cache_lookups_total{namespace, result}    counter (hit, miss)
//   actioncache_cache_hit_similarity_sum{namespace}       counter
//   actioncache_cache_commits_total{namespace}            counter
//   actioncache_cache_aborts_total{namespace}             counter
//   actioncache_cache_expired_episodes_total{namespace}   counter
//   actioncache_cache_evictions_total{namespace}          counter
//   actioncache_cache_committed_entries_total{namespace}  counter
//   actioncache_cache_purged_entries_total{namespace}     counter
//
// Counters restart from the last checkpoint after a restart.
//
// NewStoreWriteMetrics times the store's durable writes as they happen:
//
//   actioncache_store_write_seconds{op}        histogram
//   actioncache_store_write_failures_total{op} counter
//
// op: commit, outcome, evict, purge, checkpoint, namespace.
// Thread-safety: Collect and the observer may run concurrently with cache
// calls and with each other.
#ifndef ACTIONCACHE_CACHE_GRPC_CACHE_METRICS_H_
#define ACTIONCACHE_CACHE_GRPC_CACHE_METRICS_H_

#include <prometheus/collectable.h>
#include <prometheus/registry.h>

#include <memory>

#include "actioncache/cache/local_cache.h"

namespace actioncache::cache_grpc {

// `cache` is not owned and must outlive the collector's use.
std::shared_ptr<prometheus::Collectable> NewCacheCollector(cache::Cache* cache);

// An observer for CacheOptions::store_observer that records into
// `registry`, which must outlive it.
cache::StoreObserver NewStoreWriteMetrics(prometheus::Registry& registry);

}  // namespace actioncache::cache_grpc

#endif  // ACTIONCACHE_CACHE_GRPC_CACHE_METRICS_H_
