#include "actioncache/metrics/metrics_server.h"

#include <httplib.h>
#include <prometheus/text_serializer.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace actioncache::metrics {
namespace {

absl::StatusOr<std::pair<std::string, int>> HostPort(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos ||
      !absl::SimpleAtoi(listen.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics address '", listen, "' is not host:port"));
  }
  return std::make_pair(listen.substr(0, colon), port);
}

}  // namespace

MetricsServer::MetricsServer(
    std::vector<std::shared_ptr<prometheus::Collectable>> collectables)
    : collectables_(std::move(collectables)),
      http_(std::make_unique<httplib::Server>()) {}

MetricsServer::~MetricsServer() {
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string MetricsServer::Render() const {
  std::vector<prometheus::MetricFamily> families;
  for (const auto& c : collectables_) {
    for (auto& f : c->Collect()) families.push_back(std::move(f));
  }
  return prometheus::TextSerializer().Serialize(families);
}

absl::StatusOr<std::unique_ptr<MetricsServer>> MetricsServer::Start(
    const std::string& listen,
    const std::vector<std::shared_ptr<prometheus::Collectable>>& collectables) {
  auto hp = HostPort(listen);
  if (!hp.ok()) return hp.status();
  std::unique_ptr<MetricsServer> server(new MetricsServer(collectables));
  MetricsServer* self = server.get();
  server->http_->Get("/metrics", [self](const httplib::Request&,
                                        httplib::Response& res) {
    res.set_content(self->Render(), "text/plain; version=0.0.4");
  });
  const auto& [host, port] = *hp;
  server->port_ = port == 0 ? server->http_->bind_to_any_port(host)
                            : (server->http_->bind_to_port(host, port) ? port : -1);
  if (server->port_ <= 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve metrics on ", listen));
  }
  server->thread_ = std::thread([self] { self->http_->listen_after_bind(); });
  return server;
}

prometheus::Histogram::BucketBoundaries LatencyBuckets() {
  return {5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 0.01, 0.025,
          0.05, 0.1,  0.25,   0.5,  1.0,  2.5,    5.0,  10.0};
}

}  // namespace actioncache::metrics
