// Building, training and saving the demo policy. The only trainer file
// that includes LibTorch.
#include "actioncache/train/flow_policy.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/so101.h"
#include "policy_script.h"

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

void AddMetadata(torch::jit::Module& m, const FlowPolicyConfig& c,
                 const std::vector<std::string>& vocab) {
  m.register_attribute("model_name", c10::StringType::get(), c.model_name);
  m.register_attribute("action_horizon", c10::IntType::get(),
                       int64_t{c.horizon});
  m.register_attribute("action_dim", c10::IntType::get(), int64_t{kJoints});
  m.register_attribute("num_steps", c10::IntType::get(), int64_t{c.num_steps});
  m.register_attribute("time_convention", c10::StringType::get(),
                       std::string("noise_at_1"));
  auto spec_type = c10::ListType::create(c10::TupleType::create(
      {c10::StringType::get(), c10::StringType::get(),
       c10::ListType::ofInts()}));
  c10::impl::GenericList spec(spec_type->getElementType());
  const int64_t s = c.image_size;
  for (const char* cam : {"overhead", "wrist"}) {
    spec.push_back(c10::ivalue::Tuple::create(
        {std::string(cam), std::string("uint8"), c10::List<int64_t>({s, s, 3})}));
  }
  spec.push_back(c10::ivalue::Tuple::create(
      {std::string("state"), std::string("float32"),
       c10::List<int64_t>({kJoints})}));
  m.register_attribute("observation_spec", spec_type, spec);
  c10::List<std::string> words;
  for (const std::string& w : vocab) words.push_back(w);
  m.register_attribute("vocab", c10::ListType::ofStrings(), words);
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

torch::jit::Module Build(const FlowPolicyConfig& c,
                         const std::vector<std::string>& vocab,
                         KeySource key_source) {
  torch::jit::Module m("DemoFlowPolicy");
  AddMetadata(m, c, vocab);
  const int ch = c.conv_channels;
  for (const char* cam : {"o", "w"}) {
    AddConv(m, absl::StrCat(cam, "1"), 3, ch / 2);
    AddConv(m, absl::StrCat(cam, "2"), ch / 2, ch);
    AddConv(m, absl::StrCat(cam, "3"), ch, ch);  // keypoint maps
    // FiLM from the instruction, starting as the identity.
    m.register_parameter(absl::StrCat("f", cam, "_w"),
                         torch::zeros({static_cast<int64_t>(vocab.size()), 2 * ch}),
                         false);
    m.register_parameter(absl::StrCat("f", cam, "_b"), torch::zeros({2 * ch}),
                         false);
  }
  AddGrid(m, (c.image_size + 3) / 4);
  if (c.edge_orientation) AddOrientationKernels(m);
  m.register_parameter("kp_gain", torch::full({1}, 10.0), false);
  m.register_parameter("shape_gain", torch::full({1}, 2.0), false);
  // Per camera and map: keypoint x, y, the elongation (sxx - syy, sxy) of
  // a softer map (and four edge orientation terms); plus the pooled
  // features.
  const int64_t feat = 2 * ((c.edge_orientation ? 9 : 5) * ch);
  int64_t pose_terms = 0;
  if (c.tip_pose) {
    m.register_buffer("arm", torch::tensor({sim::kArm.shoulder_r,
                                            sim::kArm.shoulder_z, sim::kArm.upper,
                                            sim::kArm.lower, sim::kArm.tool},
                                           torch::kFloat));
    pose_terms = kPoseTerms;
  }
  AddLinear(m, "e1",
            feat + kJoints + pose_terms + static_cast<int64_t>(vocab.size()),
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
  if (key_source == KeySource::kCenteredOutputs) {
    m.register_buffer("key_mean", torch::zeros({feat + c.cond_dim}));
    m.register_buffer("key_scale", torch::ones({feat + c.cond_dim}));
  }
  m.define(PolicyScript(key_source, {c.edge_orientation, c.tip_pose}) +
           VelocityScript(c.head_layers));
  return m;
}

// A policy of `c` under `key_source` holding the trained weights.
torch::jit::Module WithKeySource(const torch::jit::Module& trained,
                                 const FlowPolicyConfig& c,
                                 const std::vector<std::string>& vocab,
                                 KeySource key_source) {
  torch::jit::Module m = Build(c, vocab, key_source);
  torch::NoGradGuard no_grad;
  for (const auto& p : trained.named_parameters()) {
    m.attr(p.name).toTensor().copy_(p.value);
  }
  return m;
}

// The trained weights under the other key source, saved to `path`.
void SaveWithKeySource(const torch::jit::Module& trained,
                       const FlowPolicyConfig& c,
                       const std::vector<std::string>& vocab,
                       KeySource key_source, const std::string& path) {
  WithKeySource(trained, c, vocab, key_source).save(path);
}

// The configuration a saved demo policy was built with, from its
// attributes and parameter shapes.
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

// Copies `saved` into the leading block of `into` (a head layer widened
// from `saved`'s width to `into`'s), or all of it when the shapes agree.
bool CopyLeading(const at::Tensor& saved, at::Tensor into) {
  if (saved.dim() != into.dim()) return false;
  at::Tensor block = into;
  for (int64_t d = 0; d < saved.dim(); ++d) {
    if (saved.size(d) > into.size(d)) return false;
    block = block.narrow(d, 0, saved.size(d));
  }
  block.copy_(saved);
  return true;
}

// After CopyLeading into a head widened from `from` units: the units
// added feed none of the old ones nor the output, so the widened head
// computes what the saved one did, and training puts them to use (their
// incoming weights keep their random start).
void SilenceAddedUnits(torch::jit::Module& m, int layers, int64_t from) {
  for (int i = 1; i <= layers; ++i) {
    const std::string name = i < layers ? absl::StrCat("h", i, "_w") : "out_w";
    at::Tensor w = m.attr(name).toTensor();
    const int64_t old_out = i < layers ? from : w.size(1);
    w.narrow(0, from, w.size(0) - from).narrow(1, 0, old_out).zero_();
  }
}

// A fresh policy of `c`'s shape holding the weights saved at `path`, whose
// vocabulary replaces `vocab`. The saved head may be narrower than `c`'s
// (the same layers, fewer units): it is widened without changing what it
// computes.
absl::StatusOr<torch::jit::Module> StartFrom(const std::string& path,
                                             const FlowPolicyConfig& c,
                                             std::vector<std::string>& vocab) {
  torch::jit::Module saved = torch::jit::load(path);
  const FlowPolicyConfig s = ConfigOf(saved, vocab);
  if (s.horizon != c.horizon || s.image_size != c.image_size ||
      s.conv_channels != c.conv_channels || s.cond_dim != c.cond_dim ||
      s.head_hidden > c.head_hidden || s.head_layers != c.head_layers ||
      s.edge_orientation != c.edge_orientation || s.tip_pose != c.tip_pose) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, " was built with another configuration"));
  }
  torch::jit::Module m = Build(c, vocab, KeySource::kEncoderOutputs);
  torch::NoGradGuard no_grad;
  for (const auto& p : saved.named_parameters()) {
    if (!m.hasattr(p.name) || !CopyLeading(p.value, m.attr(p.name).toTensor())) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, " has a parameter ", p.name, " this encoder does not"));
    }
  }
  if (s.head_hidden < c.head_hidden) {
    SilenceAddedUnits(m, c.head_layers, s.head_hidden);
  }
  return m;
}

