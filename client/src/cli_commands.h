// Subcommands of actioncache_cli, each a function of the parsed
// positional arguments that prints its answer.
#ifndef ACTIONCACHE_CLIENT_CLI_COMMANDS_H_
#define ACTIONCACHE_CLIENT_CLI_COMMANDS_H_

#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "actioncache/cache/cache.h"

namespace actioncache::client {

struct CliContext {
  cache::Cache* cache = nullptr;      // not owned
  std::vector<std::string> args;      // positional arguments after the verb
  cache::NamespaceConfig ns_config;   // from flags, for ns-create
  cache::NamespaceUpdate ns_update;   // from flags, for ns-update
  std::ostream* out = nullptr;
  uint64_t seed = 1;                  // random keys and values (lookup, stage)
  std::string robot_id;               // episode-open, stage, commit, abort
  cache::PurgeFilter purge;           // from flags, for purge
};

// Runs `verb`; INVALID_ARGUMENT for an unknown verb or missing arguments.
absl::Status RunCacheCommand(const std::string& verb, CliContext& ctx);

// One line per verb, for --help.
const char* CacheCommandsUsage();

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_CLI_COMMANDS_H_
