// Starting a policy from a saved one's weights, its head maybe widened.
#include "warm_start.h"

#include <torch/script.h>
#include <torch/torch.h>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "policy_model.h"

namespace actioncache::train {
namespace {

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

// Whether a policy saved with `s` can start one of `c`: all the same but
// for a head that may be wider in `c`.
bool Compatible(const FlowPolicyConfig& s, const FlowPolicyConfig& c) {
  return s.horizon == c.horizon && s.image_size == c.image_size &&
         s.conv_channels == c.conv_channels && s.cond_dim == c.cond_dim &&
         s.head_hidden <= c.head_hidden && s.head_layers == c.head_layers &&
         s.edge_orientation == c.edge_orientation && s.tip_pose == c.tip_pose;
}

}  // namespace

absl::StatusOr<torch::jit::Module> StartFrom(const std::string& path,
                                             const FlowPolicyConfig& c,
                                             std::vector<std::string>& vocab) {
  torch::jit::Module saved = torch::jit::load(path);
  const FlowPolicyConfig s = ConfigOf(saved, vocab);
  if (!Compatible(s, c)) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, " was built with another configuration"));
  }
  ASSIGN_OR_RETURN(torch::jit::Module m,
                   BuildPolicy(c, vocab, KeySource::kEncoderOutputs));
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

}  // namespace actioncache::train