// Bag of instruction words, as the model's words() computes it.
std::vector<float> Words(const std::string& instruction,
                         const std::vector<std::string>& vocab) {
  std::vector<float> v(vocab.size(), 0.0f);
  for (absl::string_view w : absl::StrSplit(instruction, ' ')) {
    auto it = std::find(vocab.begin(), vocab.end(), w);
    if (it != vocab.end()) v[it - vocab.begin()] = 1.0f;
  }
  return v;
}

struct Batch {
  at::Tensor overhead, wrist, state, words, actions;
};

Batch MakeBatch(const std::vector<sim::DemoSample>& demos,
                const std::vector<size_t>& idx,
                const std::vector<std::string>& vocab, int image_size,
                int horizon) {
  const int64_t b = static_cast<int64_t>(idx.size()), s = image_size;
  Batch out{torch::empty({b, s, s, 3}, torch::kByte),
            torch::empty({b, s, s, 3}, torch::kByte),
            torch::empty({b, kJoints}), torch::empty({b, (int64_t)vocab.size()}),
            torch::empty({b, horizon, kJoints})};
  for (int64_t i = 0; i < b; ++i) {
    const sim::DemoSample& d = demos[idx[i]];
    std::memcpy(out.overhead[i].data_ptr(), d.observation.overhead.rgb.data(),
                s * s * 3);
    std::memcpy(out.wrist[i].data_ptr(), d.observation.wrist.rgb.data(),
                s * s * 3);
    std::memcpy(out.state[i].data_ptr(), d.observation.state.data(),
                kJoints * sizeof(float));
    const std::vector<float> w = Words(d.observation.instruction, vocab);
    std::memcpy(out.words[i].data_ptr(), w.data(), w.size() * sizeof(float));
    std::memcpy(out.actions[i].data_ptr(), d.chunk.data(),
                d.chunk.size() * sizeof(float));
  }
  return out;
}

