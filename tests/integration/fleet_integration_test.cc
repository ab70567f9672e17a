// The whole loop: a tiny demo policy trained here, policy_server and
// cache_service as real binaries, and simulated robots running episodes
// through them. Every episode must end in the cache (committed if it
// succeeded, aborted if not), leaving nothing pending.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "absl/strings/str_cat.h"
#include "actioncache/fleet/fleet.h"
#include "cache_service_process.h"
#include "tiny_policy.h"

namespace actioncache::testing {
namespace {

TEST(FleetIntegrationTest, EpisodesRunAndEndInTheCache) {
  const std::string dir = MakeTempDir("fleet_it_");
  const std::string model = dir + "/policy.pt";
  ASSERT_TRUE(TrainTinyPolicy(model).ok());

  CacheServiceProcess cache(dir);
  ASSERT_TRUE(cache.Start().ok());
  ServerProcess policy(AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService",
                       dir, "policy_server",
                       {absl::StrCat("--model=", model),
                        absl::StrCat("--cache=", cache.target()),
                        "--cache_namespace=fleet"});
  ASSERT_TRUE(policy.Start().ok()) << policy.log_path();

  fleet::FleetOptions f;
  f.policy_target = policy.target();
  f.robots = 2;
  f.episodes = 6;
  f.robot_nice = 5;  // robots yield the CPU to the servers
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  const int nice_before = getpriority(PRIO_PROCESS, tid);
  auto episodes = fleet::RunFleet(f);
  // Only the robot threads were lowered: processes this thread starts
  // later (servers) keep its priority.
  EXPECT_EQ(getpriority(PRIO_PROCESS, tid), nice_before);
  ASSERT_TRUE(episodes.ok()) << episodes.status();
  ASSERT_EQ(episodes->size(), 6u);
  int successes = 0;
  for (const auto& e : *episodes) {
    EXPECT_GT(e.predicts, 0);
    EXPECT_GT(e.steps, 0);
    EXPECT_FALSE(e.reason.empty());
    EXPECT_EQ(e.nfe, 10 * (e.predicts - e.hits) + e.hits);  // N_hit = 1
    successes += e.success;
  }
  const fleet::FleetSummary all = fleet::Summarise(*episodes);
  // The policy server's near cache answers lookups itself and reports
  // them every --near_report_ms: the service's counts catch up within it.
  auto stats = cache.Client()->GetStats("fleet");
  for (int i = 0; i < 100 && stats.ok() &&
                  stats->hits + stats->misses < all.predicts - all.fallbacks;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stats = cache.Client()->GetStats("fleet");
  }
  ASSERT_TRUE(stats.ok()) << stats.status();
  // An episode whose every call hit staged nothing and has nothing to
  // commit or abort; all others ended in the cache by their outcome.
  EXPECT_LE(stats->commits, successes);
  EXPECT_LE(stats->aborts, 6 - successes);
  EXPECT_GT(stats->commits + stats->aborts, 0);
  EXPECT_EQ(stats->pending_entries, 0);
  EXPECT_EQ(stats->hits + stats->misses, all.predicts - all.fallbacks);
  EXPECT_EQ(all.episodes, 6);
}

}  // namespace
}  // namespace actioncache::testing
