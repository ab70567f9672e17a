// The demo policy's module: metadata, weights, buffers and methods.
#include "policy_model.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/model_contract.h"
#include "actioncache/sim/so101.h"

namespace actioncache::train {
namespace {

constexpr int kJoints = sim::kNumJoints;
constexpr int kFreqs = 8;
constexpr int kPoseTerms = 9;  // what the script's pose() returns per row

void AddLinear(torch::jit::Module& m, const std::string& name, int64_t in,
               int64_t out) {
  m.register_parameter(name + "_w",
                       torch::randn({in, out}) * std::sqrt(2.0 / in), false);
  m.register_parameter(name + "_b", torch::zeros({out}), false);
}

void AddConv(torch::jit::Module& m, const std::string& name, int64_t in,
             int64_t out) {
  m.register_parameter(name + "_w",
                       torch::randn({out, in, 3, 3}) * std::sqrt(2.0 / (9 * in)),
                       false);
  m.register_parameter(name + "_b", torch::zeros({out}), false);
}

engine::ModelContract ContractOf(const FlowPolicyConfig& c) {
  engine::ModelContract contract;
  contract.model_name = c.model_name;
  contract.action_horizon = c.horizon;
  contract.action_dim = kJoints;
  contract.num_steps = c.num_steps;
  contract.time_convention = engine::TimeConvention::kNoiseAt1;
  const int64_t s = c.image_size;
  for (const char* cam : {"overhead", "wrist"}) {
    contract.observation_spec.push_back({cam, engine::DType::kUInt8, {s, s, 3}});
  }
  contract.observation_spec.push_back(
      {"state", engine::DType::kFloat32, {kJoints}});
  return contract;
}

absl::Status AddMetadata(torch::jit::Module& m, const FlowPolicyConfig& c,
                         const std::vector<std::string>& vocab) {
  RETURN_IF_ERROR(engine::SetContractAttributes(ContractOf(c), m));
  c10::List<std::string> words;
  for (const std::string& w : vocab) words.push_back(w);
  m.register_attribute("vocab", c10::ListType::ofStrings(), words);
  return absl::OkStatus();
}

// Cell centres in [-1, 1] of a side x side feature map, row-major.
void AddGrid(torch::jit::Module& m, int64_t side) {
  const at::Tensor r = (torch::arange(side).to(torch::kFloat) + 0.5) /
                           static_cast<double>(side) * 2 - 1;
  m.register_buffer("grid_x", r.repeat({side}).view({1, 1, -1}));
  m.register_buffer("grid_y",
                    r.repeat_interleave(side).view({1, 1, -1}));
}

// Sobel x and y kernels for each colour channel (a grouped conv), and the
// means over each grid cell's 4 x 4 pixels and then over 3 x 3 cells, for
// the script's orientation().
void AddOrientationKernels(torch::jit::Module& m) {
  const at::Tensor sx = torch::tensor({-1.0f, 0.0f, 1.0f, -2.0f, 0.0f, 2.0f,
                                       -1.0f, 0.0f, 1.0f}).view({3, 3});
  m.register_buffer("sobel", torch::stack({sx, sx.t()}).repeat({3, 1, 1})
                                 .view({6, 1, 3, 3}).contiguous());
  m.register_buffer("pool", torch::full({5, 1, 4, 4}, 1.0 / 16));
  m.register_buffer("blur", torch::full({5, 1, 3, 3}, 1.0 / 9));
}

// The cameras' convs and FiLM layers, the keypoint grid and gains, and
// the optional terms' buffers.
void AddEncoder(torch::jit::Module& m, const FlowPolicyConfig& c,
                int64_t words) {
  const int ch = c.conv_channels;
  for (const char* cam : {"o", "w"}) {
    AddConv(m, absl::StrCat(cam, "1"), 3, ch / 2);
    AddConv(m, absl::StrCat(cam, "2"), ch / 2, ch);
    AddConv(m, absl::StrCat(cam, "3"), ch, ch);  // keypoint maps
    // FiLM from the instruction, starting as the identity.
    m.register_parameter(absl::StrCat("f", cam, "_w"),
                         torch::zeros({words, 2 * ch}), false);
    m.register_parameter(absl::StrCat("f", cam, "_b"), torch::zeros({2 * ch}),
                         false);
  }
  AddGrid(m, (c.image_size + 3) / 4);
  if (c.edge_orientation) AddOrientationKernels(m);
  m.register_parameter("kp_gain", torch::full({1}, 10.0), false);
  m.register_parameter("shape_gain", torch::full({1}, 2.0), false);
  if (c.tip_pose) {
    m.register_buffer("arm", torch::tensor({sim::kArm.shoulder_r,
                                            sim::kArm.shoulder_z, sim::kArm.upper,
                                            sim::kArm.lower, sim::kArm.tool},
                                           torch::kFloat));
  }
}

// Per camera and map: keypoint x, y, the elongation (sxx - syy, sxy) of
// a softer map (and four edge orientation terms); plus the pooled
// features.
int64_t CameraFeatures(const FlowPolicyConfig& c) {
  return 2 * ((c.edge_orientation ? 9 : 5) * c.conv_channels);
}

// The condition MLP e1, e2 and the action head h0 .. and out.
void AddMlps(torch::jit::Module& m, const FlowPolicyConfig& c, int64_t words) {
  const int64_t pose_terms = c.tip_pose ? kPoseTerms : 0;
  AddLinear(m, "e1", CameraFeatures(c) + kJoints + pose_terms + words,
            c.cond_dim);
  AddLinear(m, "e2", c.cond_dim, c.cond_dim);
  AddLinear(m, "h0", c.horizon * kJoints + c.cond_dim + 2 * kFreqs,
            c.head_hidden);
  for (int i = 1; i < c.head_layers; ++i) {
    AddLinear(m, absl::StrCat("h", i), c.head_hidden, c.head_hidden);
  }
  AddLinear(m, "out", c.head_hidden, c.horizon * kJoints);
  std::vector<float> freqs;
  for (int i = 0; i < kFreqs; ++i) freqs.push_back(std::pow(2.0f, i));
  m.register_buffer("freqs", torch::tensor(freqs));
}

}  // namespace

absl::StatusOr<torch::jit::Module> BuildPolicy(
    const FlowPolicyConfig& c, const std::vector<std::string>& vocab,
    KeySource key_source) {
  torch::jit::Module m("DemoFlowPolicy");
  RETURN_IF_ERROR(AddMetadata(m, c, vocab));
  const int64_t words = static_cast<int64_t>(vocab.size());
  AddEncoder(m, c, words);
  AddMlps(m, c, words);
  if (key_source == KeySource::kCenteredOutputs) {
    const int64_t dim = CameraFeatures(c) + c.cond_dim;
    m.register_buffer("key_mean", torch::zeros({dim}));
    m.register_buffer("key_scale", torch::ones({dim}));
  }
  m.define(PolicyScript(
      {key_source, c.edge_orientation, c.tip_pose, c.head_layers}));
  return m;
}

absl::StatusOr<torch::jit::Module> WithKeySource(
    const torch::jit::Module& trained, const FlowPolicyConfig& c,
    const std::vector<std::string>& vocab, KeySource key_source) {
  ASSIGN_OR_RETURN(torch::jit::Module m, BuildPolicy(c, vocab, key_source));
  torch::NoGradGuard no_grad;
  for (const auto& p : trained.named_parameters()) {
    m.attr(p.name).toTensor().copy_(p.value);
  }
  return m;
}

FlowPolicyConfig ConfigOf(const torch::jit::Module& m,
                          std::vector<std::string>& vocab) {
  FlowPolicyConfig c;
  c.model_name = m.attr("model_name").toStringRef();
  c.horizon = static_cast<int>(m.attr("action_horizon").toInt());
  c.num_steps = static_cast<int>(m.attr("num_steps").toInt());
  c.image_size = static_cast<int>(
      m.attr("observation_spec").toList().get(0).toTupleRef().elements()[2]
          .toIntList()[0]);
  c.conv_channels = static_cast<int>(m.attr("o3_w").toTensor().size(0));
  c.cond_dim = static_cast<int>(m.attr("e2_w").toTensor().size(0));
  c.head_hidden = static_cast<int>(m.attr("h0_w").toTensor().size(1));
  c.edge_orientation = m.hasattr("sobel");
  c.tip_pose = m.hasattr("arm");
  c.head_layers = 0;
  while (m.hasattr(absl::StrCat("h", c.head_layers, "_w"))) ++c.head_layers;
  vocab.clear();
  for (const c10::IValue& w : m.attr("vocab").toListRef()) {
    vocab.push_back(w.toStringRef());
  }
  return c;
}

}  // namespace actioncache::train
