// The demo policy trainer on a tiny configuration: the loss falls, and the
// saved file meets the model contract and serves through the TorchScript
// backend, instruction words and all.
#include "actioncache/train/flow_policy.h"

#include <gtest/gtest.h>

#include <sstream>

#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/train/corrections.h"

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
  FlowPolicyConfig c;
  c.conv_channels = 8;
  c.cond_dim = 32;
  c.head_hidden = 64;
  c.head_layers = 2;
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

}  // namespace
}  // namespace actioncache::train
