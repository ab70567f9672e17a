// Corrections (DAgger) with a real, tiny trained policy: every visited
// state the expert can plan from is labelled with a whole chunk, the
// collection is deterministic, and fine-tuning starts from the saved
// weights rather than from scratch (a widened head computing what the
// saved one did); states whose jaws are shut on nothing
// can be left out (with the committed demo policy, which grasps); chunks
// drawn between the expert's modes are counted.
#include "actioncache/train/corrections.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>

#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/train/between_modes.h"
#include "actioncache/train/flow_policy.h"
#include "tiny_policy_config.h"

namespace actioncache::train {
namespace {

TrainOptions Quick(int epochs) {
  TrainOptions o;
  o.epochs = epochs;
  o.batch_size = 16;
  o.learning_rate = 3e-3;
  o.log_every = 1000;
  return o;
}

class CorrectionsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One file per test process: ctest runs this suite's tests in parallel.
    path_ = new std::string(::testing::TempDir() + "/corrections_tiny_" +
                            std::to_string(getpid()) + ".pt");
    std::ostringstream log;
    ASSERT_TRUE(TrainFlowPolicy(TinyPolicyConfig(), TinyDemos(), Quick(4), *path_, log).ok());
  }
  static void TearDownTestSuite() {
    std::remove(path_->c_str());
    delete path_;
  }
  static std::string* path_;
};
std::string* CorrectionsTest::path_ = nullptr;

TEST_F(CorrectionsTest, LabelsTheStatesThePolicyVisitsDeterministically) {
  auto policy = engine::LoadTorchScriptModel({*path_, "cpu", 1});
  ASSERT_TRUE(policy.ok()) << policy.status();
  CorrectionOptions o;
  o.layouts = 2;
  o.batch = 4;
  o.every = 3;
  auto a = CollectCorrections(**policy, o);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->episodes, 6);
  // An untrained-looking policy wanders until the step limit: at least
  // the first states of every episode are labelled.
  ASSERT_GE(a->samples.size(), 6u * 10);
  for (const sim::DemoSample& s : a->samples) {
    ASSERT_EQ(s.chunk.size(), 10u * sim::kNumJoints);
    ASSERT_FALSE(s.observation.instruction.empty());
    ASSERT_EQ(s.observation.overhead.rgb.size(), 64u * 64 * 3);
  }
  // Each episode of a picking task tallies how its jaws first shut;
  // press_button, which keeps them shut, tallies none.
  EXPECT_EQ(a->first_grasps_by_task.count("press_button"), 0u);
  for (const char* task : {"pick_place", "drawer"}) {
    ASSERT_EQ(a->first_grasps_by_task.count(task), 1u) << task;
    const FirstGrasps& g = a->first_grasps_by_task.at(task);
    EXPECT_EQ(g.held + g.near + g.off + g.never, 2) << task;
  }
  auto b = CollectCorrections(**policy, o);
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_EQ(b->samples.size(), a->samples.size());
  for (size_t i = 0; i < a->samples.size(); ++i) {
    ASSERT_EQ(b->samples[i].chunk, a->samples[i].chunk) << i;
    ASSERT_EQ(b->samples[i].observation.state, a->samples[i].observation.state);
  }
  o.noise_seed = 1;
  auto c = CollectCorrections(**policy, o);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_NE(c->samples[5].observation.state, a->samples[5].observation.state);
}

TEST_F(CorrectionsTest, FineTuningStartsFromTheSavedWeights) {
  const std::vector<sim::DemoSample> demos = TinyDemos();
  std::ostringstream log;
  TrainOptions o = Quick(1);
  o.seed = 5;
  auto fresh = TrainFlowPolicy(TinyPolicyConfig(), demos, o,
                               ::testing::TempDir() + "/fresh.pt", log);
  ASSERT_TRUE(fresh.ok()) << fresh.status();
  o.init_from = *path_;
  auto tuned = TrainFlowPolicy(TinyPolicyConfig(), demos, o,
                               ::testing::TempDir() + "/tuned.pt", log);
  ASSERT_TRUE(tuned.ok()) << tuned.status();
  EXPECT_LT(tuned->first_epoch_loss, 0.8 * fresh->first_epoch_loss);

  FlowPolicyConfig narrower = TinyPolicyConfig();
  narrower.head_hidden = 32;
  EXPECT_FALSE(TrainFlowPolicy(narrower, demos, o,
                               ::testing::TempDir() + "/bad.pt", log).ok());
}

// The velocity of `path`'s policy for the first state of press_button 3.
std::vector<float> VelocityAtStart(const std::string& path, float tau) {
  auto policy = engine::LoadTorchScriptModel({path, "cpu", 1});
  EXPECT_TRUE(policy.ok()) << policy.status();
  if (!policy.ok()) return {};
  std::unique_ptr<sim::Task> task = sim::MakeTask("press_button");
  task->Reset(3);
  const engine::Observation obs = ToEngineObservation(sim::Observe(*task));
  const engine::Observation* batch[] = {&obs};
  auto encoded = (*policy)->Encode(batch);
  EXPECT_TRUE(encoded.ok()) << encoded.status();
  std::vector<float> x((*policy)->info().chunk_size(), 0.25f), v(x.size());
  const int rows[] = {0};
  const float taus[] = {tau};
  EXPECT_TRUE((*policy)->Velocity(**encoded, rows, x, taus, absl::MakeSpan(v)).ok());
  return v;
}

