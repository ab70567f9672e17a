// Crash tests in the style of a set checker (crash_history.h): writers
// stage and commit or abort episodes while cache_service is killed with
// SIGKILL, several times, or kills itself at one of the store's crash
// points. After every restart the committed set is checked. Episodes
// whose Commit was in flight at the kill may land or not, but only whole.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "crash_history.h"

namespace actioncache::testing {
namespace {

constexpr int kWriters = 4;
constexpr int kRounds = 5;

TEST(CacheServiceCrashTest, KillNineLosesNoAcknowledgedCommit) {
  const std::string dir = MakeTempDir("cache_crash_");
  CacheServiceProcess service(dir, {"--checkpoint_interval_s=1"});
  History history;
  SplitMix64 timing(7);
  for (int round = 0; round < kRounds; ++round) {
    ASSERT_TRUE(service.Start().ok()) << "round " << round;
    std::unique_ptr<cache::Cache> cache = service.Client();
    CreateCrashNamespace(*cache);  // no evictions: every commit must stay

    const Check before = Verify(*cache, history);
    EXPECT_EQ(before.Errors(), 0) << "round " << round;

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
    const absl::Status started = StartArmed(service, armed);
    ASSERT_TRUE(started.ok()) << armed << ": " << started;
    std::unique_ptr<cache::Cache> cache = service.Client();
    CreateCrashNamespace(*cache);
    const Check before = Verify(*cache, history);
    EXPECT_EQ(before.Errors(), 0) << armed;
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
    CrashPointName);

}  // namespace
}  // namespace actioncache::testing
