// What the trainer does for cache hits: the hit shift acts on the draws
// it picks, the committed policy's last step sets a retrieved chunk's
// wrist roll again from the state, and centred keys are centred on their
// samples without changing what the policy does.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <sstream>

#include "actioncache/engine/key_projection.h"
#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/sim/demos.h"
#include "actioncache/train/corrections.h"
#include "actioncache/train/flow_policy.h"
#include "tiny_policy_config.h"

namespace actioncache::train {
namespace {

TrainReport Train(const std::vector<sim::DemoSample>& demos, double shift,
                  double share, const std::string& name) {
  TrainOptions o;
  o.epochs = 1;
  o.batch_size = 16;
  o.learning_rate = 3e-3;
  o.log_every = 1000;
  o.hit_shift = shift;
  o.hit_shift_roll = 3 * shift;
  o.hit_shift_share = share;
  std::ostringstream log;
  auto report = TrainFlowPolicy(TinyPolicyConfig(), demos, o,
                                ::testing::TempDir() + "/" + name + ".pt", log);
  EXPECT_TRUE(report.ok()) << report.status();
  return report.ok() ? *report : TrainReport{};
}

// How much of an offset of `offset` rad on the arm joints of the
// demonstrated chunk a policy's last Euler step (tau = 0.1 -> 0) keeps,
// on average over the demos: 1 for a step that keeps the chunk as it is
// (the offset scaled by 1 / 0.9 and then by 0.9), 0 for one that brings
// it all the way back to what it makes of the unshifted chunk.
double OffsetKept(const std::string& path,
                  const std::vector<sim::DemoSample>& demos, float offset,
                  size_t j0 = 0, size_t j1 = 4) {
  auto model = engine::LoadTorchScriptModel({path, "cpu", 1});
  EXPECT_TRUE(model.ok()) << model.status();
  double sum = 0;
  int n = 0;
  for (const sim::DemoSample& s : demos) {
    const engine::Observation obs = ToEngineObservation(s.observation);
    const engine::Observation* batch[] = {&obs};
    auto encoded = (*model)->Encode(batch);
    EXPECT_TRUE(encoded.ok()) << encoded.status();
    std::vector<float> step[2];
    for (int shifted = 0; shifted < 2; ++shifted) {
      std::vector<float> x(s.chunk.size()), v(s.chunk.size());
      for (size_t i = 0; i < x.size(); ++i) {
        x[i] = 0.9f * (s.chunk[i] + (shifted && i % 6 >= j0 && i % 6 < j1 ? offset : 0.0f));
      }
      const int rows[] = {0};
      const float tau[] = {0.1f};
      EXPECT_TRUE(
          (*model)->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());
      for (size_t i = 0; i < x.size(); ++i) x[i] -= 0.1f * v[i];
      step[shifted] = x;
    }
    for (size_t i = 0; i < s.chunk.size(); ++i) {
      if (i % 6 < j0 || i % 6 >= j1) continue;
      sum += (step[1][i] - step[0][i]) / offset;
      ++n;
    }
  }
  return sum / n;
}

// The shift acts only through the draws it picks: none picked, the same
// training to the bit; all below tau = 0.2 picked, a harder one.
TEST(TrainerHitsTest, HitShiftChangesOnlyTheDrawsItPicks) {
  const std::vector<sim::DemoSample> demos = TinyDemos();
  ASSERT_GT(demos.size(), 50u);
  const TrainReport plain = Train(demos, 0, 1, "plain");
  EXPECT_EQ(Train(demos, 0.3, 0, "none_picked").first_epoch_loss,
            plain.first_epoch_loss);
  EXPECT_GT(Train(demos, 0.3, 1, "all_picked").first_epoch_loss,
            plain.first_epoch_loss);
}

// A retrieved chunk's wrist roll, set for how another state's object lay,
// is what the committed policy (trained with the shift) sets again from
// this state in its last step; a policy trained without it kept about half
// of such an offset.
TEST(TrainerHitsTest, TheDemoPolicysLastStepSetsTheWristRollAgain) {
  sim::DemoOptions d;
  d.layouts = 4;
  d.first_seed = 100000;
  d.every = 7;
  d.perturb_probability = 0;
  const std::vector<sim::DemoSample> held_out = sim::CollectDemos(d).samples;
  ASSERT_GT(held_out.size(), 20u);
  EXPECT_LT(OffsetKept(AC_DEMO_POLICY, held_out, 0.5f, 4, 5), 0.15);
  EXPECT_LT(OffsetKept(AC_DEMO_POLICY, held_out, 0.1f, 0, 4), 0.15);
}

TEST(TrainerHitsTest, CenteredKeysSumToZeroOverTheirSamplesAndKeepTheActions) {
  const std::vector<sim::DemoSample> demos = TinyDemos();
  const std::string path = ::testing::TempDir() + "/uncentred.pt";
  Train(demos, 0, 1, "uncentred");
  const std::string centred = ::testing::TempDir() + "/centred.pt";
  ASSERT_TRUE(SaveWithCenteredKeys(path, demos, true, centred).ok());
  EXPECT_FALSE(SaveWithCenteredKeys(centred, demos, true, centred).ok());
  auto a = engine::LoadTorchScriptModel({path, "cpu", 1});
  auto b = engine::LoadTorchScriptModel({centred, "cpu", 1});
  ASSERT_TRUE(a.ok() && b.ok());
  // Another model name, so another key space.
  EXPECT_EQ((*b)->info().model_name,
            (*a)->info().model_name + "+standardized-keys");
  const int64_t D = (*a)->info().key_source_dim;
  ASSERT_EQ((*b)->info().key_source_dim, D);
  auto projection = engine::KeyProjection::Create({D, 16, 0.25, 7});
  ASSERT_TRUE(projection.ok());
  std::vector<double> sum_a(16), sum_b(16);
  for (const sim::DemoSample& s : demos) {
    const engine::Observation obs = ToEngineObservation(s.observation);
    const engine::Observation* batch[] = {&obs};
    auto ea = (*a)->Encode(batch);
    auto eb = (*b)->Encode(batch);
    ASSERT_TRUE(ea.ok() && eb.ok());
    auto ka = (*a)->ProjectKeys(**ea, **projection);
    auto kb = (*b)->ProjectKeys(**eb, **projection);
    ASSERT_TRUE(ka.ok() && kb.ok());
    for (int j = 0; j < 16; ++j) {
      sum_a[j] += (*ka)[j];
      sum_b[j] += (*kb)[j];
    }
    std::vector<float> x(60, 0.1f), va(60), vb(60);
    const int rows[] = {0};
    const float tau[] = {0.5f};
    ASSERT_TRUE((*a)->Velocity(**ea, rows, x, tau, absl::MakeSpan(va)).ok());
    ASSERT_TRUE((*b)->Velocity(**eb, rows, x, tau, absl::MakeSpan(vb)).ok());
    EXPECT_EQ(va, vb);
  }
  const auto norm = [](const std::vector<double>& s) {
    return std::sqrt(std::inner_product(s.begin(), s.end(), s.begin(), 0.0));
  };
  EXPECT_GT(norm(sum_a), 1.0);
  EXPECT_LT(norm(sum_b), 1e-3 * norm(sum_a));
}

}  // namespace
}  // namespace actioncache::train
