#include "actioncache/engine/prompt_template.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"

namespace actioncache::engine {
namespace {

constexpr absl::string_view kInstruction = "{instruction}";
constexpr absl::string_view kState = "{state}";

size_t Count(absl::string_view text, absl::string_view what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != absl::string_view::npos;
       at = text.find(what, at + what.size())) {
    ++n;
  }
  return n;
}

std::string StateBins(const PromptTemplate& t, const HostTensor& state) {
  const size_t n = state.data.size() / 4;
  std::vector<int> bins(n);
  for (size_t i = 0; i < n; ++i) {
    float x;
    std::memcpy(&x, state.data.data() + 4 * i, 4);
    double v = t.state_scale.empty()
                   ? x
                   : double(t.state_offset[i]) + double(t.state_scale[i]) * x;
    v = std::clamp(v, -1.0, 1.0);
    const int b = static_cast<int>(std::floor((v + 1.0) / 2.0 * t.state_bins));
    bins[i] = std::clamp(b, 0, t.state_bins - 1);
  }
  return absl::StrJoin(bins, " ");
}

}  // namespace

absl::Status ValidatePromptTemplate(const PromptTemplate& t,
                                    const ModelInfo& info) {
  if (Count(t.text, kInstruction) != 1) {
    return absl::InvalidArgumentError(
        "prompt_template must contain {instruction} exactly once");
  }
  const size_t states = Count(t.text, kState);
  if (states == 0 && t.state_input.empty()) return absl::OkStatus();
  if (states != 1 || t.state_input.empty()) {
    return absl::InvalidArgumentError(
        "a prompt_template's {state} (once) and prompt_state_input come "
        "together");
  }
  auto spec = std::find_if(
      info.observation_spec.begin(), info.observation_spec.end(),
      [&](const TensorSpec& s) { return s.name == t.state_input; });
  if (spec == info.observation_spec.end() || spec->dtype != DType::kFloat32 ||
      spec->shape.size() != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "prompt_state_input '", t.state_input,
        "' must be a float32 [n] observation input"));
  }
  const size_t n = spec->shape[0];
  if (t.state_bins < 2 ||
      t.state_scale.size() != t.state_offset.size() ||
      (!t.state_scale.empty() && t.state_scale.size() != n)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "prompt_state_bins must be >= 2 and prompt_state_scale/offset hold ",
        n, " values each, or none"));
  }
  return absl::OkStatus();
}

std::string FormatPrompt(const PromptTemplate& t, const Observation& obs) {
  if (t.text == kInstruction) return obs.instruction;
  std::vector<std::pair<absl::string_view, std::string>> subs = {
      {kInstruction, obs.instruction}};
  if (!t.state_input.empty()) {
    subs.emplace_back(kState, StateBins(t, obs.tensors.at(t.state_input)));
  }
  return absl::StrReplaceAll(t.text, subs);
}

}  // namespace actioncache::engine
