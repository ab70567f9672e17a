// The demo policy trainer on a tiny configuration: the loss falls, and the
// saved file meets the model contract and serves through the TorchScript
// backend, instruction words and all.
#include "actioncache/train/flow_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/sim/so101.h"
#include "actioncache/train/corrections.h"
#include "tiny_policy_config.h"

namespace actioncache::train {
namespace {

TEST(TrainerTest, TinyPolicyLearnsAndServes) {
  sim::DemoOptions d;
  d.layouts = 2;
  d.every = 3;
  d.perturb_probability = 0;
  sim::DemoSet demos = sim::CollectDemos(d);
  ASSERT_EQ(demos.successes, demos.episodes);
  ASSERT_GT(demos.samples.size(), 50u);
  const FlowPolicyConfig c = TinyPolicyConfig();
  TrainOptions o;
  o.epochs = 6;
  o.batch_size = 16;
  o.learning_rate = 3e-3;
  o.log_every = 1000;
  const std::string path = ::testing::TempDir() + "/tiny_policy.pt";
  o.inputs_key_out = ::testing::TempDir() + "/tiny_policy_input_keys.pt";
  std::ostringstream log;
  auto report = TrainFlowPolicy(c, demos.samples, o, path, log);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_LT(report->last_epoch_loss, 0.7 * report->first_epoch_loss)
      << log.str();

  auto model = engine::LoadTorchScriptModel({path, "cpu", 1});
  ASSERT_TRUE(model.ok()) << model.status();
  const engine::ModelInfo& info = (*model)->info();
  EXPECT_EQ(info.action_horizon, 10);
  EXPECT_EQ(info.action_dim, 6);
  EXPECT_EQ(info.num_steps, 10);
  EXPECT_EQ(info.observation_spec.size(), 3u);
  // Per camera and map: keypoint x, y, two elongation terms and the
  // pooled feature; then the condition c.
  EXPECT_EQ(info.key_source_dim, 2 * 5 * 8 + 32);
  const engine::Observation obs = ToEngineObservation(demos.samples[0].observation);
  ASSERT_TRUE(engine::ValidateObservation(info, obs).ok());
  const engine::Observation* batch[] = {&obs};
  auto encoded = (*model)->Encode(batch);
  ASSERT_TRUE(encoded.ok()) << encoded.status();
  std::vector<float> x(60, 0.0f), v(60);
  const int rows[] = {0};
  const float tau[] = {0.5f};
  EXPECT_TRUE((*model)->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());

  // The same weights with keys from the encoder's inputs: a longer key,
  // the same actions.
  auto inputs = engine::LoadTorchScriptModel({o.inputs_key_out, "cpu", 1});
  ASSERT_TRUE(inputs.ok()) << inputs.status();
  const int64_t vocab = static_cast<int64_t>(InstructionVocabulary(demos.samples).size());
  EXPECT_EQ((*inputs)->info().key_source_dim, 2 * 64 * 64 * 3 + 6 + vocab);
  auto encoded_inputs = (*inputs)->Encode(batch);
  ASSERT_TRUE(encoded_inputs.ok()) << encoded_inputs.status();
  std::vector<float> v_inputs(60);
  ASSERT_TRUE((*inputs)->Velocity(**encoded_inputs, rows, x, tau,
                                  absl::MakeSpan(v_inputs)).ok());
  EXPECT_EQ(v_inputs, v);

  // Rekeying the saved file gives the same model as training wrote.
  const std::string rekeyed = ::testing::TempDir() + "/tiny_rekeyed.pt";
  ASSERT_TRUE(SaveWithInputKeys(path, rekeyed).ok());
  auto again = engine::LoadTorchScriptModel({rekeyed, "cpu", 1});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ((*again)->info().key_source_dim, (*inputs)->info().key_source_dim);
  auto encoded_again = (*again)->Encode(batch);
  ASSERT_TRUE(encoded_again.ok());
  std::vector<float> v_again(60);
  ASSERT_TRUE((*again)->Velocity(**encoded_again, rows, x, tau,
                                 absl::MakeSpan(v_again)).ok());
  EXPECT_EQ(v_again, v);
  EXPECT_FALSE(SaveWithInputKeys(rekeyed + ".missing", rekeyed).ok());
}

TEST(TrainerTest, VocabularyHasEveryInstructionWord) {
  sim::DemoOptions d;
  d.layouts = 1;
  d.every = 50;
  const auto vocab = InstructionVocabulary(sim::CollectDemos(d).samples);
  for (const char* w : {"press", "button", "block", "drawer", "close"}) {
    EXPECT_NE(std::find(vocab.begin(), vocab.end(), w), vocab.end()) << w;
  }
}

TEST(TrainerTest, OptionalEncoderTermsTrainServeAndRekey) {
  sim::DemoOptions d;
  d.layouts = 1;
  d.every = 4;
  d.perturb_probability = 0;
  const sim::DemoSet demos = sim::CollectDemos(d);
  FlowPolicyConfig c = TinyPolicyConfig();
  c.edge_orientation = c.tip_pose = true;
  TrainOptions o;
  o.epochs = 1;
  o.log_every = 1000;
  const std::string path = ::testing::TempDir() + "/tiny_terms.pt";
  std::ostringstream log;
  ASSERT_TRUE(TrainFlowPolicy(c, demos.samples, o, path, log).ok()) << log.str();
  auto model = engine::LoadTorchScriptModel({path, "cpu", 1});
  ASSERT_TRUE(model.ok()) << model.status();
  // Four edge orientation terms more per camera and map.
  EXPECT_EQ((*model)->info().key_source_dim, 2 * 9 * 8 + 32);
  const engine::Observation obs = ToEngineObservation(demos.samples[0].observation);
  const engine::Observation* batch[] = {&obs};
  auto encoded = (*model)->Encode(batch);
  ASSERT_TRUE(encoded.ok()) << encoded.status();
  std::vector<float> x(60, 0.0f), v(60), v_rekeyed(60);
  const int rows[] = {0};
  const float tau[] = {0.5f};
  ASSERT_TRUE((*model)->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());
  // Rekeying keeps the terms: the same actions.
  const std::string rekeyed = ::testing::TempDir() + "/tiny_terms_inputs.pt";
  ASSERT_TRUE(SaveWithInputKeys(path, rekeyed).ok());
  auto inputs = engine::LoadTorchScriptModel({rekeyed, "cpu", 1});
  ASSERT_TRUE(inputs.ok()) << inputs.status();
  auto encoded_inputs = (*inputs)->Encode(batch);
  ASSERT_TRUE(encoded_inputs.ok());
  ASSERT_TRUE((*inputs)->Velocity(**encoded_inputs, rows, x, tau,
                                  absl::MakeSpan(v_rekeyed)).ok());
  EXPECT_EQ(v_rekeyed, v);
}

// A 64 x 64 image of a rectangle (long x wide pixels) turned by `angle`
// on a flat background, centred.
sim::Image Rectangle(double long_side, double wide, double angle) {
  sim::Image im{64, 64, std::vector<uint8_t>(64 * 64 * 3)};
  for (int r = 0; r < 64; ++r) {
    for (int c = 0; c < 64; ++c) {
      const double x = c + 0.5 - 32, y = r + 0.5 - 32;
      const double u = x * std::cos(angle) + y * std::sin(angle);
      const double v = -x * std::sin(angle) + y * std::cos(angle);
      const bool in = std::abs(u) <= long_side / 2 && std::abs(v) <= wide / 2;
      uint8_t* px = &im.rgb[(r * 64 + c) * 3];
      px[0] = in ? 200 : 150;
      px[1] = in ? 50 : 130;
      px[2] = in ? 180 : 100;
    }
  }
  return im;
}

// Term k of the orientation maps at the centre cell, over the energy.
double CentreTerm(const std::vector<float>& maps, int k) {
  const int cells = 16 * 16, centre = 8 * 16 + 8;
  return maps[k * cells + centre] / maps[4 * cells + centre];
}

TEST(TrainerTest, EdgeOrientationSeesHowASquareAndABlockLie) {
  // A square's faces: the quarter-turn term flips between 0 and 45
  // degrees and comes back at 90; its half-turn term stays near 0.
  auto square0 = EdgeOrientationMaps(Rectangle(12, 12, 0));
  auto square45 = EdgeOrientationMaps(Rectangle(12, 12, M_PI / 4));
  auto square90 = EdgeOrientationMaps(Rectangle(12, 12, M_PI / 2));
  ASSERT_TRUE(square0.ok() && square45.ok() && square90.ok());
  ASSERT_EQ(square0->size(), 5u * 16 * 16);
  EXPECT_GT(CentreTerm(*square0, 2), 0.8);
  EXPECT_LT(CentreTerm(*square45, 2), -0.8);
  EXPECT_GT(CentreTerm(*square90, 2), 0.8);
  EXPECT_LT(std::abs(CentreTerm(*square0, 0)), 0.1);
  // A long block: the half-turn term tells lengthwise from crosswise.
  auto block0 = EdgeOrientationMaps(Rectangle(23, 9, 0));
  auto block90 = EdgeOrientationMaps(Rectangle(23, 9, M_PI / 2));
  ASSERT_TRUE(block0.ok() && block90.ok());
  EXPECT_LT(CentreTerm(*block0, 0), -0.8);
  EXPECT_GT(CentreTerm(*block90, 0), 0.8);
  // A flat image has no edges anywhere.
  auto flat = EdgeOrientationMaps(Rectangle(0, 0, 0));
  ASSERT_TRUE(flat.ok());
  for (float e : absl::MakeSpan(*flat).subspan(4 * 16 * 16)) EXPECT_LT(e, 1e-6);
  EXPECT_FALSE(EdgeOrientationMaps(sim::Image{2, 3, {}}).ok());
}

TEST(TrainerTest, PoseTermsAreTheArmsForwardKinematics) {
  for (const sim::Joints& q :
       {sim::HomeJoints(), sim::Joints{0.4, 0.9, 0.3, 1.2, -2.0, 0.5},
        sim::Joints{-1.1, 0.2, 1.1, -0.6, 2.5, 1.0}}) {
    const std::vector<float> t = PoseTerms(q);
    ASSERT_EQ(t.size(), 9u);
    const sim::ArmPose p = sim::ForwardKinematics(q);
    EXPECT_NEAR(t[0], 10 * p.tip.x(), 1e-4);
    EXPECT_NEAR(t[1], 10 * p.tip.y(), 1e-4);
    EXPECT_NEAR(t[2], 10 * p.tip.z(), 1e-4);
    for (int k : {1, 2, 4}) {
      const int i = k == 1 ? 3 : k == 2 ? 5 : 7;
      EXPECT_NEAR(t[i], std::cos(k * p.yaw), 1e-5) << k;
      EXPECT_NEAR(t[i + 1], std::sin(k * p.yaw), 1e-5) << k;
    }
  }
}

}  // namespace
}  // namespace actioncache::train
