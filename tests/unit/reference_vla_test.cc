// The pi0-shaped reference VLA (models/reference_vla), exported through
// actioncache/export.py, on the TorchScript backend: its metadata, the
// load-time contract checks, and served actions against eager PyTorch for
// the same noise, one robot at a time and batched across robots.
#include <gtest/gtest.h>

#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "actioncache/engine/aoti_backend.h"
#include "actioncache/engine/flow_sampler.h"
#include "actioncache/engine/model_file.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/engine/torchscript_backend.h"
#include "../support/reference_vla_checks.h"

namespace actioncache::engine {
namespace {

using testing::CheckImage;
using testing::MaxAbsDiff;
using testing::ReadVlaChecks;
using testing::VlaCheck;

// Served to within this of eager PyTorch (float32; openpi's sampler adds
// dt to t each step, the server's grid computes t_k = 1 - k / N).
constexpr float kTolerance = 1e-4f;

std::string ModelPath(const std::string& name) {
  return absl::StrCat(AC_TEST_MODELS, "/", name, ".pt");
}

Observation VlaObservation(const VlaCheck& c) {
  Observation o;
  o.tensors["observation.images.base"] =
      HostTensor{DType::kUInt8, {32, 32, 3}, CheckImage(c.image_seed, 32)};
  HostTensor state{DType::kFloat32, {6}, {}};
  state.data.assign(reinterpret_cast<const char*>(c.state.data()),
                    c.state.size() * 4);
  o.tensors["observation.state"] = std::move(state);
  o.instruction = c.instruction;
  return o;
}

class Head final : public VelocityFn {
 public:
  Head(ModelBackend& m, const EncodedBatch& e) : m_(m), e_(e) {}
  absl::Status Velocity(absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override {
    return m_.Velocity(e_, rows, x, tau, v);
  }

 private:
  ModelBackend& m_;
  const EncodedBatch& e_;
};

// Full-NFE actions of `checks` in one batch, each from the server's noise
// of its seed, at the robot's width.
std::vector<std::vector<float>> Serve(ModelBackend& m,
                                      const std::vector<VlaCheck>& checks) {
  const ModelInfo& info = m.info();
  std::vector<Observation> obs;
  for (const VlaCheck& c : checks) obs.push_back(VlaObservation(c));
  std::vector<const Observation*> batch;
  std::vector<SampleRequest> reqs;
  for (size_t i = 0; i < checks.size(); ++i) {
    EXPECT_TRUE(ValidateObservation(info, obs[i]).ok());
    batch.push_back(&obs[i]);
    reqs.push_back({0, GaussianNoise(checks[i].noise_seed, info.chunk_size()),
                    {}});
  }
  auto encoded = m.Encode(batch);
  EXPECT_TRUE(encoded.ok()) << encoded.status();
  if (!encoded.ok()) return {};
  Head head(m, **encoded);
  auto results = SampleBatch(head, info.time_convention, info.num_steps,
                             info.chunk_size(), reqs);
  EXPECT_TRUE(results.ok()) << results.status();
  std::vector<std::vector<float>> out;
  for (const SampleResult& r : *results) {
    out.push_back(RobotActions(info, r.actions));
  }
  return out;
}

std::unique_ptr<ModelBackend> LoadVla(const std::string& name) {
  auto m = LoadTorchScriptModel({ModelPath(name), "cpu", 1});
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? std::move(*m) : nullptr;
}

class ReferenceVlaTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!std::ifstream(ModelPath(GetParam()))) {
      GTEST_SKIP() << "built without SentencePiece";
    }
  }
};

TEST_P(ReferenceVlaTest, MetadataStatesThePaddedWidthAndThePrompt) {
  auto m = LoadVla(GetParam());
  ASSERT_TRUE(m);
  const ModelInfo& info = m->info();
  EXPECT_EQ(info.action_horizon, 10);
  EXPECT_EQ(info.action_dim, 32);
  EXPECT_EQ(info.robot_action_dim(), 6);
  EXPECT_EQ(info.num_steps, 10);
  EXPECT_EQ(info.prompt_length, 16);
  EXPECT_EQ(info.weights_digest.size(), 64u);
  // key_source: the prefix's embeddings, 32 or 38 tokens of width 128, and
  // pi0's appended state.
  const int64_t d = GetParam() == "reference_vla_pi05" ? 38 * 128
                    : GetParam() == "reference_vla"    ? 32 * 128 + 6
                                                       : 32 * 128;
  EXPECT_EQ(info.key_source_dim, d);
}

