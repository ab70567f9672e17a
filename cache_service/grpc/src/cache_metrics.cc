#include "actioncache/cache_grpc/cache_metrics.h"

#include <prometheus/counter.h>
#include <prometheus/histogram.h>
#include <prometheus/metric_family.h>

#include <array>

#include <functional>
#include <string>
#include <vector>

#include "actioncache/metrics/metrics_server.h"

namespace actioncache::cache_grpc {
namespace {

struct Series {
  const char* name;
  const char* help;
  prometheus::MetricType type;
  std::function<double(const cache::NamespaceStats&)> value;
};

std::vector<Series> AllSeries() {
  using T = prometheus::MetricType;
  using S = cache::NamespaceStats;
  return {
      {"actioncache_cache_entries", "Committed entries", T::Gauge,
       [](const S& s) { return double(s.entries); }},
      {"actioncache_cache_capacity", "Capacity C in entries", T::Gauge,
       [](const S& s) { return double(s.capacity); }},
      {"actioncache_cache_pending_episodes", "Open episodes with staged entries",
       T::Gauge, [](const S& s) { return double(s.pending_episodes); }},
      {"actioncache_cache_pending_entries", "Staged, uncommitted entries",
       T::Gauge, [](const S& s) { return double(s.pending_entries); }},
      {"actioncache_cache_hit_similarity_sum",
       "Sum of the top-1 similarity of hits (divide by hits for the mean)",
       T::Counter, [](const S& s) { return s.hit_similarity_sum; }},
      {"actioncache_cache_commits_total", "Episodes committed", T::Counter,
       [](const S& s) { return double(s.commits); }},
      {"actioncache_cache_aborts_total", "Episodes aborted", T::Counter,
       [](const S& s) { return double(s.aborts); }},
      {"actioncache_cache_expired_episodes_total",
       "Open episodes dropped after their TTL", T::Counter,
       [](const S& s) { return double(s.expired); }},
      {"actioncache_cache_evictions_total",
       "Entries evicted by the replacement policy", T::Counter,
       [](const S& s) { return double(s.evictions); }},
      {"actioncache_cache_committed_entries_total", "Entries ever committed",
       T::Counter, [](const S& s) { return double(s.committed_entries_total); }},
      {"actioncache_cache_purged_entries_total", "Entries removed by Purge",
       T::Counter, [](const S& s) { return double(s.purged); }},
  };
}

prometheus::ClientMetric Sample(prometheus::MetricType type, double v,
                                std::vector<prometheus::ClientMetric::Label> l) {
  prometheus::ClientMetric m;
  m.label = std::move(l);
  if (type == prometheus::MetricType::Gauge) {
    m.gauge.value = v;
  } else {
    m.counter.value = v;
  }
  return m;
}

// Thread-safety: Cache calls are thread-safe; the collector holds no state.
class CacheCollector final : public prometheus::Collectable {
 public:
  explicit CacheCollector(cache::Cache* cache)
      : cache_(cache), series_(AllSeries()) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    std::vector<prometheus::MetricFamily> families;
    for (const Series& s : series_) {
      families.push_back({s.name, s.help, s.type, {}});
    }
    prometheus::MetricFamily lookups{
        "actioncache_cache_lookups_total", "Lookups by result (hit: s >= T_hit)",
        prometheus::MetricType::Counter, {}};
    auto namespaces = cache_->ListNamespaces();
    if (!namespaces.ok()) return families;
    for (const cache::NamespaceInfo& ns : *namespaces) {
      auto stats = cache_->GetStats(ns.name);
      if (!stats.ok()) continue;
      for (size_t i = 0; i < families.size(); ++i) {
        const Series& s = series_[i];
        families[i].metric.push_back(
            Sample(s.type, s.value(*stats), {{"namespace", ns.name}}));
      }
      for (const auto& [result, n] :
           {std::pair{"hit", stats->hits}, std::pair{"miss", stats->misses}}) {
        lookups.metric.push_back(
            Sample(prometheus::MetricType::Counter, double(n),
                   {{"namespace", ns.name}, {"result", result}}));
      }
    }
    families.push_back(std::move(lookups));
    return families;
  }

 private:
  cache::Cache* const cache_;
  const std::vector<Series> series_;
};

// One histogram and one failure counter per kind of write, made at start.
struct StoreWriteSeries {
  static constexpr int kKinds = 6;
  std::array<prometheus::Histogram*, kKinds> seconds{};
  std::array<prometheus::Counter*, kKinds> failures{};
};

}  // namespace

std::shared_ptr<prometheus::Collectable> NewCacheCollector(cache::Cache* cache) {
  return std::make_shared<CacheCollector>(cache);
}

cache::StoreObserver NewStoreWriteMetrics(prometheus::Registry& registry) {
  auto& seconds = prometheus::BuildHistogram()
                      .Name("actioncache_store_write_seconds")
                      .Help("A durable store write, its transaction and sync")
                      .Register(registry);
  auto& failures = prometheus::BuildCounter()
                       .Name("actioncache_store_write_failures_total")
                       .Help("Durable store writes that failed")
                       .Register(registry);
  auto series = std::make_shared<StoreWriteSeries>();
  for (int i = 0; i < StoreWriteSeries::kKinds; ++i) {
    const std::string op = cache::StoreWriteName(cache::StoreWrite(i));
    series->seconds[i] = &seconds.Add({{"op", op}}, metrics::LatencyBuckets());
    series->failures[i] = &failures.Add({{"op", op}});
  }
  return [series](cache::StoreWrite write, absl::Duration took, bool ok) {
    const int i = static_cast<int>(write);
    series->seconds[i]->Observe(absl::ToDoubleSeconds(took));
    if (!ok) series->failures[i]->Increment();
  };
}

}  // namespace actioncache::cache_grpc