// `a` ([B, H, J]) with the rows TrainOptions::hit_shift picks (by `tau`)
// shifted by a random offset plus a random drift over the horizon.
at::Tensor HitShifted(const at::Tensor& a, const at::Tensor& tau,
                      const TrainOptions& o) {
  if ((o.hit_shift <= 0 && o.hit_shift_roll <= 0) || o.hit_shift_share <= 0) {
    return a;
  }
  const int64_t b = a.size(0), h = a.size(1);
  std::vector<float> per_joint(kJoints, static_cast<float>(o.hit_shift));
  per_joint[sim::kRoll] = static_cast<float>(o.hit_shift_roll);
  per_joint[sim::kGripper] = 0.0f;
  const at::Tensor scale = torch::tensor(per_joint).view({1, 1, kJoints});
  const at::Tensor ramp =
      (torch::arange(h).to(torch::kFloat) / std::max<int64_t>(1, h - 1))
          .view({1, h, 1});
  const at::Tensor offset = torch::randn({b, 1, kJoints}) * scale;
  const at::Tensor drift = torch::randn({b, 1, kJoints}) * scale;
  const at::Tensor picked =
      ((tau < o.hit_shift_below) & (torch::rand({b}) < o.hit_shift_share))
          .to(torch::kFloat)
          .view({b, 1, 1});
  return a + picked * (offset + drift * ramp);
}

// Flow-matching loss of one batch (noise at tau = 1), with
// TrainOptions::noise_samples draws of (tau, eps) per observation: the
// encoder runs once for all of them. The head predicts the clean chunk
// (loss on it), its velocity follows.
at::Tensor Loss(torch::jit::Module& m, const Batch& batch,
                const TrainOptions& o) {
  const int k = std::max(1, o.noise_samples);
  const at::Tensor a = batch.actions.repeat_interleave(k, 0);
  const int64_t b = a.size(0);
  const at::Tensor tau = torch::rand({b});
  const at::Tensor eps = torch::randn_like(a);
  const at::Tensor t = tau.view({b, 1, 1});
  const at::Tensor x = t * eps + (1 - t) * HitShifted(a, tau, o);
  c10::Dict<std::string, at::Tensor> cond;
  for (const auto& kv : m.get_method("features")(
                            {batch.overhead, batch.wrist, batch.state,
                             batch.words})
                            .toGenericDict()) {
    cond.insert(kv.key().toStringRef(),
                kv.value().toTensor().repeat_interleave(k, 0));
  }
  const at::Tensor a_hat = m.get_method("denoise")({x, tau, cond}).toTensor();
  return torch::mse_loss(a_hat, a);
}

}  // namespace

namespace {

// `s` with its one `from` replaced by `to` (the script pieces are fixed,
// so a missing one is a programming error).
void ReplaceOnce(std::string& s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  if (at == std::string::npos) throw std::logic_error("script piece " + from);
  s.replace(at, from.size(), to);
}

}  // namespace