TEST_P(ReferenceVlaTest, ServedActionsMatchEagerPyTorch) {
  auto m = LoadVla(GetParam());
  ASSERT_TRUE(m);
  const std::vector<VlaCheck> checks =
      ReadVlaChecks(absl::StrCat(AC_TEST_MODELS, "/", GetParam(), "_check.tsv"));
  ASSERT_EQ(checks.size(), 4u);
  // All four robots in one batch: the KV cache is batched like any
  // condition tensor, and rows with different prompts share the call.
  const auto batched = Serve(*m, checks);
  ASSERT_EQ(batched.size(), checks.size());
  float worst = 0, worst_solo = 0;
  for (size_t i = 0; i < checks.size(); ++i) {
    ASSERT_EQ(batched[i].size(), 60u);
    worst = std::max(worst, MaxAbsDiff(batched[i], checks[i].actions));
    EXPECT_LT(MaxAbsDiff(batched[i], checks[i].actions), kTolerance) << i;
    // One robot alone: the same up to BLAS rounding of a row's place in
    // a batch.
    const auto solo = Serve(*m, {checks[i]});
    ASSERT_EQ(solo.size(), 1u);
    worst_solo = std::max(worst_solo, MaxAbsDiff(solo[0], batched[i]));
    EXPECT_LT(MaxAbsDiff(solo[0], batched[i]), 1e-5f) << i;
  }
  // In the test's XML report (--gtest_output=xml): the figures the docs give.
  RecordProperty("max_error_vs_eager", absl::StrFormat("%.3g", worst));
  RecordProperty("max_error_solo_vs_batched",
                 absl::StrFormat("%.3g", worst_solo));
}

INSTANTIATE_TEST_SUITE_P(Variants, ReferenceVlaTest,
                         ::testing::Values("reference_vla",
                                           "reference_vla_pi05",
                                           "reference_vla_nostate"));

TEST(ReferenceVlaKeyTest, TheWarmUpFindsWhatTheKeyIgnores) {
  if (!std::ifstream(ModelPath("reference_vla"))) GTEST_SKIP();
  auto with_state = LoadVla("reference_vla");
  auto without = LoadVla("reference_vla_nostate");
  auto pi05 = LoadVla("reference_vla_pi05");
  ASSERT_TRUE(with_state && without && pi05);
  EXPECT_TRUE(with_state->info().key_ignores.empty());
  EXPECT_TRUE(pi05->info().key_ignores.empty());  // state tokens in the prefix
  EXPECT_EQ(without->info().key_ignores,
            std::vector<std::string>{"observation.state"});
}

TEST(ContractCheckTest, ADeclaredStateInKeyIsChecked) {
  auto m = LoadTorchScriptModel({ModelPath("state_key_liar"), "cpu", 1});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(m.status().message().find("state"), std::string::npos);
}

TEST(ContractCheckTest, AKvCacheNeedsItsPadMask) {
  auto m = LoadTorchScriptModel({ModelPath("kv_without_mask"), "cpu", 1});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(m.status().message().find("prefix_pad_mask"), std::string::npos);
}

// Answers go through the action map; the sampler and cache do not.
TEST(ContractCheckTest, AnswersAreUnnormalizedByTheActionMap) {
  auto m = LoadTorchScriptModel({ModelPath("scaled_actions"), "cpu", 1});
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ((*m)->info().action_scale, (std::vector<float>{2, -1}));
  EngineOptions options;
  options.key_dim = 16;
  options.density = 0.25;
  auto engine = PolicyEngine::Create(options, m->get(), nullptr);
  ASSERT_TRUE(engine.ok()) << engine.status();
  PredictInput in;
  in.observation.tensors["state"] =
      HostTensor{DType::kFloat32, {4}, std::string(16, '\0')};
  in.observation.tensors["camera"] =
      HostTensor{DType::kUInt8, {8, 8, 3}, std::string(192, '\3')};
  in.options.noise_seed = 5;
  auto out = (*engine)->PredictSync(std::move(in));
  ASSERT_TRUE(out.ok()) << out.status();
  const std::vector<float> x = GaussianNoise(5, 4 * 3);  // velocity 0
  ASSERT_EQ(out->actions.size(), 4u * 2);
  for (int h = 0; h < 4; ++h) {
    EXPECT_FLOAT_EQ(out->actions[h * 2], 0.5f + 2 * x[h * 3]);
    EXPECT_FLOAT_EQ(out->actions[h * 2 + 1], 10.0f - x[h * 3 + 1]);
  }
  auto bad = LoadTorchScriptModel({ModelPath("bad_action_map"), "cpu", 1});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
}

