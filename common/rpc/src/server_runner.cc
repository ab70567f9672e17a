#include "actioncache/rpc/server_runner.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "actioncache/rpc/rpc_metrics.h"

namespace actioncache::rpc {
namespace {

absl::Status WritePortFile(const std::string& path, int port) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << port << "\n";
    if (!out.good()) {
      return absl::InternalError(absl::StrCat("cannot write ", tmp));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    return absl::InternalError(absl::StrCat("cannot rename ", tmp));
  }
  return absl::OkStatus();
}

void Configure(const ServerOptions& o, grpc::ServerBuilder& b) {
  // gRPC sets SO_REUSEPORT by default, which lets a second server bind
  // the same port and silently take half the connections; a cache service
  // must own its port, so a clash fails at start-up instead.
  b.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  b.SetMaxReceiveMessageSize(o.max_message_bytes);
  b.SetMaxSendMessageSize(o.max_message_bytes);
  if (o.max_concurrent_streams > 0) {
    b.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS,
                         o.max_concurrent_streams);
  }
  // Robots keep channels open for hours; let their keepalive pings through
  // (every 10 s at most) instead of answering GOAWAY too_many_pings.
  b.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                       10000);
  b.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
}

}  // namespace

ServerRunner::ServerRunner(const ServerOptions& options,
                           std::unique_ptr<grpc::Server> s, int port)
    : options_(options), server_(std::move(s)), port_(port) {}

ServerRunner::~ServerRunner() { Drain(); }

absl::StatusOr<std::unique_ptr<ServerRunner>> ServerRunner::Start(
    const ServerOptions& options, const std::vector<grpc::Service*>& services) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen,
                           options.credentials
                               ? options.credentials
                               : grpc::InsecureServerCredentials(),
                           &port);
  Configure(options, builder);
  if (options.metrics) {
    std::vector<
        std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>>
        creators;
    creators.push_back(NewRpcMetricsFactory(*options.metrics));
    builder.experimental().SetInterceptorCreators(std::move(creators));
  }
  for (grpc::Service* s : services) builder.RegisterService(s);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", options.listen));
  }
  std::unique_ptr<ServerRunner> runner(
      new ServerRunner(options, std::move(server), port));
  if (!options.health_listen.empty()) {
    if (absl::Status s = runner->StartHealthPort(); !s.ok()) return s;
  }
  runner->SetServing(false);
  if (!options.port_file.empty()) {
    absl::Status s = WritePortFile(options.port_file, port);
    if (!s.ok()) return s;
  }
  return runner;
}

// A server of its own with no service but the default health service.
absl::Status ServerRunner::StartHealthPort() {
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options_.health_listen,
                           grpc::InsecureServerCredentials(), &health_port_);
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(4096);
  health_server_ = builder.BuildAndStart();
  if (!health_server_ || health_port_ == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", options_.health_listen));
  }
  return absl::OkStatus();
}

void ServerRunner::SetServing(bool serving) {
  for (grpc::Server* s : {server_.get(), health_server_.get()}) {
    grpc::HealthCheckServiceInterface* health =
        s ? s->GetHealthCheckService() : nullptr;
    if (!health) continue;
    health->SetServingStatus(serving);
    if (!options_.health_service.empty()) {
      health->SetServingStatus(options_.health_service, serving);
    }
  }
}

void ServerRunner::Drain(const std::function<void()>& stop_new_calls) {
  if (drained_) return;
  drained_ = true;
  const absl::Time deadline = absl::Now() + options_.drain_grace;
  SetServing(false);
  if (stop_new_calls) {
    stop_new_calls();
    absl::SleepFor(std::min(options_.lame_duck, options_.drain_grace));
  }
  for (grpc::Server* s : {server_.get(), health_server_.get()}) {
    if (s == nullptr) continue;
    if (auto* health = s->GetHealthCheckService()) health->Shutdown();
  }
  server_->Shutdown(absl::ToChronoTime(deadline));
  server_->Wait();
  if (health_server_) {
    health_server_->Shutdown(absl::ToChronoTime(absl::Now()));
    health_server_->Wait();
  }
}

void BlockShutdownSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int WaitForShutdownSignal() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  int sig = 0;
  while (sigwait(&set, &sig) != 0) {
  }
  return sig;
}

}  // namespace actioncache::rpc