std::string PolicyScript(KeySource source, EncoderTerms terms) {
  std::string s = kPolicyScript;
  const std::string expr =
      source == KeySource::kEncoderOutputs ? "torch.cat([f, c], 1)"
      : source == KeySource::kCenteredOutputs
          ? "(torch.cat([f, c], 1) - self.key_mean) * self.key_scale"
          : "torch.cat([overhead.reshape(overhead.shape[0], -1).float() / "
            "255.0, wrist.reshape(wrist.shape[0], -1).float() / 255.0, "
            "state, words], 1)";
  ReplaceOnce(s, "KEY_SOURCE", expr);
  if (terms.edge_orientation) {
    const std::string scaled = "    x = img.permute(0, 3, 1, 2).float() / 255.0\n";
    ReplaceOnce(s, scaled, scaled + "    o = self.orientation(x)\n");
    ReplaceOnce(s,
                "    return torch.cat([kx, ky, 10.0 * (sxx - syy), 20.0 * sxy, "
                "pooled], 1)",
                "    # The edges' orientation where each keypoint map lies, "
                "normalised by\n"
                "    # their energy there: 4 terms per map, each in [-1, 1].\n"
                "    at = torch.bmm(p, o.transpose(1, 2))\n"
                "    turn = at[:, :, 0:4] / (at[:, :, 4:5] + 1e-3)\n"
                "    return torch.cat([kx, ky, 10.0 * (sxx - syy), 20.0 * sxy,\n"
                "                      turn.reshape(turn.shape[0], -1), "
                "pooled], 1)");
    s += kOrientationScript;
  }
  if (terms.tip_pose) {
    ReplaceOnce(s, "torch.cat([f, state, words], 1)",
                "torch.cat([f, state, self.pose(state), words], 1)");
    s += kPoseScript;
  }
  return s;
}

std::string VelocityScript(int layers) {
  std::string s =
      "\ndef denoise(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) "
      "-> Tensor:\n"
      "    b = x.shape[0]\n"
      "    t = tau.view(b, 1) * self.freqs.view(1, -1)\n"
      "    state = cond[\"state\"].unsqueeze(1)\n"
      "    h = torch.cat([(x - state).reshape(b, -1), cond[\"cond\"], "
      "torch.sin(t), torch.cos(t)], 1)\n";
  for (int i = 0; i < layers; ++i) {
    absl::StrAppend(&s, "    h = torch.relu(torch.addmm(self.h", i,
                    "_b, h, self.h", i, "_w))\n");
  }
  absl::StrAppend(
      &s,
      "    return state + torch.addmm(self.out_b, h, self.out_w).view("
      "b, self.action_horizon, self.action_dim)\n"
      "\ndef velocity(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) "
      "-> Tensor:\n"
      "    a = self.denoise(x, tau, cond)\n"
      "    return (x - a) / tau.clamp(min=0.02).view(-1, 1, 1)\n");
  return s;
}

std::vector<std::string> InstructionVocabulary(
    const std::vector<sim::DemoSample>& demos) {
  std::set<std::string> words;
  for (const sim::DemoSample& d : demos) {
    for (absl::string_view w : absl::StrSplit(d.observation.instruction, ' ')) {
      if (!w.empty()) words.insert(std::string(w));
    }
  }
  return {words.begin(), words.end()};
}

namespace {

// Exponential moving average of the parameters, the weights that are saved
// (smoother than the last step's).
class Ema {
 public:
  Ema(const std::vector<at::Tensor>& params, double decay)
      : params_(params), decay_(decay) {
    for (const at::Tensor& p : params) shadow_.push_back(p.detach().clone());
  }
  void Update(int64_t step) {
    torch::NoGradGuard no_grad;
    const double d = std::min(decay_, (1.0 + step) / (10.0 + step));
    for (size_t i = 0; i < params_.size(); ++i) {
      shadow_[i].mul_(d).add_(params_[i].detach(), 1 - d);
    }
  }
  void CopyToParams() {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < params_.size(); ++i) params_[i].copy_(shadow_[i]);
  }
  // Saves `m` with the averaged weights, keeping its training weights.
  void SaveAveraged(torch::jit::Module& m, const std::string& path) {
    torch::NoGradGuard no_grad;
    std::vector<at::Tensor> live;
    for (const at::Tensor& p : params_) live.push_back(p.detach().clone());
    CopyToParams();
    m.save(path);
    for (size_t i = 0; i < params_.size(); ++i) params_[i].copy_(live[i]);
  }

 private:
  std::vector<at::Tensor> params_, shadow_;
  const double decay_;
};

// Cosine decay from the initial rate to 5% of it over `total` steps.
void SetLearningRate(torch::optim::Adam& adam, double base, int64_t step,
                     int64_t total) {
  const double f = 0.05 + 0.95 * 0.5 * (1 + std::cos(M_PI * step / total));
  for (auto& group : adam.param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(base * f);
  }
}

}  // namespace