// The metadata export_reference_vla.py writes for a package of the model
// (export.package_metadata) parses to the contract the TorchScript file
// states.
TEST(PackageContractTest, PythonMetadataParsesToTheSameContract) {
  if (!std::ifstream(ModelPath("reference_vla"))) GTEST_SKIP();
  std::map<std::string, std::string> metadata;
  std::ifstream in(absl::StrCat(AC_TEST_MODELS,
                                "/reference_vla_package_metadata.tsv"));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> kv = absl::StrSplit(line, absl::MaxSplits('\t', 1));
    if (kv.size() == 2) metadata[kv[0]] = kv[1];
  }
  auto c = ParsePackageContract(metadata);
  ASSERT_TRUE(c.ok()) << c.status();
  auto ts = LoadVla("reference_vla");
  ASSERT_TRUE(ts);
  const ModelInfo& want = ts->info();
  EXPECT_EQ(c->info.model_name, want.model_name);
  EXPECT_EQ(c->info.action_horizon, want.action_horizon);
  EXPECT_EQ(c->info.action_dim, want.action_dim);
  EXPECT_EQ(c->info.robot_action_dim(), want.robot_action_dim());
  EXPECT_EQ(c->info.num_steps, want.num_steps);
  EXPECT_EQ(c->info.time_convention, want.time_convention);
  EXPECT_EQ(c->info.prompt_length, want.prompt_length);
  EXPECT_EQ(c->info.state_in_key, std::optional<bool>(true));
  ASSERT_EQ(c->info.observation_spec.size(), want.observation_spec.size());
  for (size_t i = 0; i < want.observation_spec.size(); ++i) {
    EXPECT_EQ(c->info.observation_spec[i].name, want.observation_spec[i].name);
    EXPECT_EQ(c->info.observation_spec[i].dtype, want.observation_spec[i].dtype);
    EXPECT_EQ(c->info.observation_spec[i].shape, want.observation_spec[i].shape);
  }
  EXPECT_EQ(c->tokenizer, "reference_vla.spm.model");
  EXPECT_EQ(c->encode_inputs.back(), "instruction_mask");
  EXPECT_EQ(c->encode_outputs.size(), 3u + 2 * 4);  // + 4 layers of K, V
}

TEST(PackageContractTest, BadMetadataIsRefused) {
  std::map<std::string, std::string> ok = {
      {"model_name", "m"}, {"action_horizon", "4"}, {"action_dim", "8"},
      {"output_action_dim", "2"}, {"num_steps", "5"},
      {"time_convention", "noise_at_0"},
      {"observation_spec", "state:float32:4;camera:uint8:8x8x3"},
      {"encode_inputs", "state,camera"}, {"encode_outputs", "key_source,c"}};
  ASSERT_TRUE(ParsePackageContract(ok).ok());
  auto with = [&](const std::string& key, const std::string& value) {
    auto m = ok;
    if (value.empty()) m.erase(key); else m[key] = value;
    return ParsePackageContract(m).status().code();
  };
  const auto kBad = absl::StatusCode::kInvalidArgument;
  EXPECT_EQ(with("num_steps", ""), kBad);
  EXPECT_EQ(with("output_action_dim", "9"), kBad);
  EXPECT_EQ(with("observation_spec", "state:float99:4"), kBad);
  EXPECT_EQ(with("observation_spec", "state:float32:0"), kBad);
  EXPECT_EQ(with("encode_outputs", "c"), kBad);
  EXPECT_EQ(with("encode_inputs", "state,instruction_tokens"), kBad);
  EXPECT_EQ(with("encode_inputs", "state,elsewhere"), kBad);
}

TEST(ModelFileTest, APackageNeedsLibTorch26) {
  auto m = LoadModelFile({"/nonexistent/policy.pt2", "cpu", 1});
  ASSERT_FALSE(m.ok());
  if (!AotiPackagesSupported()) {
    EXPECT_EQ(m.status().code(), absl::StatusCode::kUnimplemented);
  }
  auto ts = LoadModelFile({"/nonexistent/policy.pt", "cpu", 1});
  EXPECT_FALSE(ts.ok());
  EXPECT_NE(ts.status().code(), absl::StatusCode::kUnimplemented);
}

}  // namespace
}  // namespace actioncache::engine
