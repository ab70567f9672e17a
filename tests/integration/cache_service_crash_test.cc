// Crash test in the style of a set checker: writers stage and commit or
// abort episodes while cache_service is killed with SIGKILL, several
// times. After every restart the committed set is checked:
//   lost        acknowledged commits with an entry missing     must be 0
//   unexpected  entries of acknowledged aborts that are visible must be 0
//   partial     episodes with some but not all entries visible must be 0
// Episodes whose Commit was in flight at the kill may land or not, but
// only whole. Each key is a random vector, so a read-only lookup of it
// finds its own entry at similarity ~1 or nothing close.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <map>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/common/splitmix64.h"
#include "cache_service_process.h"
#include "support/cache_episodes.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "crash";
constexpr char kFp[] = "fp-crash";
constexpr int kDim = 64;
constexpr int kWriters = 4;
constexpr int kRounds = 5;

enum class Fate { kInFlight, kCommitted, kAborted };

struct EpisodeLog {
  std::vector<std::vector<float>> keys;
  std::vector<cache::EntryId> ids;  // from the acknowledged Commit
  Fate fate = Fate::kInFlight;
};

// Thread-safety: all members guarded by mu.
struct History {
  absl::Mutex mu;
  std::map<std::string, EpisodeLog> episodes ABSL_GUARDED_BY(mu);
};

std::vector<float> RandomKey(SplitMix64& rng) {
  std::vector<float> k(kDim);
  for (float& x : k) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return k;
}

// Runs episodes until `stop`; every outcome is recorded only once the
// service acknowledged it.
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
    if (!StageAs(cache, kNs, kFp, id, entries).ok()) return;  // service died
    if (rng.Uniform(3) == 0) {
      if (!AbortAs(cache, kNs, id, id).ok()) return;
      absl::MutexLock lock(&h.mu);
      h.episodes[id].fate = Fate::kAborted;
      continue;
    }
    auto commit = CommitAs(cache, kNs, id, id);
    if (!commit.ok()) return;
    absl::MutexLock lock(&h.mu);
    h.episodes[id].fate = Fate::kCommitted;
    h.episodes[id].ids = commit->entry_ids;
  }
}

struct Check {
  int lost = 0, unexpected = 0, partial = 0, committed = 0, in_flight_landed = 0;
};

// How many of the episode's keys find their own entry (similarity ~1).
int Visible(cache::Cache& cache, const EpisodeLog& log,
            std::vector<cache::EntryId>* ids) {
  std::vector<float> keys;
  for (const auto& k : log.keys) keys.insert(keys.end(), k.begin(), k.end());
  cache::LookupOptions ro;
  ro.read_only = true;
  ro.t_hit = 0.9999f;
  auto r = cache.LookupBatch(kNs, kFp, keys, ro);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return -1;
  int visible = 0;
  for (const auto& result : *r) {
    if (result.hit) {
      ++visible;
      ids->push_back(result.entry_id);
    }
  }
  return visible;
}

Check Verify(cache::Cache& cache, History& h) {
  Check c;
  absl::MutexLock lock(&h.mu);
  for (const auto& [id, log] : h.episodes) {
    std::vector<cache::EntryId> ids;
    const int n = static_cast<int>(log.keys.size());
    const int visible = Visible(cache, log, &ids);
    if (visible != 0 && visible != n) ++c.partial;
    if (log.fate == Fate::kCommitted) {
      ++c.committed;
      if (visible != n || ids != log.ids) ++c.lost;
    } else if (log.fate == Fate::kAborted) {
      if (visible != 0) ++c.unexpected;
    } else if (visible == n) {
      ++c.in_flight_landed;
    }
  }
  return c;
}

TEST(CacheServiceCrashTest, KillNineLosesNoAcknowledgedCommit) {
  const std::string dir = MakeTempDir("cache_crash_");
  CacheServiceProcess service(dir, {"--checkpoint_interval_s=1"});
  History history;
  SplitMix64 timing(7);
  for (int round = 0; round < kRounds; ++round) {
    ASSERT_TRUE(service.Start().ok()) << "round " << round;
    std::unique_ptr<cache::Cache> cache = service.Client();
    cache::NamespaceConfig config;
    config.key_space_fingerprint = kFp;
    config.key_dim = kDim;
    config.value_shape = {4};
    config.capacity = 1'000'000;  // no evictions: every commit must stay
    ASSERT_TRUE(cache->CreateNamespace(kNs, config).ok());

    const Check before = Verify(*cache, history);
    EXPECT_EQ(before.lost, 0) << "round " << round;
    EXPECT_EQ(before.unexpected, 0) << "round " << round;
    EXPECT_EQ(before.partial, 0) << "round " << round;

    std::atomic<bool> stop{false};
    std::vector<std::thread> writers;
    for (int w = 0; w < kWriters; ++w) {
      writers.emplace_back([&, w] {
        std::unique_ptr<cache::Cache> c = service.Client();
        Writer(*c, round, w, history, stop);
      });
    }
    const int run_ms = 300 + static_cast<int>(timing.Uniform(700));
    std::this_thread::sleep_for(std::chrono::milliseconds(run_ms));
    auto code = service.Stop(SIGKILL);
    ASSERT_TRUE(code.ok());
    EXPECT_EQ(*code, 128 + SIGKILL);
    stop = true;
    for (auto& t : writers) t.join();
  }
  ASSERT_TRUE(service.Start().ok());
  std::unique_ptr<cache::Cache> cache = service.Client();
  const Check last = Verify(*cache, history);
  EXPECT_EQ(last.lost, 0);
  EXPECT_EQ(last.unexpected, 0);
  EXPECT_EQ(last.partial, 0);
  EXPECT_GT(last.committed, kRounds * 10);  // the test did real work
  auto stats = cache->GetStats(kNs);
  ASSERT_TRUE(stats.ok());
  RecordProperty("acknowledged_commits", last.committed);
  RecordProperty("in_flight_landed", last.in_flight_landed);
  std::printf("crash test: %d acknowledged commits over %d kills, lost %d, "
              "unexpected %d, partial %d, in-flight landed %d\n",
              last.committed, kRounds, last.lost, last.unexpected,
              last.partial, last.in_flight_landed);
}

