// What both servers (cache_service, policy_server) do around their own
// work: the flags they share, start-up, serving until a shutdown signal,
// and their once-a-second maintenance thread.
//
//   int main(int argc, char** argv) {
//     if (!InitServerProcess(argc, argv, "usage ...")) return 1;
//     ServerOptions options = ServerOptionsFromFlags(listen, "my.Service");
//     ... start the runner, recover state, SetServing(true) ...
//     Periodic maintenance(absl::Seconds(1), [&] { ... });
//     ServeUntilShutdown(*runner, [&] { service.StartDraining(); });
//   }  // maintenance stops before the caller's final steps
//
// The shared flags: --health_listen, --port_file, --max_message_bytes,
// --drain_grace_ms, --metrics_listen, --log_level. Each main keeps
// --listen, whose default port is its own.
#ifndef ACTIONCACHE_RPC_SERVER_FLAGS_H_
#define ACTIONCACHE_RPC_SERVER_FLAGS_H_

#include <functional>
#include <string>
#include <thread>

#include "absl/synchronization/notification.h"
#include "absl/time/time.h"
#include "actioncache/rpc/server_runner.h"

namespace actioncache::rpc {

// Parses the flags (--help lists the main's and the shared ones), applies
// --log_level and TuneServerProcess, and blocks the shutdown signals.
// Call first in main. False, after logging why, on a bad --log_level.
bool InitServerProcess(int argc, char** argv, const std::string& usage);

// ServerOptions from the shared flags, with `listen` and the name that
// grpc.health.v1 reports (e.g. "actioncache.v1.CacheService").
ServerOptions ServerOptionsFromFlags(const std::string& listen,
                                     const std::string& health_service);

// --metrics_listen: host:port of /metrics, or empty for none.
std::string MetricsListenFromFlags();

// Waits for SIGTERM or SIGINT (InitServerProcess blocked them), then
// drains `runner`, calling `stop_new_calls` first (ServerRunner::Drain).
void ServeUntilShutdown(ServerRunner& runner,
                        const std::function<void()>& stop_new_calls);

// Runs `tick` every `period` on its own thread until destroyed; the
// destructor waits for a tick in progress.
//
// Thread-safety: construct and destroy from one thread; `tick` runs on
// the periodic thread only.
class Periodic {
 public:
  Periodic(absl::Duration period, std::function<void()> tick);
  ~Periodic();
  Periodic(const Periodic&) = delete;
  Periodic& operator=(const Periodic&) = delete;

 private:
  absl::Notification stop_;
  std::thread thread_;
};

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_SERVER_FLAGS_H_
