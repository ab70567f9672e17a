// The services an experiment runs against, as real child processes on
// loopback ports: one cache_service (recording its query trace) and any
// number of named policy_servers that share it.
//
//   ASSIGN_OR_RETURN(auto s, Services::Start(options));
//   RETURN_IF_ERROR(s->StartPolicyServer("main", {"--model=p.pt", ...}));
//   fleet_options.policy_target = s->target("main");
//
// Thread-safety: control from one thread; targets may be read anywhere
// once started.
#ifndef ACTIONCACHE_EXPERIMENT_SERVICES_H_
#define ACTIONCACHE_EXPERIMENT_SERVICES_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/client/server_process.h"

namespace actioncache::experiment {

struct ServicesOptions {
  std::string bin_dir;   // holds cache_service/ and server/ build outputs
  std::string work_dir;  // logs, port files, the cache database, the trace
};

class Services {
 public:
  // Starts cache_service on a fresh database, tracing to trace_path().
  static absl::StatusOr<std::unique_ptr<Services>> Start(
      const ServicesOptions& options);
  ~Services();

  // Starts a policy_server called `name` using the shared cache, with
  // `flags` added (model, namespace, capacity, ...).
  absl::Status StartPolicyServer(const std::string& name,
                                 const std::vector<std::string>& flags);
  absl::Status StopPolicyServer(const std::string& name);
  // Stops everything (SIGTERM: the trace is flushed).
  absl::Status StopAll();

  std::string target(const std::string& name) const;  // "cache" or a server
  std::string trace_path() const { return options_.work_dir + "/cache.trace"; }

 private:
  explicit Services(ServicesOptions options) : options_(std::move(options)) {}

  const ServicesOptions options_;
  std::unique_ptr<client::ServerProcess> cache_;
  std::map<std::string, std::unique_ptr<client::ServerProcess>> servers_;
};

}  // namespace actioncache::experiment

#endif  // ACTIONCACHE_EXPERIMENT_SERVICES_H_
