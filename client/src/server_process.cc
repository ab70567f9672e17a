#include "actioncache/client/server_process.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "actioncache/client/channel.h"

namespace actioncache::client {

ServerProcess::ServerProcess(std::string binary, std::string health_service,
                             std::string dir, std::string name,
                             std::vector<std::string> flags)
    : binary_(std::move(binary)),
      health_service_(std::move(health_service)),
      dir_(std::move(dir)),
      name_(std::move(name)),
      flags_(std::move(flags)) {}

absl::Status ServerProcess::Start(int port) {
  const std::string port_file = dir_ + "/" + name_ + ".port";
  std::remove(port_file.c_str());
  std::vector<std::string> args = {
      absl::StrCat("--listen=127.0.0.1:", port),
      absl::StrCat("--port_file=", port_file), "--drain_grace_ms=1000"};
  args.insert(args.end(), flags_.begin(), flags_.end());
  absl::StatusOr<Subprocess> p = Subprocess::Start(binary_, args, log_path());
  if (!p.ok()) return p.status();
  process_.emplace(std::move(*p));
  absl::StatusOr<int> bound =
      process_->WaitForPortFile(port_file, absl::Seconds(60));
  if (!bound.ok()) return bound.status();
  port_ = *bound;
  client::ChannelOptions channel = health_;
  channel.target = target();
  return client::WaitForServing(client::MakeChannel(channel), health_service_,
                                absl::Seconds(30));
}

absl::StatusOr<int> ServerProcess::Stop(int sig) {
  if (!process_) return absl::FailedPreconditionError("not started");
  absl::StatusOr<int> code = process_->Stop(sig, absl::Seconds(20));
  process_.reset();
  return code;
}

absl::Status ServerProcess::Signal(int sig) {
  if (!process_ || !process_->running()) {
    return absl::FailedPreconditionError("not running");
  }
  if (kill(process_->pid(), sig) != 0) {
    return absl::InternalError(absl::StrCat("kill: ", strerror(errno)));
  }
  return absl::OkStatus();
}

std::string ServerProcess::target() const {
  return absl::StrCat("127.0.0.1:", port_);
}

int PickFreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

}  // namespace actioncache::client
