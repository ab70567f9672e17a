// actioncache_cli's provenance verbs: where an entry came from, per-robot
// counters, and purges (admin).
#ifndef ACTIONCACHE_CLIENT_SRC_PROVENANCE_COMMANDS_H_
#define ACTIONCACHE_CLIENT_SRC_PROVENANCE_COMMANDS_H_

#include "absl/status/status.h"
#include "cli_commands.h"

namespace actioncache::client {

absl::Status EntryCommand(CliContext& c);   // entry NAME ID
absl::Status RobotsCommand(CliContext& c);  // robots NAME
// purge NAME with --robot, --episode, --committed_after, --committed_before
absl::Status PurgeCommand(CliContext& c);

// "1766000000" (Unix seconds) or RFC 3339 ("2026-12-17T00:00:00Z").
absl::StatusOr<absl::Time> ParseCliTime(absl::string_view text);

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_SRC_PROVENANCE_COMMANDS_H_
