// Re-keying a trained demo policy: the same weights with the key made
// from the encoder's inputs, or from its outputs centred (and scaled).
#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/train/flow_policy.h"
#include "demo_batch.h"
#include "policy_model.h"

namespace actioncache::train {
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
    const at::Tensor h =
        m.get_method("features")(FeatureInputs(samples, idx, vocab, c.image_size))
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

absl::Status InputKeys(const std::string& trained_path,
                       const std::string& out_path) {
  torch::jit::Module trained = torch::jit::load(trained_path);
  std::vector<std::string> vocab;
  const FlowPolicyConfig c = ConfigOf(trained, vocab);
  ASSIGN_OR_RETURN(torch::jit::Module m,
                   WithKeySource(trained, c, vocab, KeySource::kEncoderInputs));
  m.save(out_path);
  return absl::OkStatus();
}

// `m`'s key_mean set to `mo`'s mean, and with `standardize` its key_scale
// to the inverse spread.
void SetKeyMoments(torch::jit::Module& m, const Moments& mo, bool standardize) {
  torch::NoGradGuard no_grad;
  m.attr("key_mean").toTensor().copy_(mo.mean);
  if (standardize) {
    // A floor under the spread, so that nearly constant dimensions are
    // not blown up into noise.
    const double floor = 0.05 * mo.sd.mean().item<double>() + 1e-6;
    m.attr("key_scale").toTensor().copy_(1.0 / mo.sd.clamp_min(floor));
  }
}

absl::Status CenteredKeys(const std::string& trained_path,
                          const std::vector<sim::DemoSample>& samples,
                          bool standardize, const std::string& out_path) {
  torch::jit::Module trained = torch::jit::load(trained_path);
  if (trained.hasattr("key_mean")) {
    return absl::InvalidArgumentError(
        absl::StrCat(trained_path, " already has centred keys"));
  }
  std::vector<std::string> vocab;
  FlowPolicyConfig c = ConfigOf(trained, vocab);
  const Moments mo = KeySourceMoments(trained, samples, vocab, c);
  c.model_name += standardize ? "+standardized-keys" : "+centered-keys";
  ASSIGN_OR_RETURN(torch::jit::Module m,
                   WithKeySource(trained, c, vocab, KeySource::kCenteredOutputs));
  if (m.attr("key_mean").toTensor().numel() != mo.mean.numel()) {
    return absl::InvalidArgumentError(
        absl::StrCat(trained_path, " keys on its encoder's inputs"));
  }
  SetKeyMoments(m, mo, standardize);
  m.save(out_path);
  return absl::OkStatus();
}

absl::Status NotADemoPolicy(const std::string& path, const std::exception& e) {
  return absl::InvalidArgumentError(
      absl::StrCat("not a demo policy (", path, "): ", e.what()));
}

}  // namespace

absl::Status SaveWithInputKeys(const std::string& trained_path,
                               const std::string& out_path) {
  try {
    return InputKeys(trained_path, out_path);
  } catch (const std::exception& e) {
    return NotADemoPolicy(trained_path, e);
  }
}

absl::Status SaveWithCenteredKeys(const std::string& trained_path,
                                  const std::vector<sim::DemoSample>& samples,
                                  bool standardize,
                                  const std::string& out_path) {
  if (samples.empty()) return absl::InvalidArgumentError("no samples");
  try {
    return CenteredKeys(trained_path, samples, standardize, out_path);
  } catch (const std::exception& e) {
    return NotADemoPolicy(trained_path, e);
  }
}

}  // namespace actioncache::train
