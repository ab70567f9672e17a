#include "actioncache/rpc/rpc_metrics.h"

#include <prometheus/counter.h>
#include <prometheus/histogram.h>

#include <chrono>
#include <string>

#include "absl/status/status.h"
#include "actioncache/metrics/metrics_server.h"

namespace actioncache::rpc {
namespace {

using grpc::experimental::InterceptionHookPoints;

class RpcMetrics {
 public:
  explicit RpcMetrics(prometheus::Registry& registry)
      : requests_(prometheus::BuildCounter()
                      .Name("actioncache_rpc_requests_total")
                      .Help("Finished RPCs by method and status code")
                      .Register(registry)),
        duration_(prometheus::BuildHistogram()
                      .Name("actioncache_rpc_duration_seconds")
                      .Help("RPC duration from its start to its status, by "
                            "method")
                      .Register(registry)),
        buckets_(metrics::LatencyBuckets()) {}

  void Record(const std::string& method, grpc::StatusCode code,
              double seconds) {
    requests_
        .Add({{"method", method},
              {"code", absl::StatusCodeToString(
                           static_cast<absl::StatusCode>(code))}})
        .Increment();
    duration_.Add({{"method", method}}, buckets_).Observe(seconds);
  }

 private:
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& duration_;
  const prometheus::Histogram::BucketBoundaries buckets_;
};

class RpcMetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  RpcMetricsInterceptor(RpcMetrics& metrics, const char* method)
      : metrics_(metrics),
        method_(method ? method : ""),
        start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
    if (m->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      const std::chrono::duration<double> took =
          std::chrono::steady_clock::now() - start_;
      metrics_.Record(method_, m->GetSendStatus().error_code(), took.count());
    }
    m->Proceed();
  }

 private:
  RpcMetrics& metrics_;
  const std::string method_;
  const std::chrono::steady_clock::time_point start_;
};

class RpcMetricsFactory final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit RpcMetricsFactory(prometheus::Registry& registry)
      : metrics_(registry) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new RpcMetricsInterceptor(metrics_, info->method());
  }

 private:
  RpcMetrics metrics_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcMetricsFactory(prometheus::Registry& registry) {
  return std::make_unique<RpcMetricsFactory>(registry);
}

}  // namespace actioncache::rpc
