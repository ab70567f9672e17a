#include "cache_service_process.h"

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "actioncache/client/channel.h"

namespace actioncache::testing {

CacheServiceProcess::CacheServiceProcess(std::string dir,
                                         std::vector<std::string> extra_flags)
    : dir_(std::move(dir)), extra_flags_(std::move(extra_flags)) {}

absl::Status CacheServiceProcess::Start() {
  const std::string port_file = dir_ + "/port";
  std::remove(port_file.c_str());
  std::vector<std::string> args = {
      "--listen=127.0.0.1:0", absl::StrCat("--port_file=", port_file),
      absl::StrCat("--db_path=", dir_, "/cache.db"), "--log_level=info", "--drain_grace_ms=1000"};
  args.insert(args.end(), extra_flags_.begin(), extra_flags_.end());
  absl::StatusOr<Subprocess> p =
      Subprocess::Start(AC_CACHE_SERVICE_BIN, args, log_path());
  if (!p.ok()) return p.status();
  process_.emplace(std::move(*p));
  absl::StatusOr<int> port = process_->WaitForPortFile(port_file,
                                                       absl::Seconds(20));
  if (!port.ok()) return port.status();
  port_ = *port;
  client::ChannelOptions channel;
  channel.target = target();
  return client::WaitForServing(client::MakeChannel(channel),
                                "actioncache.v1.CacheService",
                                absl::Seconds(20));
}

absl::StatusOr<int> CacheServiceProcess::Stop(int sig) {
  if (!process_) return absl::FailedPreconditionError("not started");
  absl::StatusOr<int> code = process_->Stop(sig, absl::Seconds(20));
  process_.reset();
  return code;
}

std::string CacheServiceProcess::target() const {
  return absl::StrCat("127.0.0.1:", port_);
}

std::unique_ptr<cache::Cache> CacheServiceProcess::Client(
    client::RemoteCacheOptions options) const {
  options.channel.target = target();
  options.lookup_timeout = std::max(options.lookup_timeout, absl::Seconds(5));
  return client::NewRemoteCache(options);
}

}  // namespace actioncache::testing
