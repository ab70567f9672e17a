#include "crash_history.h"

#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "support/cache_episodes.h"

namespace actioncache::testing {
namespace {

std::vector<float> RandomKey(SplitMix64& rng) {
  std::vector<float> k(kCrashDim);
  for (float& x : k) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return k;
}

// Adds to `c` what one episode's lookups show.
void CheckEpisode(const EpisodeLog& log,
                  const std::vector<std::optional<cache::EntryId>>& seen,
                  Check& c) {
  const int n = static_cast<int>(log.keys.size());
  int visible = 0;
  bool any_evicted = false;
  for (int i = 0; i < n; ++i) {
    visible += seen[i].has_value() ? 1 : 0;
    const bool evicted = i < static_cast<int>(log.evicted.size()) && log.evicted[i];
    any_evicted |= evicted;
    if (log.fate != Fate::kCommitted) continue;
    if (evicted && seen[i]) ++c.unexpected;
    if (!evicted && (!seen[i] || *seen[i] != log.ids[i])) ++c.lost;
  }
  if (!any_evicted && visible != 0 && visible != n) ++c.partial;
  if (log.fate == Fate::kCommitted) ++c.committed;
  if ((log.fate == Fate::kAborted || log.fate == Fate::kPurged) && visible > 0) {
    ++c.unexpected;
  }
  if (log.fate == Fate::kInFlight && visible == n) ++c.in_flight_landed;
}

}  // namespace

void CreateCrashNamespace(cache::Cache& cache) {
  cache::NamespaceConfig config;
  config.key_space_fingerprint = kCrashFp;
  config.key_dim = kCrashDim;
  config.value_shape = {4};
  config.capacity = 1'000'000;
  const absl::Status s = cache.CreateNamespace(kCrashNs, config).status();
  ASSERT_TRUE(s.ok() || absl::IsAlreadyExists(s)) << s;
}

void Writer(cache::Cache& cache, int round, int w, History& h,
            std::atomic<bool>& stop) {
  SplitMix64 rng(round * 100 + w + 1);
  for (int e = 0; !stop.load(); ++e) {
    const std::string id = absl::StrCat("r", round, "-w", w, "-e", e);
    EpisodeLog log;
    std::vector<cache::StagedEntry> entries;
    const int n = 2 + static_cast<int>(rng.Uniform(4));
    for (int s = 0; s < n; ++s) {
      entries.push_back({s, RandomKey(rng), std::vector<float>(4, float(e))});
      log.keys.push_back(entries.back().key);
    }
    {
      absl::MutexLock lock(&h.mu);
      h.episodes[id] = log;
    }
    if (!StageAs(cache, kCrashNs, kCrashFp, id, entries).ok()) return;
    if (rng.Uniform(3) == 0) {
      if (!AbortAs(cache, kCrashNs, id, id).ok()) return;
      absl::MutexLock lock(&h.mu);
      h.episodes[id].fate = Fate::kAborted;
      continue;
    }
    auto commit = CommitAs(cache, kCrashNs, id, id);
    if (!commit.ok()) return;
    absl::MutexLock lock(&h.mu);
    h.episodes[id].fate = Fate::kCommitted;
    h.episodes[id].ids = commit->entry_ids;
  }
}

std::vector<std::optional<cache::EntryId>> Visible(cache::Cache& cache,
                                                   const EpisodeLog& log) {
  std::vector<float> keys;
  for (const auto& k : log.keys) keys.insert(keys.end(), k.begin(), k.end());
  cache::LookupOptions ro;
  ro.read_only = true;
  ro.t_hit = 0.9999f;
  std::vector<std::optional<cache::EntryId>> out(log.keys.size());
  auto r = cache.LookupBatch(kCrashNs, kCrashFp, keys, ro);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return out;
  for (size_t i = 0; i < r->size() && i < out.size(); ++i) {
    if ((*r)[i].hit) out[i] = (*r)[i].entry_id;
  }
  return out;
}

Check Verify(cache::Cache& cache, History& h) {
  Check c;
  absl::MutexLock lock(&h.mu);
  for (const auto& [id, log] : h.episodes) {
    CheckEpisode(log, Visible(cache, log), c);
  }
  return c;
}

absl::Status StartArmed(CacheServiceProcess& service, const std::string& armed) {
  setenv("ACTIONCACHE_CRASH_AT", armed.c_str(), 1);  // inherited at start
  const absl::Status started = service.Start();
  unsetenv("ACTIONCACHE_CRASH_AT");
  return started;
}

std::string CrashPointName(const ::testing::TestParamInfo<const char*>& info) {
  std::string name = info.param;
  for (char& ch : name) ch = ch == '.' ? '_' : ch;
  return name;
}

}  // namespace actioncache::testing
