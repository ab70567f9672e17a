#include "actioncache/experiment/services.h"

#include <signal.h>

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::experiment {

absl::StatusOr<std::unique_ptr<Services>> Services::Start(
    const ServicesOptions& o) {
  std::unique_ptr<Services> s(new Services(o));
  const std::string db = o.work_dir + "/cache.db";
  for (const std::string& f : {db, db + "-wal", db + "-shm"}) {
    std::remove(f.c_str());
  }
  s->cache_ = std::make_unique<client::ServerProcess>(
      o.bin_dir + "/cache_service/cache_service",
      "actioncache.v1.CacheService", o.work_dir, "cache_service",
      std::vector<std::string>{absl::StrCat("--db_path=", db), "--sync=normal",
                               absl::StrCat("--trace_out=", s->trace_path()),
                               "--log_level=warn"});
  RETURN_IF_ERROR(s->cache_->Start());
  return s;
}

Services::~Services() { StopAll().IgnoreError(); }

absl::Status Services::StartPolicyServer(const std::string& name,
                                         const std::vector<std::string>& flags) {
  std::vector<std::string> all = {absl::StrCat("--cache=", target("cache")),
                                  "--log_level=warn"};
  all.insert(all.end(), flags.begin(), flags.end());
  auto server = std::make_unique<client::ServerProcess>(
      options_.bin_dir + "/server/policy_server",
      "actioncache.v1.PolicyService", options_.work_dir, name, all);
  RETURN_IF_ERROR(server->Start());
  servers_[name] = std::move(server);
  return absl::OkStatus();
}

absl::Status Services::StopPolicyServer(const std::string& name) {
  auto it = servers_.find(name);
  if (it == servers_.end()) return absl::NotFoundError(name);
  absl::StatusOr<int> code = it->second->Stop(SIGTERM);
  servers_.erase(it);
  return code.status();
}

absl::Status Services::StopAll() {
  absl::Status first;
  for (auto& [name, server] : servers_) {
    first.Update(server->Stop(SIGTERM).status());
  }
  servers_.clear();
  if (cache_) {
    first.Update(cache_->Stop(SIGTERM).status());
    cache_.reset();
  }
  return first;
}

std::string Services::target(const std::string& name) const {
  if (name == "cache") return cache_ ? cache_->target() : "";
  auto it = servers_.find(name);
  return it == servers_.end() ? "" : it->second->target();
}

}  // namespace actioncache::experiment