absl::StatusOr<TrainReport> TrainFlowPolicy(
    const FlowPolicyConfig& config, const std::vector<sim::DemoSample>& demos,
    const TrainOptions& o, const std::string& out_path, std::ostream& log) {
  if (demos.empty()) return absl::InvalidArgumentError("no demonstrations");
  try {
    torch::manual_seed(o.seed);
    at::set_num_threads(std::max(1, o.threads));
    std::vector<std::string> vocab =
        config.vocab.empty() ? InstructionVocabulary(demos) : config.vocab;
    torch::jit::Module m = Build(config, vocab, KeySource::kEncoderOutputs);
    if (!o.init_from.empty()) {
      auto started = StartFrom(o.init_from, config, vocab);
      if (!started.ok()) return started.status();
      m = *std::move(started);
    }
    std::vector<at::Tensor> params;
    for (const at::Tensor& p : m.parameters()) {
      p.set_requires_grad(true);
      params.push_back(p);
    }
    torch::optim::Adam adam(params, torch::optim::AdamOptions(o.learning_rate));
    Ema ema(params, o.ema_decay);
    TrainReport report;
    report.samples = static_cast<int64_t>(demos.size());
    for (const at::Tensor& p : params) report.parameters += p.numel();
    std::vector<size_t> order(demos.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    SplitMix64 shuffle(o.seed + 1);
    const int64_t per_epoch =
        (static_cast<int64_t>(order.size()) + o.batch_size - 1) / o.batch_size;
    int64_t step = 0;
    for (int epoch = 0; epoch < o.epochs; ++epoch) {
      for (size_t i = order.size() - 1; i > 0; --i) {
        std::swap(order[i], order[shuffle.Uniform(i + 1)]);
      }
      double sum = 0;
      int batches = 0;
      for (size_t start = 0; start < order.size(); start += o.batch_size) {
        std::vector<size_t> idx(
            order.begin() + start,
            order.begin() + std::min(order.size(), start + o.batch_size));
        const Batch batch =
            MakeBatch(demos, idx, vocab, config.image_size, config.horizon);
        SetLearningRate(adam, o.learning_rate, step, per_epoch * o.epochs);
        adam.zero_grad();
        at::Tensor loss = Loss(m, batch, o);
        loss.backward();
        adam.step();
        ema.Update(step++);
        sum += loss.item<double>();
        if (++batches % o.log_every == 0) {
          log << absl::StrFormat("epoch %d batch %d/%d loss %.4f\n", epoch + 1,
                                 batches, per_epoch, sum / batches);
        }
      }
      const double mean = sum / std::max(1, batches);
      if (epoch == 0) report.first_epoch_loss = mean;
      report.last_epoch_loss = mean;
      log << absl::StrFormat("epoch %d/%d: loss %.4f over %d samples\n",
                             epoch + 1, o.epochs, mean, demos.size())
          << std::flush;
      if (o.save_every_epoch && epoch + 1 < o.epochs) {
        ema.SaveAveraged(m, out_path);
      }
    }
    for (at::Tensor& p : params) p.set_requires_grad(false);
    ema.CopyToParams();
    m.save(out_path);
    if (!o.inputs_key_out.empty()) {
      SaveWithKeySource(m, config, vocab, KeySource::kEncoderInputs,
                        o.inputs_key_out);
    }
    return report;
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("training failed: ", e.what()));
  }
}

