// Prometheus text exposition (prometheus-cpp's TextSerializer) on
// http://LISTEN/metrics, served by cpp-httplib on threads of its own, of
// any number of collectables (a prometheus::Registry, or a collector that
// reads state at each scrape).
//
//   auto registry = std::make_shared<prometheus::Registry>();
//   ASSIGN_OR_RETURN(auto metrics, MetricsServer::Start("127.0.0.1:9464",
//                                                       {registry}));
//
// Naming (docs/METRICS.md): an "actioncache_" prefix, counters ending in
// "_total", durations in seconds ("_seconds" histograms).
//
// Thread-safety: metrics may be updated from any thread while served; the
// collectables must outlive the server.
#ifndef ACTIONCACHE_METRICS_METRICS_SERVER_H_
#define ACTIONCACHE_METRICS_METRICS_SERVER_H_

#include <prometheus/collectable.h>
#include <prometheus/histogram.h>

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace actioncache::metrics {

class MetricsServer {
 public:
  // UNAVAILABLE when `listen` (host:port; port 0 picks one) cannot be bound.
  static absl::StatusOr<std::unique_ptr<MetricsServer>> Start(
      const std::string& listen,
      const std::vector<std::shared_ptr<prometheus::Collectable>>& collectables);
  // Stops serving; a scrape in progress finishes first.
  ~MetricsServer();

  int port() const { return port_; }
  // The page /metrics serves.
  std::string Render() const;

 private:
  explicit MetricsServer(
      std::vector<std::shared_ptr<prometheus::Collectable>> collectables);

  const std::vector<std::shared_ptr<prometheus::Collectable>> collectables_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  int port_ = 0;
};

// Bucket bounds for latencies in seconds: 50 us to 10 s, about 2.5 per
// decade (50, 100, 250, 500 us, 1, 2.5, 5, 10, 25, ... ms, ... 10 s).
prometheus::Histogram::BucketBoundaries LatencyBuckets();

}  // namespace actioncache::metrics

#endif  // ACTIONCACHE_METRICS_METRICS_SERVER_H_
