#include "provenance_commands.h"

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::client {
namespace {

std::string TimeText(absl::Time t) {
  return t == absl::UnixEpoch() ? "unknown"
                                : absl::FormatTime(absl::RFC3339_sec, t,
                                                   absl::UTCTimeZone());
}

}  // namespace

absl::StatusOr<absl::Time> ParseCliTime(absl::string_view text) {
  int64_t seconds;
  if (absl::SimpleAtoi(text, &seconds)) return absl::FromUnixSeconds(seconds);
  absl::Time t;
  std::string error;
  if (!absl::ParseTime(absl::RFC3339_full, text, &t, &error)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "time '", text, "': Unix seconds or RFC 3339 (", error, ")"));
  }
  return t;
}

absl::Status EntryCommand(CliContext& c) {
  if (c.args.size() < 2) {
    return absl::InvalidArgumentError("usage: entry NAME ENTRY_ID");
  }
  uint64_t id;
  if (!absl::SimpleAtoi(c.args[1], &id)) {
    return absl::InvalidArgumentError("ENTRY_ID must be a number");
  }
  ASSIGN_OR_RETURN(cache::EntryProvenance e, c.cache->GetEntry(c.args[0], id));
  *c.out << absl::StrFormat(
      "entry %d: robot '%s', episode '%s' step %d, task '%s', key space %s, "
      "committed %s\n",
      e.id, e.robot_id, e.episode_id, e.step, e.task, e.key_space_fingerprint,
      TimeText(e.committed_at));
  return absl::OkStatus();
}

absl::Status RobotsCommand(CliContext& c) {
  if (c.args.empty()) return absl::InvalidArgumentError("usage: robots NAME");
  ASSIGN_OR_RETURN(std::vector<cache::RobotStats> robots,
                   c.cache->ListRobotStats(c.args[0]));
  for (const cache::RobotStats& r : robots) {
    *c.out << absl::StrFormat(
        "%s: entries %d; commits %d (%d entries), aborts %d, expired %d, "
        "purged %d; steps %d, hits %d\n",
        r.robot_id.empty() ? "(anonymous)" : r.robot_id, r.entries, r.commits,
        r.committed_entries_total, r.aborts, r.expired, r.purged, r.steps,
        r.hits);
  }
  if (robots.empty()) *c.out << "no robot has ended an episode here\n";
  return absl::OkStatus();
}

absl::Status PurgeCommand(CliContext& c) {
  if (c.args.empty()) {
    return absl::InvalidArgumentError(
        "usage: purge NAME [--robot=ID] [--episode=ID] [--committed_after=T] "
        "[--committed_before=T]");
  }
  ASSIGN_OR_RETURN(std::vector<cache::EntryId> ids,
                   c.cache->Purge(c.args[0], c.purge));
  *c.out << "purged " << ids.size() << " entries\n";
  return absl::OkStatus();
}

}  // namespace actioncache::client
