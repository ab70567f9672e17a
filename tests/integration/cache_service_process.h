// The real cache_service binary on a loopback port, for integration tests.
#ifndef ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_
#define ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_

#include <memory>
#include <string>
#include <vector>

#include "actioncache/cache/cache.h"
#include "actioncache/client/remote_cache.h"
#include "server_process.h"

namespace actioncache::testing {

// Thread-safety: control from one thread; Client() objects may be used
// from any thread.
class CacheServiceProcess : public ServerProcess {
 public:
  // `dir` holds the database, port file and log across restarts.
  explicit CacheServiceProcess(std::string dir,
                               std::vector<std::string> extra_flags = {});

  std::unique_ptr<cache::Cache> Client(
      client::RemoteCacheOptions options = {}) const;
};

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_
