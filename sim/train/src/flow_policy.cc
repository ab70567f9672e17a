// Building, training and saving the demo policy. The only trainer file
// that includes LibTorch.
#include "actioncache/train/flow_policy.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/splitmix64.h"
#include "policy_script.h"

namespace actioncache::train {
namespace {

constexpr int kJoints = sim::kNumJoints;
constexpr int kFreqs = 8;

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

torch::jit::Module Build(const FlowPolicyConfig& c,
                         const std::vector<std::string>& vocab) {
  torch::jit::Module m("DemoFlowPolicy");
  AddMetadata(m, c, vocab);
  const int ch = c.conv_channels;
  for (const char* cam : {"o", "w"}) {
    AddConv(m, absl::StrCat(cam, "1"), 3, ch / 2);
    AddConv(m, absl::StrCat(cam, "2"), ch / 2, ch);
    AddConv(m, absl::StrCat(cam, "3"), ch, ch);
  }
  const int64_t side = (c.image_size + 7) / 8;
  const int64_t feat = 2 * ch * side * side;
  AddLinear(m, "e1", feat + kJoints + static_cast<int64_t>(vocab.size()),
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
  m.define(std::string(kPolicyScript) + VelocityScript(c.head_layers));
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

// Flow-matching loss of one batch (noise at tau = 1).
at::Tensor Loss(torch::jit::Module& m, const Batch& batch) {
  const int64_t b = batch.actions.size(0);
  const at::Tensor tau = torch::rand({b});
  const at::Tensor eps = torch::randn_like(batch.actions);
  const at::Tensor t = tau.view({b, 1, 1});
  const at::Tensor x = t * eps + (1 - t) * batch.actions;
  c10::IValue cond = m.get_method("features")(
      {batch.overhead, batch.wrist, batch.state, batch.words});
  const at::Tensor v =
      m.get_method("velocity")({x, tau, cond}).toTensor();
  return torch::mse_loss(v, eps - batch.actions);
}

}  // namespace

std::string VelocityScript(int layers) {
  std::string s =
      "\ndef velocity(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) "
      "-> Tensor:\n"
      "    b = x.shape[0]\n"
      "    t = tau.view(b, 1) * self.freqs.view(1, -1)\n"
      "    h = torch.cat([x.reshape(b, -1), cond[\"cond\"], torch.sin(t), "
      "torch.cos(t)], 1)\n";
  for (int i = 0; i < layers; ++i) {
    absl::StrAppend(&s, "    h = torch.relu(torch.addmm(self.h", i,
                    "_b, h, self.h", i, "_w))\n");
  }
  absl::StrAppend(&s,
                  "    return torch.addmm(self.out_b, h, self.out_w).view("
                  "b, self.action_horizon, self.action_dim)\n");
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

absl::StatusOr<TrainReport> TrainFlowPolicy(
    const FlowPolicyConfig& config, const std::vector<sim::DemoSample>& demos,
    const TrainOptions& o, const std::string& out_path, std::ostream& log) {
  if (demos.empty()) return absl::InvalidArgumentError("no demonstrations");
  try {
    torch::manual_seed(o.seed);
    at::set_num_threads(std::max(1, o.threads));
    const std::vector<std::string> vocab =
        config.vocab.empty() ? InstructionVocabulary(demos) : config.vocab;
    torch::jit::Module m = Build(config, vocab);
    std::vector<at::Tensor> params;
    for (const at::Tensor& p : m.parameters()) {
      p.set_requires_grad(true);
      params.push_back(p);
    }
    torch::optim::Adam adam(params, torch::optim::AdamOptions(o.learning_rate));
    TrainReport report;
    report.samples = static_cast<int64_t>(demos.size());
    for (const at::Tensor& p : params) report.parameters += p.numel();
    std::vector<size_t> order(demos.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    SplitMix64 shuffle(o.seed + 1);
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
        adam.zero_grad();
        at::Tensor loss = Loss(m, batch);
        loss.backward();
        adam.step();
        sum += loss.item<double>();
        if (++batches % o.log_every == 0) {
          log << absl::StrFormat("epoch %d batch %d loss %.4f\n", epoch + 1,
                                 batches, sum / batches);
        }
      }
      const double mean = sum / std::max(1, batches);
      if (epoch == 0) report.first_epoch_loss = mean;
      report.last_epoch_loss = mean;
      log << absl::StrFormat("epoch %d/%d: loss %.4f over %d samples\n",
                             epoch + 1, o.epochs, mean, demos.size());
    }
    for (at::Tensor& p : params) p.set_requires_grad(false);
    m.save(out_path);
    return report;
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("training failed: ", e.what()));
  }
}

}  // namespace actioncache::train
