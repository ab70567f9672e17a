#include "actioncache/rpc/server_flags.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "absl/flags/flag.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/rpc/log_level.h"
#include "actioncache/rpc/process_tuning.h"

ABSL_FLAG(std::string, health_listen, "",
          "host:port of a plaintext port serving only grpc.health.v1, for "
          "probes that cannot speak TLS (e.g. 0.0.0.0:50053); empty: none");
ABSL_FLAG(std::string, port_file, "",
          "if set, write the bound port to this file once listening");
ABSL_FLAG(int32_t, max_message_bytes, 16 << 20,
          "largest request or response in bytes (RESOURCE_EXHAUSTED above)");
ABSL_FLAG(int64_t, drain_grace_ms, 5000,
          "on SIGTERM or SIGINT, how long in-flight calls may take before "
          "cancellation; idle client connections are closed at this deadline "
          "too");
ABSL_FLAG(std::string, metrics_listen, "",
          "host:port of the Prometheus /metrics endpoint (e.g. "
          "127.0.0.1:9461); empty: no metrics");
ABSL_FLAG(std::string, log_level, "info",
          "trace, debug, info, warn, error, critical or off");

namespace actioncache::rpc {

bool InitServerProcess(int argc, char** argv, const std::string& usage) {
  ParseProgramFlags(argc, argv, usage, {"main.cc", "rpc/src/server_flags.cc"});
  if (absl::Status s = SetLogLevel(absl::GetFlag(FLAGS_log_level)); !s.ok()) {
    spdlog::critical("{}", s.ToString());
    return false;
  }
  TuneServerProcess();
  BlockShutdownSignals();
  return true;
}

ServerOptions ServerOptionsFromFlags(const std::string& listen,
                                     const std::string& health_service) {
  ServerOptions o;
  o.listen = listen;
  o.port_file = absl::GetFlag(FLAGS_port_file);
  o.health_listen = absl::GetFlag(FLAGS_health_listen);
  o.max_message_bytes = absl::GetFlag(FLAGS_max_message_bytes);
  o.drain_grace = absl::Milliseconds(absl::GetFlag(FLAGS_drain_grace_ms));
  o.health_service = health_service;
  return o;
}

std::string MetricsListenFromFlags() {
  return absl::GetFlag(FLAGS_metrics_listen);
}

void ServeUntilShutdown(ServerRunner& runner,
                        const std::function<void()>& stop_new_calls) {
  const int sig = WaitForShutdownSignal();
  spdlog::info("signal {}: draining", sig);
  runner.Drain(stop_new_calls);
  spdlog::info("drained");
}

Periodic::Periodic(absl::Duration period, std::function<void()> tick)
    : thread_([this, period, tick = std::move(tick)] {
        while (!stop_.WaitForNotificationWithTimeout(period)) tick();
      }) {}

Periodic::~Periodic() {
  stop_.Notify();
  thread_.join();
}

}  // namespace actioncache::rpc
