// Training the demo policy: flow matching with Adam, a cosine learning
// rate and an exponential moving average of the weights saved.
#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/sim/so101.h"
#include "actioncache/train/flow_policy.h"
#include "demo_batch.h"
#include "policy_model.h"
#include "warm_start.h"

namespace actioncache::train {
namespace {

constexpr int kJoints = sim::kNumJoints;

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

// One batch of demonstrations: features()' inputs and the chunks.
struct Batch {
  std::vector<c10::IValue> inputs;
  at::Tensor actions;
};

// features() of `inputs`, each row repeated `k` times.
c10::Dict<std::string, at::Tensor> RepeatedFeatures(
    torch::jit::Module& m, const std::vector<c10::IValue>& inputs, int k) {
  c10::Dict<std::string, at::Tensor> cond;
  for (const auto& kv : m.get_method("features")(inputs).toGenericDict()) {
    cond.insert(kv.key().toStringRef(),
                kv.value().toTensor().repeat_interleave(k, 0));
  }
  return cond;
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
  const auto cond = RepeatedFeatures(m, batch.inputs, k);
  const at::Tensor a_hat = m.get_method("denoise")({x, tau, cond}).toTensor();
  return torch::mse_loss(a_hat, a);
}

// Exponential moving average of the parameters, the weights that are saved
// (smoother than the last step's).
// Thread-safety: not thread-safe; one training loop owns it.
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

// The policy training starts from: fresh, or TrainOptions::init_from's
// weights (and vocabulary, into `vocab`).
absl::StatusOr<torch::jit::Module> InitialPolicy(
    const FlowPolicyConfig& c, const TrainOptions& o,
    std::vector<std::string>& vocab) {
  ASSIGN_OR_RETURN(torch::jit::Module m,
                   BuildPolicy(c, vocab, KeySource::kEncoderOutputs));
  if (o.init_from.empty()) return m;
  return StartFrom(o.init_from, c, vocab);
}

std::vector<at::Tensor> TrainableParameters(torch::jit::Module& m) {
  std::vector<at::Tensor> params;
  for (const at::Tensor& p : m.parameters()) {
    p.set_requires_grad(true);
    params.push_back(p);
  }
  return params;
}

// One training run over the demonstrations: the policy, its optimiser and
// weight average, and the shuffled sample order.
// Thread-safety: not thread-safe; TrainFlowPolicy runs it on its thread.
class TrainingRun {
 public:
  TrainingRun(torch::jit::Module m, const FlowPolicyConfig& c,
              std::vector<std::string> vocab,
              const std::vector<sim::DemoSample>& demos, const TrainOptions& o,
              std::ostream& log)
      : m_(std::move(m)), c_(c), vocab_(std::move(vocab)), demos_(demos),
        o_(o), log_(log), params_(TrainableParameters(m_)),
        adam_(params_, torch::optim::AdamOptions(o.learning_rate)),
        ema_(params_, o.ema_decay), order_(demos.size()), shuffle_(o.seed + 1),
        per_epoch_((static_cast<int64_t>(demos.size()) + o.batch_size - 1) /
                   o.batch_size) {
    for (size_t i = 0; i < order_.size(); ++i) order_[i] = i;
  }

  int64_t parameters() const {
    int64_t n = 0;
    for (const at::Tensor& p : params_) n += p.numel();
    return n;
  }

  // One pass over the shuffled samples; the mean batch loss.
  double Epoch(int epoch) {
    for (size_t i = order_.size() - 1; i > 0; --i) {
      std::swap(order_[i], order_[shuffle_.Uniform(i + 1)]);
    }
    double sum = 0;
    int batches = 0;
    for (size_t start = 0; start < order_.size(); start += o_.batch_size) {
      sum += Step(start);
      if (++batches % o_.log_every == 0) {
        log_ << absl::StrFormat("epoch %d batch %d/%d loss %.4f\n", epoch + 1,
                                batches, per_epoch_, sum / batches);
      }
    }
    return sum / std::max(1, batches);
  }

  void SaveAveraged(const std::string& path) { ema_.SaveAveraged(m_, path); }

  // The averaged weights, no longer trained, saved to `path`; and with keys
  // from the encoder's inputs to `inputs_key_out` unless it is empty.
  absl::Status Finish(const std::string& path,
                      const std::string& inputs_key_out) {
    for (at::Tensor& p : params_) p.set_requires_grad(false);
    ema_.CopyToParams();
    m_.save(path);
    if (inputs_key_out.empty()) return absl::OkStatus();
    ASSIGN_OR_RETURN(torch::jit::Module inputs,
                     WithKeySource(m_, c_, vocab_, KeySource::kEncoderInputs));
    inputs.save(inputs_key_out);
    return absl::OkStatus();
  }

 private:
  // One optimiser step on the batch of order_[start ...]; its loss.
  double Step(size_t start) {
    const std::vector<size_t> idx(
        order_.begin() + start,
        order_.begin() + std::min(order_.size(), start + o_.batch_size));
    const Batch batch{FeatureInputs(demos_, idx, vocab_, c_.image_size),
                      Chunks(demos_, idx, c_.horizon)};
    SetLearningRate(adam_, o_.learning_rate, step_, per_epoch_ * o_.epochs);
    adam_.zero_grad();
    at::Tensor loss = Loss(m_, batch, o_);
    loss.backward();
    adam_.step();
    ema_.Update(step_++);
    return loss.item<double>();
  }

  torch::jit::Module m_;
  const FlowPolicyConfig& c_;
  const std::vector<std::string> vocab_;
  const std::vector<sim::DemoSample>& demos_;
  const TrainOptions& o_;
  std::ostream& log_;
  std::vector<at::Tensor> params_;
  torch::optim::Adam adam_;
  Ema ema_;
  std::vector<size_t> order_;
  SplitMix64 shuffle_;
  const int64_t per_epoch_;
  int64_t step_ = 0;
};

absl::StatusOr<TrainReport> Train(const FlowPolicyConfig& config,
                                  const std::vector<sim::DemoSample>& demos,
                                  const TrainOptions& o,
                                  const std::string& out_path,
                                  std::ostream& log) {
  torch::manual_seed(o.seed);
  at::set_num_threads(std::max(1, o.threads));
  std::vector<std::string> vocab =
      config.vocab.empty() ? InstructionVocabulary(demos) : config.vocab;
  ASSIGN_OR_RETURN(torch::jit::Module m, InitialPolicy(config, o, vocab));
  TrainingRun run(std::move(m), config, vocab, demos, o, log);
  TrainReport report;
  report.samples = static_cast<int64_t>(demos.size());
  report.parameters = run.parameters();
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    const double mean = run.Epoch(epoch);
    if (epoch == 0) report.first_epoch_loss = mean;
    report.last_epoch_loss = mean;
    log << absl::StrFormat("epoch %d/%d: loss %.4f over %d samples\n",
                           epoch + 1, o.epochs, mean, demos.size())
        << std::flush;
    if (o.save_every_epoch && epoch + 1 < o.epochs) run.SaveAveraged(out_path);
  }
  RETURN_IF_ERROR(run.Finish(out_path, o.inputs_key_out));
  return report;
}

}  // namespace

absl::StatusOr<TrainReport> TrainFlowPolicy(
    const FlowPolicyConfig& config, const std::vector<sim::DemoSample>& demos,
    const TrainOptions& o, const std::string& out_path, std::ostream& log) {
  if (demos.empty()) return absl::InvalidArgumentError("no demonstrations");
  try {
    return Train(config, demos, o, out_path, log);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("training failed: ", e.what()));
  }
}

}  // namespace actioncache::train
