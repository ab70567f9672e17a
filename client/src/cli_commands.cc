#include "cli_commands.h"

#include "provenance_commands.h"

#include <functional>
#include <map>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::client {
namespace {

absl::Status NeedArgs(const CliContext& ctx, size_t n, const char* usage) {
  if (ctx.args.size() < n) {
    return absl::InvalidArgumentError(absl::StrCat("usage: ", usage));
  }
  return absl::OkStatus();
}

void PrintNamespace(const cache::NamespaceInfo& info, std::ostream& out) {
  const cache::NamespaceConfig& c = info.config;
  out << absl::StrFormat(
      "%s: fingerprint=%s d=%d value_shape=[%s] tau_levels=[%s] capacity=%d "
      "policy=%s t_hit=%.3f read_only=%s\n",
      info.name, c.key_space_fingerprint, c.key_dim,
      absl::StrJoin(c.value_shape, ","), absl::StrJoin(c.tau_levels, ","),
      c.capacity, cache::PolicyName(c.policy), c.default_t_hit,
      c.read_only ? "true" : "false");
}

void PrintStats(const std::string& ns, const cache::NamespaceStats& s,
                std::ostream& out) {
  out << absl::StrFormat(
      "%s: entries %d / %d, pending %d episodes (%d entries)\n"
      "  lookups %d: hits %d, misses %d, hit rate %.1f%%, mean hit "
      "similarity %.4f\n"
      "  commits %d (%d entries), aborts %d, expired %d, evictions %d, "
      "purged %d\n",
      ns, s.entries, s.capacity, s.pending_episodes, s.pending_entries,
      s.hits + s.misses, s.hits, s.misses, 100 * s.hit_rate(),
      s.mean_hit_similarity(), s.commits, s.committed_entries_total, s.aborts,
      s.expired, s.evictions, s.purged);
}

const char* StateName(cache::EpisodeState s) {
  switch (s) {
    case cache::EpisodeState::kPending: return "pending";
    case cache::EpisodeState::kCommitted: return "committed";
    case cache::EpisodeState::kAborted: return "aborted";
    case cache::EpisodeState::kExpired: return "expired";
  }
  return "unknown";
}

// A seeded random vector in [-0.5, 0.5): keys and values for manual
// lookups and stages.
std::vector<float> RandomFloats(uint64_t seed, int64_t n) {
  SplitMix64 rng(seed);
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return v;
}

// Lookup and Stage with seeded random data, under the namespace's own
// fingerprint (an operator's tool, not a policy server).
absl::Status LookupCommand(CliContext& c) {
  RETURN_IF_ERROR(NeedArgs(c, 1, "lookup NAME [--seed=N]"));
  ASSIGN_OR_RETURN(cache::NamespaceInfo info, c.cache->GetNamespace(c.args[0]));
  const std::vector<float> key = RandomFloats(c.seed, info.config.key_dim);
  ASSIGN_OR_RETURN(cache::LookupResult r,
                   c.cache->Lookup(c.args[0], info.config.key_space_fingerprint,
                                   key, {}));
  *c.out << absl::StrFormat("%s: entry %d, similarity %.4f, T_hit %.3f, "
                            "%d value floats\n",
                            r.hit ? "hit" : "miss", r.entry_id, r.similarity,
                            r.t_hit, r.value.size());
  return absl::OkStatus();
}

absl::Status StageCommand(CliContext& c) {
  RETURN_IF_ERROR(NeedArgs(c, 3, "stage NAME EPISODE_ID STEP [--seed=N]"));
  int64_t step;
  if (!absl::SimpleAtoi(c.args[2], &step)) {
    return absl::InvalidArgumentError("STEP must be an integer");
  }
  ASSIGN_OR_RETURN(cache::NamespaceInfo info, c.cache->GetNamespace(c.args[0]));
  cache::StagedEntry e{step, RandomFloats(c.seed, info.config.key_dim),
                       RandomFloats(c.seed + 1, info.config.ValueSize())};
  ASSIGN_OR_RETURN(int64_t pending,
                   c.cache->Stage(c.args[0], info.config.key_space_fingerprint,
                                  {c.args[1], c.robot_id}, {std::move(e)}));
  *c.out << c.args[1] << ": " << pending << " entries pending\n";
  return absl::OkStatus();
}

absl::Status EpisodeOpenCommand(CliContext& c) {
  RETURN_IF_ERROR(
      NeedArgs(c, 2, "episode-open NAME EPISODE_ID [TASK] [--robot=ID]"));
  ASSIGN_OR_RETURN(cache::NamespaceInfo info, c.cache->GetNamespace(c.args[0]));
  const cache::EpisodeStart start{c.args[1], c.robot_id,
                                  c.args.size() > 2 ? c.args[2] : "",
                                  info.config.key_space_fingerprint};
  ASSIGN_OR_RETURN(cache::EpisodeInfo e, c.cache->OpenEpisode(c.args[0], start));
  *c.out << e.episode_id << ": open for robot '" << e.robot_id << "'\n";
  return absl::OkStatus();
}

using Command = std::function<absl::Status(CliContext&)>;

std::map<std::string, Command> Commands() {
  return {
      {"ns-create", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 1, "ns-create NAME [--fingerprint ...]"));
         ASSIGN_OR_RETURN(auto info,
                          c.cache->CreateNamespace(c.args[0], c.ns_config));
         PrintNamespace(info, *c.out);
         return absl::OkStatus();
       }},
      {"ns-get", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 1, "ns-get NAME"));
         ASSIGN_OR_RETURN(auto info, c.cache->GetNamespace(c.args[0]));
         PrintNamespace(info, *c.out);
         return absl::OkStatus();
       }},
      {"ns-list", [](CliContext& c) -> absl::Status {
         ASSIGN_OR_RETURN(auto all, c.cache->ListNamespaces());
         for (const auto& info : all) PrintNamespace(info, *c.out);
         if (all.empty()) *c.out << "no namespaces\n";
         return absl::OkStatus();
       }},
      {"ns-update", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 1, "ns-update NAME [--t_hit ...]"));
         ASSIGN_OR_RETURN(auto info,
                          c.cache->UpdateNamespace(c.args[0], c.ns_update));
         PrintNamespace(info, *c.out);
         return absl::OkStatus();
       }},
      {"ns-drop", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 1, "ns-drop NAME"));
         ASSIGN_OR_RETURN(int64_t n, c.cache->DropNamespace(c.args[0]));
         *c.out << "dropped " << c.args[0] << " (" << n << " entries)\n";
         return absl::OkStatus();
       }},
      {"stats", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 1, "stats NAME"));
         ASSIGN_OR_RETURN(auto s, c.cache->GetStats(c.args[0]));
         PrintStats(c.args[0], s, *c.out);
         return absl::OkStatus();
       }},
      {"lookup", LookupCommand},
      {"entry", EntryCommand},
      {"robots", RobotsCommand},
      {"purge", PurgeCommand},
      {"episode-open", EpisodeOpenCommand},
      {"stage", StageCommand},
      {"episode", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 2, "episode NAME EPISODE_ID"));
         ASSIGN_OR_RETURN(auto e, c.cache->GetEpisode(c.args[0], c.args[1]));
         *c.out << e.episode_id << ": " << StateName(e.state) << ", "
                << e.entries << " entries, robot '" << e.robot_id
                << "', task '" << e.task << "', " << e.counts.steps
                << " steps, " << e.counts.hits << " hits\n";
         return absl::OkStatus();
       }},
      {"commit", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 2, "commit NAME EPISODE_ID [REQUEST_ID]"));
         cache::CommitRequest commit{c.args[1], c.robot_id,
                                     c.args.size() > 2 ? c.args[2] : ""};
         ASSIGN_OR_RETURN(auto r, c.cache->Commit(c.args[0], commit));
         *c.out << "committed " << r.entry_ids.size() << " entries"
                << (r.replayed ? " (replayed)" : "") << "\n";
         return absl::OkStatus();
       }},
      {"abort", [](CliContext& c) -> absl::Status {
         RETURN_IF_ERROR(NeedArgs(c, 2, "abort NAME EPISODE_ID [REQUEST_ID]"));
         ASSIGN_OR_RETURN(auto r, c.cache->Abort(c.args[0],
                                                 {c.args[1], c.robot_id},
                                                 c.args.size() > 2 ? c.args[2]
                                                                   : ""));
         *c.out << "discarded " << r.discarded << " entries"
                << (r.replayed ? " (replayed)" : "") << "\n";
         return absl::OkStatus();
       }},
  };
}

}  // namespace