namespace {

// The smallest policy for images of `image_size`, to run one of the
// encoder's fixed (weightless) methods.
torch::jit::Module FixedPartsOnly(int image_size) {
  FlowPolicyConfig c;
  c.image_size = image_size;
  c.conv_channels = 2;
  c.cond_dim = c.head_hidden = 2;
  c.head_layers = 1;
  c.edge_orientation = c.tip_pose = true;
  return Build(c, {"word"}, KeySource::kEncoderOutputs);
}

std::vector<float> ToVector(const at::Tensor& t) {
  const at::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

absl::StatusOr<std::vector<float>> EdgeOrientationMaps(const sim::Image& image) {
  if (image.height != image.width || image.height <= 0 ||
      image.rgb.size() != static_cast<size_t>(image.height) * image.width * 3) {
    return absl::InvalidArgumentError("need a square RGB image");
  }
  torch::jit::Module m = FixedPartsOnly(image.height);
  torch::NoGradGuard no_grad;
  const at::Tensor x =
      torch::from_blob(const_cast<uint8_t*>(image.rgb.data()),
                       {1, image.height, image.width, 3}, torch::kUInt8)
          .permute({0, 3, 1, 2})
          .to(torch::kFloat) / 255.0;
  return ToVector(m.run_method("orientation", x).toTensor());
}

std::vector<float> PoseTerms(const sim::Joints& q) {
  torch::jit::Module m = FixedPartsOnly(8);
  torch::NoGradGuard no_grad;
  std::vector<float> state(q.begin(), q.end());
  return ToVector(m.run_method("pose", torch::tensor(state).view({1, -1}))
                      .toTensor());
}

absl::Status SaveWithInputKeys(const std::string& trained_path,
                               const std::string& out_path) {
  try {
    torch::jit::Module trained = torch::jit::load(trained_path);
    std::vector<std::string> vocab;
    const FlowPolicyConfig c = ConfigOf(trained, vocab);
    SaveWithKeySource(trained, c, vocab, KeySource::kEncoderInputs, out_path);
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("not a demo policy (", trained_path, "): ", e.what()));
  }
}

namespace {

struct Moments {
  at::Tensor mean, sd;
};

// Per-dimension mean and standard deviation of the key sources `m`
// computes for every one of `samples`.
Moments KeySourceMoments(torch::jit::Module& m,
                         const std::vector<sim::DemoSample>& samples,
                         const std::vector<std::string>& vocab,
                         const FlowPolicyConfig& c) {
  torch::NoGradGuard no_grad;
  constexpr size_t kBatch = 256;
  at::Tensor sum, squares;
  for (size_t start = 0; start < samples.size(); start += kBatch) {
    std::vector<size_t> idx;
    for (size_t i = start; i < std::min(samples.size(), start + kBatch); ++i) {
      idx.push_back(i);
    }
    const Batch b = MakeBatch(samples, idx, vocab, c.image_size, c.horizon);
    const at::Tensor h = m.get_method("features")({b.overhead, b.wrist,
                                                   b.state, b.words})
                             .toGenericDict()
                             .at("key_source")
                             .toTensor()
                             .to(torch::kDouble);
    sum = sum.defined() ? sum + h.sum(0) : h.sum(0);
    squares = squares.defined() ? squares + (h * h).sum(0) : (h * h).sum(0);
  }
  const double n = static_cast<double>(samples.size());
  const at::Tensor mean = sum / n;
  const at::Tensor var = (squares / n - mean * mean).clamp_min(0);
  return {mean.to(torch::kFloat), var.sqrt().to(torch::kFloat)};
}

}  // namespace

absl::Status SaveWithCenteredKeys(const std::string& trained_path,
                                  const std::vector<sim::DemoSample>& samples,
                                  bool standardize,
                                  const std::string& out_path) {
  if (samples.empty()) return absl::InvalidArgumentError("no samples");
  try {
    torch::jit::Module trained = torch::jit::load(trained_path);
    if (trained.hasattr("key_mean")) {
      return absl::InvalidArgumentError(
          absl::StrCat(trained_path, " already has centred keys"));
    }
    std::vector<std::string> vocab;
    FlowPolicyConfig c = ConfigOf(trained, vocab);
    const Moments mo = KeySourceMoments(trained, samples, vocab, c);
    c.model_name += standardize ? "+standardized-keys" : "+centered-keys";
    torch::jit::Module m =
        WithKeySource(trained, c, vocab, KeySource::kCenteredOutputs);
    if (m.attr("key_mean").toTensor().numel() != mo.mean.numel()) {
      return absl::InvalidArgumentError(
          absl::StrCat(trained_path, " keys on its encoder's inputs"));
    }
    torch::NoGradGuard no_grad;
    m.attr("key_mean").toTensor().copy_(mo.mean);
    if (standardize) {
      // A floor under the spread, so that nearly constant dimensions are
      // not blown up into noise.
      const double floor = 0.05 * mo.sd.mean().item<double>() + 1e-6;
      m.attr("key_scale").toTensor().copy_(1.0 / mo.sd.clamp_min(floor));
    }
    m.save(out_path);
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("not a demo policy (", trained_path, "): ", e.what()));
  }
}

}  // namespace actioncache::train