TEST_F(CorrectionsTest, AWidenedHeadStartsAsTheSavedOneAndPutsItsUnitsToUse) {
  const std::vector<sim::DemoSample> demos = TinyDemos();
  std::ostringstream log;
  FlowPolicyConfig wider = TinyPolicyConfig();
  wider.head_hidden = 96;
  TrainOptions o = Quick(0);
  o.init_from = *path_;
  const std::string widened = ::testing::TempDir() + "/widened.pt";
  auto start = TrainFlowPolicy(wider, demos, o, widened, log);
  ASSERT_TRUE(start.ok()) << start.status();
  auto saved = TrainFlowPolicy(TinyPolicyConfig(), demos, o,
                               ::testing::TempDir() + "/same.pt", log);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_GT(start->parameters, saved->parameters);
  for (float tau : {0.9f, 0.3f}) {
    const std::vector<float> a = VelocityAtStart(*path_, tau);
    const std::vector<float> b = VelocityAtStart(widened, tau);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-4) << i;
  }
  // Fine-tuned, it starts from the trained function, not from scratch.
  o.epochs = 1;
  o.seed = 5;
  auto tuned = TrainFlowPolicy(wider, demos, o,
                               ::testing::TempDir() + "/widened_tuned.pt", log);
  ASSERT_TRUE(tuned.ok()) << tuned.status();
  o.init_from.clear();
  auto fresh = TrainFlowPolicy(wider, demos, o,
                               ::testing::TempDir() + "/wide_fresh.pt", log);
  ASSERT_TRUE(fresh.ok()) << fresh.status();
  EXPECT_LT(tuned->first_epoch_loss, 0.8 * fresh->first_epoch_loss);
}

// On a layout where the demo policy's jaws shut beside the block, the
// states left out are the ones with the jaws shut, and the rest are
// labelled as before.
TEST(CorrectionsSkipMissedGraspsTest, LeavesOutJawsShutOnNothing) {
  auto policy = engine::LoadTorchScriptModel({AC_DEMO_POLICY, "cpu", 1});
  ASSERT_TRUE(policy.ok()) << policy.status();
  CorrectionOptions o;
  o.tasks = {"pick_place"};
  o.layouts = 1;
  o.batch = 1;
  o.every = 1;
  for (o.first_seed = 0; o.first_seed < 12; ++o.first_seed) {
    o.skip_missed_grasps = false;
    auto all = CollectCorrections(**policy, o);
    ASSERT_TRUE(all.ok()) << all.status();
    const FirstGrasps& g = all->first_grasps_by_task["pick_place"];
    if (g.near + g.off == 0) continue;
    o.skip_missed_grasps = true;
    auto kept = CollectCorrections(**policy, o);
    ASSERT_TRUE(kept.ok()) << kept.status();
    ASSERT_LT(kept->samples.size(), all->samples.size());
    size_t k = 0;
    for (const sim::DemoSample& s : all->samples) {
      if (k < kept->samples.size() &&
          kept->samples[k].observation.state == s.observation.state) {
        ++k;
        continue;
      }
      ASSERT_TRUE(sim::JawsClosed(s.observation.state[sim::kNumJoints - 1]));
    }
    EXPECT_EQ(k, kept->samples.size());
    return;
  }
  FAIL() << "the demo policy missed no block on the first 12 layouts";
}

TEST(CorrectionsObservationTest, MatchesTheModelContract) {
  std::unique_ptr<sim::Task> task = sim::MakeTask("pick_place");
  task->Reset(0);
  const engine::Observation e = ToEngineObservation(sim::Observe(*task));
  ASSERT_EQ(e.tensors.size(), 3u);
  EXPECT_EQ(e.tensors.at("overhead").shape, (std::vector<int64_t>{64, 64, 3}));
  EXPECT_EQ(e.tensors.at("state").data.size(), 6 * sizeof(float));
  EXPECT_EQ(e.instruction, task->instruction());
}

TEST_F(CorrectionsTest, DrawsChunksBetweenTheModesOfATaskWhoseModesPartFirst) {
  auto policy = engine::LoadTorchScriptModel({*path_, "cpu", 1});
  ASSERT_TRUE(policy.ok()) << policy.status();
  BetweenModesOptions o;
  o.layouts = 2;
  o.samples = 3;
  auto r = SampleBetweenModes(**policy, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->samples, 6);
  EXPECT_GE(r->left, 0);
  EXPECT_LE(r->left, r->samples);
  // Nothing can end further toward a mode than the whole table.
  o.leave = 1.0;
  EXPECT_EQ(SampleBetweenModes(**policy, o)->left, 0);
  // pick_place's modes share the reach and part only at the turn.
  o.task = "pick_place";
  EXPECT_EQ(SampleBetweenModes(**policy, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace actioncache::train