absl::Status RunCacheCommand(const std::string& verb, CliContext& ctx) {
  const std::map<std::string, Command> commands = Commands();
  auto it = commands.find(verb);
  if (it == commands.end()) {
    return absl::InvalidArgumentError(absl::StrCat("unknown command '", verb,
                                                   "'; see --help"));
  }
  return it->second(ctx);
}

const char* CacheCommandsUsage() {
  return "  ns-create NAME     create a namespace (--fingerprint, --key_dim, "
         "--value_shape, --tau_levels, --capacity, --policy, --t_hit)\n"
         "  ns-get NAME        show a namespace\n"
         "  ns-list            list namespaces\n"
         "  ns-update NAME     change --t_hit, --capacity or --read_only\n"
         "  ns-drop NAME       delete a namespace and its entries\n"
         "  stats NAME         hit rate, similarity, commits, evictions\n"
         "  lookup NAME        top-1 lookup of a random key (--seed)\n"
         "  episode-open NAME ID [TASK]  open an episode for --robot\n"
         "  stage NAME ID STEP stage a random entry (--seed, --robot)\n"
         "  episode NAME ID    state of one episode\n"
         "  entry NAME ID      where an entry came from: robot, episode, task, time\n"
         "  robots NAME        per-robot entries, commits, aborts, purges, hits\n"
         "  purge NAME         admin: remove the entries of --robot, --episode\n"
         "                     and/or committed in [--committed_after, --committed_before)\n"
         "  commit NAME ID     commit an episode's staged entries (--robot)\n"
         "  abort NAME ID      discard an episode's staged entries (--robot)\n"
         "  session            scripted fleet session (see --session_*)\n"
         "  health [SERVICE]   wait until SERVICE (actioncache.v1.CacheService;\n"
         "                     actioncache.v1.PolicyService for a policy_server\n"
         "                     at --target) reports SERVING\n";
}

}  // namespace actioncache::client
