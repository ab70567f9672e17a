// Per-RPC Prometheus metrics of a gRPC server, recorded by a server
// interceptor (ServerOptions::metrics turns it on):
//
//   actioncache_rpc_requests_total{method, code}   counter: finished calls
//   actioncache_rpc_duration_seconds{method}       histogram: from the
//                                                  call's start to its status
//
// `method` is the full gRPC name ("/actioncache.v1.PolicyService/Predict"),
// `code` the status name ("OK", "INVALID_ARGUMENT", ...).
//
// Thread-safety: the factory and its interceptors may be used from any
// thread; the registry must outlive the server.
#ifndef ACTIONCACHE_RPC_RPC_METRICS_H_
#define ACTIONCACHE_RPC_RPC_METRICS_H_

#include <grpcpp/support/server_interceptor.h>
#include <prometheus/registry.h>

#include <memory>

namespace actioncache::rpc {

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcMetricsFactory(prometheus::Registry& registry);

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_RPC_METRICS_H_
