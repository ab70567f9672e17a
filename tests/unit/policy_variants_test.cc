// Every variant of the demo policy's TorchScript methods: each key source
// (the encoder's outputs, them centred, its inputs) with and without each
// optional encoder term, and heads of one to three hidden layers. Each is
// built, saved, loaded through the TorchScript backend (which checks the
// model contract and warms both methods up) and run on a batch, with the
// shapes its configuration gives; all three key sources of one set of
// weights answer alike.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/train/corrections.h"
#include "actioncache/train/flow_policy.h"
#include "tiny_policy_config.h"

namespace actioncache::train {
namespace {

struct Terms {
  bool edge_orientation;
  bool tip_pose;
  int head_layers;
};

void PrintTo(const Terms& t, std::ostream* out) {
  *out << "edges " << t.edge_orientation << ", pose " << t.tip_pose << ", "
       << t.head_layers << " hidden layers";
}

class PolicyVariantsTest : public ::testing::TestWithParam<Terms> {};

// A few of the expert's samples of every task.
std::vector<sim::DemoSample> FewDemos() {
  sim::DemoOptions d;
  d.layouts = 1;
  d.every = 20;
  d.perturb_probability = 0;
  return sim::CollectDemos(d).samples;
}

// The velocity of `path`'s model for the first two samples at x = 0,
// tau = 0.5, after checking its metadata and key size `key_dim`.
std::vector<float> Velocity(const std::string& path, int64_t key_dim,
                            const std::vector<sim::DemoSample>& demos) {
  auto model = engine::LoadTorchScriptModel({path, "cpu", 1});
  EXPECT_TRUE(model.ok()) << path << ": " << model.status();
  if (!model.ok()) return {};
  const engine::ModelInfo& info = (*model)->info();
  EXPECT_EQ(info.action_horizon, 10);
  EXPECT_EQ(info.action_dim, 6);
  EXPECT_EQ(info.num_steps, 10);
  EXPECT_EQ(info.observation_spec.size(), 3u);
  EXPECT_EQ(info.key_source_dim, key_dim) << path;
  const engine::Observation a = ToEngineObservation(demos[0].observation);
  const engine::Observation b = ToEngineObservation(demos[1].observation);
  const engine::Observation* batch[] = {&a, &b};
  auto encoded = (*model)->Encode(batch);
  EXPECT_TRUE(encoded.ok()) << encoded.status();
  if (!encoded.ok()) return {};
  std::vector<float> x(2 * 60, 0.0f), v(2 * 60, NAN);
  const int rows[] = {0, 1};
  const float tau[] = {0.5f, 0.5f};
  EXPECT_TRUE((*model)->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());
  for (float f : v) EXPECT_TRUE(std::isfinite(f)) << path;
  return v;
}

TEST_P(PolicyVariantsTest, EveryKeySourceLoadsAndRuns) {
  const Terms t = GetParam();
  const std::vector<sim::DemoSample> demos = FewDemos();
  ASSERT_GE(demos.size(), 2u);
  FlowPolicyConfig c = TinyPolicyConfig();
  c.edge_orientation = t.edge_orientation;
  c.tip_pose = t.tip_pose;
  c.head_layers = t.head_layers;
  const std::string base = absl::StrCat(
      ::testing::TempDir(), "/variant_", t.edge_orientation, t.tip_pose,
      t.head_layers);
  TrainOptions o;
  o.epochs = 0;  // the initial weights, saved
  o.inputs_key_out = base + "_inputs.pt";
  std::ostringstream log;
  ASSERT_TRUE(TrainFlowPolicy(c, demos, o, base + ".pt", log).ok());
  ASSERT_TRUE(SaveWithCenteredKeys(base + ".pt", demos, true,
                                   base + "_centered.pt").ok());

  const int64_t words =
      static_cast<int64_t>(InstructionVocabulary(demos).size());
  const int64_t outputs =
      2 * (t.edge_orientation ? 9 : 5) * c.conv_channels + c.cond_dim;
  const std::vector<float> v = Velocity(base + ".pt", outputs, demos);
  EXPECT_EQ(Velocity(base + "_centered.pt", outputs, demos), v);
  EXPECT_EQ(Velocity(base + "_inputs.pt", 2 * 64 * 64 * 3 + 6 + words, demos),
            v);
}

// The contract's attributes are checked as they are written: a horizon
// the backend would refuse is no policy file.
TEST(PolicyContractTest, AHorizonOfZeroIsRefusedBeforeTraining) {
  FlowPolicyConfig c = TinyPolicyConfig();
  c.horizon = 0;
  TrainOptions o;
  o.epochs = 0;
  std::ostringstream log;
  const auto report = TrainFlowPolicy(
      c, FewDemos(), o, ::testing::TempDir() + "/no_horizon.pt", log);
  EXPECT_EQ(report.status().code(), absl::StatusCode::kInvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(
    AllTerms, PolicyVariantsTest,
    ::testing::Values(Terms{false, false, 1}, Terms{true, false, 2},
                      Terms{false, true, 3}, Terms{true, true, 2}),
    [](const ::testing::TestParamInfo<Terms>& info) {
      return absl::StrCat(info.param.edge_orientation ? "Edges" : "NoEdges",
                          info.param.tip_pose ? "Pose" : "NoPose",
                          info.param.head_layers, "Layers");
    });

}  // namespace
}  // namespace actioncache::train
