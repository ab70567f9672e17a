// The real cache_service binary on a loopback port, for integration tests.
#ifndef ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_
#define ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/cache/cache.h"
#include "actioncache/client/remote_cache.h"
#include "support/subprocess.h"

namespace actioncache::testing {

// Thread-safety: control (Start/Stop) from one thread; Client() objects
// may be used from any thread.
class CacheServiceProcess {
 public:
  // `dir` holds the database, port file and log across restarts.
  explicit CacheServiceProcess(std::string dir,
                               std::vector<std::string> extra_flags = {});

  // Starts the binary on 127.0.0.1:0 and waits until it reports SERVING.
  absl::Status Start();
  // Sends `sig` and returns the exit status (128 + signal if killed).
  absl::StatusOr<int> Stop(int sig);

  std::string target() const;
  std::unique_ptr<cache::Cache> Client(
      client::RemoteCacheOptions options = {}) const;
  std::string log_path() const { return dir_ + "/cache_service.log"; }

 private:
  const std::string dir_;
  const std::vector<std::string> extra_flags_;
  std::optional<Subprocess> process_;
  int port_ = 0;
};

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_CACHE_SERVICE_PROCESS_H_
