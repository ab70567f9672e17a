// The evaluation end to end on a tiny policy trained here: evaluate's
// protocol starts the real cache_service and policy_servers from the build
// tree, prefills, measures every condition over noise seeds, replays the
// recorded traffic and writes the reports.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "actioncache/experiment/protocol.h"
#include "actioncache/experiment/reports.h"
#include "support/subprocess.h"
#include "tiny_policy.h"

namespace actioncache::experiment {
namespace {

TEST(ExperimentIntegrationTest, RunsTheProtocolAndWritesReports) {
  const std::string dir = testing::MakeTempDir("experiment_it_");
  ExperimentOptions o;
  o.bin_dir = AC_BUILD_DIR;
  o.model = dir + "/policy.pt";
  o.inputs_model = dir + "/policy_inputs.pt";
  ASSERT_TRUE(testing::TrainTinyPolicy(o.model, o.inputs_model).ok());
  o.work_dir = dir + "/work";
  std::filesystem::create_directories(o.work_dir);
  o.robots = 2;
  o.prefill_episodes = 6;
  o.eval_episodes = 3;
  o.noise_seeds = 2;
  o.t_hits = {0.9f, 0.95f};
  o.capacities = {50};
  std::ostringstream log;
  auto r = RunExperiment(o, log);
  ASSERT_TRUE(r.ok()) << r.status() << "\n" << log.str();

  EXPECT_EQ(r->prefill.episodes, 6);
  EXPECT_EQ(r->prefill.hits, 0);  // T_hit = 1
  ASSERT_EQ(r->table1.size(), 7u);  // and N_hit = 1, 0 through a near cache
  for (const Measured& m : r->table1) {
    EXPECT_EQ(m.runs.size(), 2u) << m.label;
    EXPECT_EQ(m.pooled.episodes, 6) << m.label;
    EXPECT_EQ(m.by_task.size(), 3u) << m.label;
    EXPECT_EQ(m.by_task_rates.size(), 3u) << m.label;
  }
  EXPECT_DOUBLE_EQ(r->table1[0].pooled.mean_nfe(), 10.0);  // base NFE 10
  EXPECT_DOUBLE_EQ(r->table1[1].pooled.mean_nfe(), 1.0);   // base NFE 1
  EXPECT_EQ(r->table1[0].pooled.lookups, 0);               // bypassed
  for (size_t i : {5u, 6u}) {
    EXPECT_NE(r->table1[i].label.find("near cache"), std::string::npos);
    // Entries to find exist only after a successful prefill episode.
    if (r->table1[3].pooled.lookups > 0) {
      EXPECT_GT(r->table1[i].pooled.lookups, 0) << r->table1[i].label;
    }
  }
  // Hits need committed entries: none without a successful prefill.
  if (r->prefill.successes == 0) {
    EXPECT_EQ(r->table1[3].pooled.hits, 0);
  }
  ASSERT_EQ(r->t_sweep_outputs.size(), 2u);
  ASSERT_EQ(r->t_sweep_inputs.size(), 2u);
  ASSERT_EQ(r->capacity_sweep.size(), 2u);  // 50 and the live capacity
  EXPECT_EQ(r->replay.size(), 5u * 2);      // policies x T_hit
  EXPECT_GT(r->replay_lookups, 0);
  ASSERT_EQ(r->near_replay.size(), 4u);
  EXPECT_EQ(r->near_replay[0].delay, 0);
  EXPECT_DOUBLE_EQ(r->near_replay[0].vs_immediate.same_victims, 1.0);
  EXPECT_EQ(r->near_replay[1].result.lookups, r->replay_lookups);
  for (const ReplayRow& row : r->replay) {
    EXPECT_EQ(row.result.lookups, r->replay_lookups) << row.policy;
  }

  const std::string out = dir + "/reports";
  std::filesystem::create_directories(out);
  ASSERT_TRUE(WriteReports(*r, out).ok());
  for (const char* f : {"table1", "latency", "replay", "near_cache_replay",
                        "t_hit_sweep", "capacity_sweep", "table1_by_task"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f + ".md")) << f;
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f + ".csv")) << f;
  }
  std::ifstream md(out + "/report.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_NE(text.str().find("Base NFE=1 "), std::string::npos);
  EXPECT_NE(text.str().find("ActionCache N_hit=0"), std::string::npos);
}

TEST(ExperimentTest, CombineGivesMeanAndSampleStd) {
  fleet::FleetSummary a, b;
  a.episodes = b.episodes = 10;
  a.successes = 6;
  b.successes = 8;
  a.predicts = b.predicts = 100;
  a.hits = 50;
  b.hits = 70;
  const Measured m = Combine("x", {a, b}, {{a, b}});  // one task
  EXPECT_DOUBLE_EQ(m.sr_mean, 0.7);
  EXPECT_NEAR(m.sr_std, 0.1414213562, 1e-9);
  EXPECT_DOUBLE_EQ(m.hit_mean, 0.6);
  EXPECT_EQ(m.pooled.successes, 14);
  EXPECT_EQ(m.pooled.predicts, 200);
  ASSERT_EQ(m.by_task.size(), 1u);
  EXPECT_EQ(m.by_task[0].successes, 14);
  ASSERT_EQ(m.by_task_rates.size(), 1u);
  EXPECT_DOUBLE_EQ(m.by_task_rates[0].sr_mean, 0.7);
  EXPECT_NEAR(m.by_task_rates[0].sr_std, 0.1414213562, 1e-9);
}

}  // namespace
}  // namespace actioncache::experiment