// The store's crash points (cache_service/src/crash_points.h): in each
// round the service kills itself at the named point on its N-th pass,
// while writers commit and abort; after each restart the set checker
// runs. A point that is never reached fails the test.
class CrashPointTest : public ::testing::TestWithParam<const char*> {};

void CreateCrashNamespace(cache::Cache& cache) {
  cache::NamespaceConfig config;
  config.key_space_fingerprint = kFp;
  config.key_dim = kDim;
  config.value_shape = {4};
  config.capacity = 1'000'000;
  ASSERT_TRUE(cache.CreateNamespace(kNs, config).ok());
}

TEST_P(CrashPointTest, NoAcknowledgedCommitLostNoEpisodeInPart) {
  const std::string point = GetParam();
  const std::string dir = MakeTempDir("cache_crash_point_");
  CacheServiceProcess service(dir, {"--checkpoint_interval_s=1"});
  History history;
  constexpr int kPointRounds = 3;
  for (int round = 0; round < kPointRounds; ++round) {
    // Checkpoints come once a second, commits and aborts many times.
    const int pass = absl::StartsWith(point, "checkpoint") ? 1 + round
                                                           : 3 + 5 * round;
    const std::string armed = absl::StrCat(point, ":", pass);
    setenv("ACTIONCACHE_CRASH_AT", armed.c_str(), 1);  // inherited at start
    const absl::Status started = service.Start();
    unsetenv("ACTIONCACHE_CRASH_AT");
    ASSERT_TRUE(started.ok()) << armed << ": " << started;
    std::unique_ptr<cache::Cache> cache = service.Client();
    CreateCrashNamespace(*cache);
    const Check before = Verify(*cache, history);
    EXPECT_EQ(before.lost + before.unexpected + before.partial, 0) << armed;
    std::atomic<bool> stop{false};
    std::atomic<int> finished{0};
    std::vector<std::thread> writers;
    for (int w = 0; w < kWriters; ++w) {
      writers.emplace_back([&, w] {
        std::unique_ptr<cache::Cache> c = service.Client();
        Writer(*c, round, w, history, stop);
        ++finished;
      });
    }
    // Writers return when the service dies under them; 15 s at most.
    for (int i = 0; i < 1500 && finished.load() < kWriters; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const bool crashed = finished.load() == kWriters;
    stop = true;
    for (auto& t : writers) t.join();
    auto code = service.Stop(SIGKILL);
    ASSERT_TRUE(code.ok());
    EXPECT_TRUE(crashed) << armed << " was never reached";
  }
  ASSERT_TRUE(service.Start().ok());
  std::unique_ptr<cache::Cache> cache = service.Client();
  const Check last = Verify(*cache, history);
  EXPECT_EQ(last.lost, 0) << point;
  EXPECT_EQ(last.unexpected, 0) << point;
  EXPECT_EQ(last.partial, 0) << point;
  EXPECT_GT(last.committed, 0) << point;
  std::printf("crash point %s: %d acknowledged commits over %d crashes, "
              "lost %d, unexpected %d, partial %d, in-flight landed %d\n",
              point.c_str(), last.committed, kPointRounds, last.lost,
              last.unexpected, last.partial, last.in_flight_landed);
}

INSTANTIATE_TEST_SUITE_P(
    Store, CrashPointTest,
    ::testing::Values("commit.before_write", "commit.before_sync",
                      "commit.after_sync", "outcome.before_sync",
                      "outcome.after_sync", "checkpoint.before_sync"),
    [](const auto& info) {
      std::string name = info.param;
      for (char& c : name) c = c == '.' ? '_' : c;
      return name;
    });

}  // namespace
}  // namespace actioncache::testing
