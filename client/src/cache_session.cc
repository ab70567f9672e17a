#include "cache_session.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::client {
namespace {

constexpr char kFingerprint[] = "session-synthetic-v1";
constexpr int kHorizon = 10, kActionDim = 6;

double Gaussian(SplitMix64& rng) {
  const double u1 = (rng.Next() >> 11) * 0x1.0p-53 + 0x1.0p-54;
  const double u2 = (rng.Next() >> 11) * 0x1.0p-53;
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

std::vector<float> RandomVector(SplitMix64& rng, int n, double scale) {
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(scale * Gaussian(rng));
  return v;
}

// Each (task, step) has a prototype key and each task a few layouts. An
// episode draws a layout; its keys are prototype + layout offset + small
// noise, so an episode hits only where a successful episode of the same
// task and layout came before: the hit rate grows as layouts are covered.
struct World {
  std::vector<std::vector<std::vector<float>>> prototypes;  // [task][step]
  std::vector<std::vector<std::vector<float>>> layouts;     // [task][layout]
};

World MakeWorld(const SessionOptions& o) {
  SplitMix64 rng(o.seed);
  const double unit = 1.0 / std::sqrt(o.key_dim);
  World w;
  w.prototypes.resize(o.tasks);
  w.layouts.resize(o.tasks);
  for (int t = 0; t < o.tasks; ++t) {
    for (int s = 0; s < o.steps; ++s) {
      w.prototypes[t].push_back(RandomVector(rng, o.key_dim, unit));
    }
    for (int l = 0; l < o.layouts; ++l) {
      w.layouts[t].push_back(RandomVector(rng, o.key_dim, o.layout_spread * unit));
    }
  }
  return w;
}

struct Tally {
  int64_t lookups = 0, hits = 0, commits = 0, aborts = 0, staged = 0;
  double lookup_us = 0;
};

absl::Status RunEpisode(cache::Cache& cache, const SessionOptions& o,
                        const World& w, int e, SplitMix64& rng, Tally& t) {
  const std::string id = absl::StrCat("episode-", o.seed, "-", e);
  const auto& task = w.prototypes[e % o.tasks];
  const auto& layout = w.layouts[e % o.tasks][rng.Uniform(o.layouts)];
  const double sigma = o.noise / std::sqrt(o.key_dim);
  const std::string robot = absl::StrCat("session-robot-", e % 4);
  RETURN_IF_ERROR(
      cache.OpenEpisode(o.ns, {id, robot, absl::StrCat("task-", e % o.tasks),
                               kFingerprint})
          .status());
  cache::LookupOptions lookup;
  lookup.t_hit = o.t_hit;
  for (int s = 0; s < o.steps; ++s) {
    lookup.steps = {{id, robot, s}};
    std::vector<float> key = RandomVector(rng, o.key_dim, sigma);
    for (int j = 0; j < o.key_dim; ++j) key[j] += task[s][j] + layout[j];
    const absl::Time start = absl::Now();
    ASSIGN_OR_RETURN(cache::LookupResult r,
                     cache.Lookup(o.ns, kFingerprint, key, lookup));
    t.lookup_us += absl::ToDoubleMicroseconds(absl::Now() - start);
    ++t.lookups;
    if (r.hit) {
      ++t.hits;
      continue;
    }
    cache::StagedEntry entry{s, std::move(key),
                             RandomVector(rng, kHorizon * kActionDim, 1.0)};
    RETURN_IF_ERROR(
        cache.Stage(o.ns, kFingerprint, {id, robot}, {entry}).status());
    ++t.staged;
  }
  const bool success = (rng.Next() >> 11) * 0x1.0p-53 < o.success_rate;
  if (success) {
    absl::StatusOr<cache::CommitResult> c =
        cache.Commit(o.ns, cache::CommitRequest{id, robot, id});
    if (c.ok()) ++t.commits;
    return c.status();
  }
  absl::StatusOr<cache::AbortResult> a = cache.Abort(o.ns, {id, robot}, id);
  if (a.ok()) ++t.aborts;
  return a.status();
}

absl::Status EnsureNamespace(cache::Cache& cache, const SessionOptions& o) {
  cache::NamespaceConfig config;
  config.key_space_fingerprint = kFingerprint;
  config.key_dim = o.key_dim;
  config.value_shape = {kHorizon, kActionDim};
  config.tau_levels = {0.9f};
  config.capacity = o.capacity;
  config.default_t_hit = o.t_hit;
  return cache.CreateNamespace(o.ns, config).status();
}

// Commit twice and Commit after Abort: the answers a robot may rely on.
absl::Status CheckSemantics(cache::Cache& cache, const SessionOptions& o,
                            std::ostream& out) {
  SplitMix64 rng(o.seed ^ 0xABCDEF);
  cache::StagedEntry e{0, RandomVector(rng, o.key_dim, 1.0),
                       RandomVector(rng, kHorizon * kActionDim, 1.0)};
  const std::string ok_id = absl::StrCat("check-commit-", o.seed);
  const std::string bad_id = absl::StrCat("check-abort-", o.seed);
  const std::string robot = "check-robot";
  for (const std::string& id : {ok_id, bad_id}) {
    RETURN_IF_ERROR(
        cache.OpenEpisode(o.ns, {id, robot, "check", kFingerprint}).status());
  }
  RETURN_IF_ERROR(cache.Stage(o.ns, kFingerprint, {ok_id, robot}, {e}).status());
  const absl::Status other_robot =
      cache.Commit(o.ns, cache::CommitRequest{ok_id, "another-robot", "r0"})
          .status();
  const cache::CommitRequest commit{ok_id, robot, "r1"};
  ASSIGN_OR_RETURN(cache::CommitResult first, cache.Commit(o.ns, commit));
  ASSIGN_OR_RETURN(cache::CommitResult again, cache.Commit(o.ns, commit));
  e.step = 1;
  RETURN_IF_ERROR(
      cache.Stage(o.ns, kFingerprint, {bad_id, robot}, {e}).status());
  RETURN_IF_ERROR(cache.Abort(o.ns, {bad_id, robot}, "r2").status());
  const absl::Status after_abort =
      cache.Commit(o.ns, cache::CommitRequest{bad_id, robot, "r3"}).status();
  out << absl::StrFormat(
      "\nCommit by another robot: %s; repeated Commit: replayed=%s, same "
      "ids=%s; Commit after Abort: %s\n",
      absl::StatusCodeToString(other_robot.code()),
      again.replayed ? "yes" : "no",
      again.entry_ids == first.entry_ids ? "yes" : "no",
      absl::StatusCodeToString(after_abort.code()));
  return absl::OkStatus();
}

}  // namespace

absl::Status RunSession(cache::Cache& cache, const SessionOptions& o,
                        std::ostream& out) {
  RETURN_IF_ERROR(EnsureNamespace(cache, o));
  const World world = MakeWorld(o);
  SplitMix64 rng(o.seed * 7919 + 1);
  out << absl::StrFormat("%-10s %9s %9s %8s %8s %8s %12s\n", "episodes",
                         "lookups", "hit rate", "commits", "aborts", "entries",
                         "lookup us");
  Tally block;
  int block_start = 0;
  for (int e = 0; e < o.episodes; ++e) {
    Tally t;
    RETURN_IF_ERROR(RunEpisode(cache, o, world, e, rng, t));
    block.lookups += t.lookups;
    block.hits += t.hits;
    block.commits += t.commits;
    block.aborts += t.aborts;
    block.lookup_us += t.lookup_us;
    if ((e + 1) % o.report_every != 0 && e + 1 != o.episodes) continue;
    ASSIGN_OR_RETURN(cache::NamespaceStats s, cache.GetStats(o.ns));
    const double n = std::max<int64_t>(1, block.lookups);
    out << absl::StrFormat("%4d-%-5d %9d %8.1f%% %8d %8d %8d %12.1f\n",
                           block_start + 1, e + 1, block.lookups,
                           100.0 * block.hits / n, block.commits, block.aborts,
                           s.entries, block.lookup_us / n);
    block = Tally{};
    block_start = e + 1;
  }
  RETURN_IF_ERROR(CheckSemantics(cache, o, out));
  ASSIGN_OR_RETURN(cache::NamespaceStats s, cache.GetStats(o.ns));
  out << absl::StrFormat(
      "namespace '%s': %d entries, hit rate %.1f%%, mean hit similarity "
      "%.3f, %d commits, %d aborts, %d evictions\n",
      o.ns, s.entries, 100 * s.hit_rate(), s.mean_hit_similarity(), s.commits,
      s.aborts, s.evictions);
  return absl::OkStatus();
}

}  // namespace actioncache::client
