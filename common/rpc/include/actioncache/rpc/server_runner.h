// Start-up and shutdown shared by the project's gRPC servers: listening
// port (with a port file for tests and launchers), message-size limits,
// keepalive policy, grpc.health.v1, server reflection, and a graceful
// drain on SIGTERM / SIGINT.
//
//   BlockShutdownSignals();                 // first thing in main
//   ASSIGN_OR_RETURN(auto runner, ServerRunner::Start(options, {&service}));
//   ... recover state ...; runner->SetServing(true);
//   WaitForShutdownSignal();
//   runner->Drain([&] { service.StartDraining(); });  // see Drain
//
// Thread-safety: SetServing may be called from any thread; Drain once.
#ifndef ACTIONCACHE_RPC_SERVER_RUNNER_H_
#define ACTIONCACHE_RPC_SERVER_RUNNER_H_

#include <grpcpp/grpcpp.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace prometheus {
class Registry;
}

namespace actioncache::rpc {

struct ServerOptions {
  // host:port; port 0 picks a free one (see port_file).
  std::string listen = "127.0.0.1:0";
  // When set, the bound port is written here (atomically) once listening.
  std::string port_file;
  // Largest request or response; larger ones get RESOURCE_EXHAUSTED.
  int max_message_bytes = 16 << 20;
  // Concurrent streams per connection; 0 keeps gRPC's default.
  int max_concurrent_streams = 0;
  // In-flight calls get this long to finish on shutdown before they are
  // cancelled.
  absl::Duration drain_grace = absl::Seconds(5);
  // The first part of the drain (at most drain_grace) in which the server
  // still accepts connections but answers new calls UNAVAILABLE (through
  // the services' own stop hook), so clients move to another replica with
  // a status they retry, before gRPC's shutdown, which cancels the calls
  // that reach it while it starts.
  absl::Duration lame_duck = absl::Milliseconds(250);
  // Name reported by grpc.health.v1 besides "" (the whole server).
  std::string health_service;
  // host:port of a second, plaintext port that serves grpc.health.v1 and
  // nothing else, for probes that cannot speak TLS (the kubelet's gRPC
  // probes, a container healthcheck); empty: none. It answers only the
  // serving status, so it needs no credentials.
  std::string health_listen;
  // TLS (Authenticator::ServerCredentials); null: plaintext.
  std::shared_ptr<grpc::ServerCredentials> credentials;
  // Per-RPC metrics into this registry (rpc_metrics.h); null: none. Not
  // owned; must outlive the server.
  prometheus::Registry* metrics = nullptr;
};

class ServerRunner {
 public:
  // Builds and starts the server, NOT_SERVING until SetServing(true).
  static absl::StatusOr<std::unique_ptr<ServerRunner>> Start(
      const ServerOptions& options, const std::vector<grpc::Service*>& services);
  ~ServerRunner();

  int port() const { return port_; }
  // The health port's, or 0 without health_listen.
  int health_port() const { return health_port_; }
  void SetServing(bool serving);
  // Health goes NOT_SERVING and `stop_new_calls` runs (the services then
  // answer new calls UNAVAILABLE); after the lame duck, gRPC shuts down:
  // in-flight calls finish, all within drain_grace, and the server stops.
  // Idempotent.
  void Drain(const std::function<void()>& stop_new_calls = nullptr);

 private:
  ServerRunner(const ServerOptions& options, std::unique_ptr<grpc::Server> s,
               int port);
  absl::Status StartHealthPort();

  const ServerOptions options_;
  std::unique_ptr<grpc::Server> server_;
  const int port_;
  std::unique_ptr<grpc::Server> health_server_;  // null without health_listen
  int health_port_ = 0;
  bool drained_ = false;
};

// Blocks SIGTERM and SIGINT in the calling thread and every thread it
// creates afterwards, so WaitForShutdownSignal can take them synchronously.
void BlockShutdownSignals();
// Waits for SIGTERM or SIGINT; returns the signal number.
int WaitForShutdownSignal();

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_SERVER_RUNNER_H_
