// A project server binary (cache_service, policy_server) run as a child
// process on a loopback port, for integration tests and the evaluation
// driver: start, wait until its health service reports SERVING, stop by
// signal.
#ifndef ACTIONCACHE_CLIENT_SERVER_PROCESS_H_
#define ACTIONCACHE_CLIENT_SERVER_PROCESS_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "actioncache/client/channel.h"
#include "actioncache/common/subprocess.h"

namespace actioncache::client {

// Thread-safety: control (Start/Stop) from one thread.
class ServerProcess {
 public:
  // `dir` keeps the port file and `name`.log across restarts.
  ServerProcess(std::string binary, std::string health_service,
                std::string dir, std::string name,
                std::vector<std::string> flags);

  // The health check after start connects with these credentials (a
  // server started with --tls_cert); the target is filled in.
  void set_health_credentials(const ChannelOptions& c) { health_ = c; }

  // Starts on 127.0.0.1:`port` (0: any free port) and waits for SERVING.
  absl::Status Start(int port = 0);
  // Sends `sig`; returns the exit status (128 + signal if killed).
  absl::StatusOr<int> Stop(int sig);
  // Sends `sig` and returns at once (SIGSTOP, SIGCONT).
  absl::Status Signal(int sig);

  int port() const { return port_; }
  std::string target() const;
  std::string log_path() const { return dir_ + "/" + name_ + ".log"; }
  const std::string& dir() const { return dir_; }

 private:
  const std::string binary_, health_service_, dir_, name_;
  const std::vector<std::string> flags_;
  std::optional<Subprocess> process_;
  ChannelOptions health_;
  int port_ = 0;
};

// A loopback port that was free a moment ago (for servers that must come
// back on the same address after a restart).
int PickFreePort();

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_SERVER_PROCESS_H_
