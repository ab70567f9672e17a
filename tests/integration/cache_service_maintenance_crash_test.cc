// The store's purge and eviction crash points (crash_points.h): writers
// fill the namespace, then purges, or capacity cuts that evict, run one at
// a time until the service kills itself inside one, between its writes
// and the sync. After each restart the set checker (crash_history.h)
// runs, and:
//   - a purge in flight at the crash left its episode whole;
//   - an eviction in flight at the crash is completed by the restart,
//     because the smaller capacity was durable before it began: exactly
//     its 3 entries go, and nothing else.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "absl/strings/str_cat.h"
#include "crash_history.h"

namespace actioncache::testing {
namespace {

constexpr int kRounds = 3;
constexpr int kWriters = 4;
constexpr int kCrashPass = 3;  // the service dies in its third purge or eviction
constexpr int kEvictStep = 3;  // entries each capacity cut removes

// Four writers commit and abort for 300 ms; returns once all have stopped
// (none leaves an episode in flight).
void Fill(CacheServiceProcess& service, int round, History& h) {
  std::atomic<bool> stop{false};
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      std::unique_ptr<cache::Cache> c = service.Client();
      Writer(*c, round, w, h, stop);
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop = true;
  for (auto& t : writers) t.join();
}

// Marks every committed entry that lookups no longer find as evicted;
// returns how many were newly marked.
int MarkEvicted(cache::Cache& cache, History& h) {
  int newly = 0;
  absl::MutexLock lock(&h.mu);
  for (auto& [id, log] : h.episodes) {
    if (log.fate != Fate::kCommitted) continue;
    const auto seen = Visible(cache, log);
    log.evicted.resize(log.keys.size(), false);
    for (size_t i = 0; i < seen.size(); ++i) {
      if (!log.evicted[i] && !seen[i]) {
        log.evicted[i] = true;
        ++newly;
      }
    }
  }
  return newly;
}

// One maintenance operation; false once the service is gone.
using Operation = std::function<bool(cache::Cache&, History&)>;

bool PurgeOneEpisode(cache::Cache& cache, History& h) {
  std::string victim;
  std::vector<cache::EntryId> ids;
  {
    absl::MutexLock lock(&h.mu);
    for (const auto& [id, log] : h.episodes) {
      if (log.fate != Fate::kCommitted) continue;
      victim = id;
      ids = log.ids;
      break;
    }
  }
  if (victim.empty()) {
    ADD_FAILURE() << "nothing left to purge";
    return false;
  }
  cache::PurgeFilter filter;
  filter.episode_id = victim;
  auto purged = cache.Purge(kCrashNs, filter);
  if (!purged.ok()) return false;
  std::sort(purged->begin(), purged->end());
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(*purged, ids) << victim;
  absl::MutexLock lock(&h.mu);
  h.episodes[victim].fate = Fate::kPurged;
  return true;
}

bool CutCapacity(cache::Cache& cache, History& h) {
  auto stats = cache.GetStats(kCrashNs);
  if (!stats.ok()) return false;
  cache::NamespaceUpdate cut;
  cut.capacity = stats->entries - kEvictStep;
  if (!cache.UpdateNamespace(kCrashNs, cut).ok()) return false;
  EXPECT_EQ(MarkEvicted(cache, h), kEvictStep);
  return true;
}

void SetCapacity(cache::Cache& cache, int64_t capacity) {
  cache::NamespaceUpdate update;
  update.capacity = capacity;
  ASSERT_TRUE(cache.UpdateNamespace(kCrashNs, update).ok());
}

struct Totals {
  int crashes = 0, acknowledged = 0;
};

// The rounds of one crash point; `evicts` for the eviction point.
Totals RunRounds(const std::string& point, const Operation& op, bool evicts,
                 CacheServiceProcess& service, History& history) {
  Totals totals;
  for (int round = 0; round < kRounds; ++round) {
    const std::string armed = absl::StrCat(point, ":", kCrashPass);
    const absl::Status started = StartArmed(service, armed);
    EXPECT_TRUE(started.ok()) << armed << ": " << started;
    if (!started.ok()) return totals;
    std::unique_ptr<cache::Cache> cache = service.Client();
    CreateCrashNamespace(*cache);
    if (evicts) {
      // The restart finished the eviction the crash interrupted.
      EXPECT_EQ(MarkEvicted(*cache, history), round == 0 ? 0 : kEvictStep);
      SetCapacity(*cache, 1'000'000);  // grows: evicts nothing
    }
    EXPECT_EQ(Verify(*cache, history).Errors(), 0) << point << " round " << round;
    Fill(service, round, history);
    bool crashed = false;
    for (int i = 0; i < 2 * kCrashPass && !crashed; ++i) {
      crashed = !op(*cache, history);
      if (!crashed) ++totals.acknowledged;
    }
    EXPECT_TRUE(crashed) << armed << " was never reached";
    totals.crashes += crashed ? 1 : 0;
    EXPECT_TRUE(service.Stop(SIGKILL).ok());
  }
  return totals;
}

class MaintenanceCrashTest : public ::testing::TestWithParam<const char*> {};

TEST_P(MaintenanceCrashTest, TheOperationInFlightIsWholeOrUndone) {
  const std::string point = GetParam();
  const bool evicts = point == "evict.before_sync";
  const Operation op = evicts ? Operation(CutCapacity) : Operation(PurgeOneEpisode);
  const std::string dir = MakeTempDir("cache_maintenance_crash_");
  CacheServiceProcess service(dir, {"--checkpoint_interval_s=1"});
  History history;
  const Totals totals = RunRounds(point, op, evicts, service, history);
  ASSERT_TRUE(service.Start().ok());
  std::unique_ptr<cache::Cache> cache = service.Client();
  if (evicts) EXPECT_EQ(MarkEvicted(*cache, history), kEvictStep);
  const Check last = Verify(*cache, history);
  EXPECT_EQ(last.lost, 0) << point;
  EXPECT_EQ(last.unexpected, 0) << point;
  EXPECT_EQ(last.partial, 0) << point;
  EXPECT_GT(last.committed, 0) << point;
  EXPECT_EQ(totals.crashes, kRounds) << point;
  std::printf("crash point %s: %d acknowledged %s over %d crashes, %d "
              "committed episodes checked, lost %d, unexpected %d, partial "
              "%d\n",
              point.c_str(), totals.acknowledged,
              evicts ? "capacity cuts" : "purges", totals.crashes,
              last.committed, last.lost, last.unexpected, last.partial);
}

INSTANTIATE_TEST_SUITE_P(Store, MaintenanceCrashTest,
                         ::testing::Values("purge.before_sync",
                                           "evict.before_sync"),
                         CrashPointName);

}  // namespace
}  // namespace actioncache::testing
