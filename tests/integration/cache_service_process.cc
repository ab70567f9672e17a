#include "cache_service_process.h"

#include "absl/strings/str_cat.h"

namespace actioncache::testing {
namespace {

std::vector<std::string> Flags(const std::string& dir,
                               std::vector<std::string> extra) {
  std::vector<std::string> flags = {absl::StrCat("--db_path=", dir, "/cache.db"),
                                    "--log_level=info"};
  flags.insert(flags.end(), extra.begin(), extra.end());
  return flags;
}

}  // namespace

CacheServiceProcess::CacheServiceProcess(std::string dir,
                                         std::vector<std::string> extra_flags)
    : ServerProcess(AC_CACHE_SERVICE_BIN, "actioncache.v1.CacheService", dir,
                    "cache_service", Flags(dir, std::move(extra_flags))) {}

std::unique_ptr<cache::Cache> CacheServiceProcess::Client(
    client::RemoteCacheOptions options) const {
  options.channel.target = target();
  options.lookup_timeout = std::max(options.lookup_timeout, absl::Seconds(5));
  return client::NewRemoteCache(options);
}

}  // namespace actioncache::testing
