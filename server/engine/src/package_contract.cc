// ParsePackageContract: an AOTInductor package's metadata as the contract
// (no LibTorch: built and tested everywhere).
#include <algorithm>
#include <optional>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/aoti_backend.h"

namespace actioncache::engine {
namespace {

using Metadata = std::map<std::string, std::string>;

absl::StatusOr<std::string> Get(const Metadata& m, const std::string& key) {
  auto it = m.find(key);
  if (it == m.end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("package metadata has no '", key, "'"));
  }
  return it->second;
}

absl::StatusOr<int> GetInt(const Metadata& m, const std::string& key,
                           std::optional<int> fallback = std::nullopt) {
  if (fallback && !m.count(key)) return *fallback;
  ASSIGN_OR_RETURN(std::string text, Get(m, key));
  int v = 0;
  if (!absl::SimpleAtoi(text, &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("package metadata '", key, "' is not an integer"));
  }
  return v;
}

bool GetBool(const Metadata& m, const std::string& key, bool fallback) {
  auto it = m.find(key);
  return it == m.end() ? fallback : it->second == "true";
}

absl::StatusOr<std::vector<TensorSpec>> ParseSpec(absl::string_view text) {
  std::vector<TensorSpec> specs;
  for (absl::string_view entry : absl::StrSplit(text, ';', absl::SkipEmpty())) {
    std::vector<absl::string_view> f = absl::StrSplit(entry, ':');
    if (f.size() != 3 || f[0].empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "observation_spec entry '", entry, "' is not name:dtype:shape"));
    }
    TensorSpec spec;
    spec.name = std::string(f[0]);
    ASSIGN_OR_RETURN(spec.dtype, ParseDType(f[1]));
    for (absl::string_view dim : absl::StrSplit(f[2], 'x', absl::SkipEmpty())) {
      int64_t d = 0;
      if (!absl::SimpleAtoi(dim, &d) || d < 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("bad dimension in '", entry, "'"));
      }
      spec.shape.push_back(d);
    }
    specs.push_back(std::move(spec));
  }
  return specs;
}

// Comma-separated floats at `key`, if present.
absl::Status GetFloats(const Metadata& m, const std::string& key,
                       std::vector<float>* values) {
  auto it = m.find(key);
  if (it == m.end()) return absl::OkStatus();
  for (absl::string_view v : absl::StrSplit(it->second, ',', absl::SkipEmpty())) {
    float f = 0;
    if (!absl::SimpleAtof(v, &f)) {
      return absl::InvalidArgumentError(
          absl::StrCat("package metadata '", key, "' is not a float list"));
    }
    values->push_back(f);
  }
  return absl::OkStatus();
}

absl::StatusOr<PromptTemplate> GetPrompt(const Metadata& m,
                                         const ModelInfo& info) {
  PromptTemplate t;
  if (auto it = m.find("prompt_template"); it != m.end()) t.text = it->second;
  if (auto it = m.find("prompt_state_input"); it != m.end()) {
    t.state_input = it->second;
  }
  ASSIGN_OR_RETURN(t.state_bins, GetInt(m, "prompt_state_bins", 256));
  RETURN_IF_ERROR(GetFloats(m, "prompt_state_scale", &t.state_scale));
  RETURN_IF_ERROR(GetFloats(m, "prompt_state_offset", &t.state_offset));
  RETURN_IF_ERROR(ValidatePromptTemplate(t, info));
  return t;
}

std::vector<std::string> Names(absl::string_view text) {
  return absl::StrSplit(text, ',', absl::SkipEmpty());
}

}  // namespace

absl::StatusOr<PackageContract> ParsePackageContract(const Metadata& m) {
  PackageContract c;
  ModelInfo& info = c.info;
  ASSIGN_OR_RETURN(info.model_name, Get(m, "model_name"));
  ASSIGN_OR_RETURN(info.action_horizon, GetInt(m, "action_horizon"));
  ASSIGN_OR_RETURN(info.action_dim, GetInt(m, "action_dim"));
  ASSIGN_OR_RETURN(info.output_action_dim,
                   GetInt(m, "output_action_dim", info.action_dim));
  ASSIGN_OR_RETURN(info.num_steps, GetInt(m, "num_steps"));
  ASSIGN_OR_RETURN(std::string convention, Get(m, "time_convention"));
  ASSIGN_OR_RETURN(info.time_convention, ParseTimeConvention(convention));
  ASSIGN_OR_RETURN(std::string spec, Get(m, "observation_spec"));
  ASSIGN_OR_RETURN(info.observation_spec, ParseSpec(spec));
  if (m.count("state_in_key")) info.state_in_key = GetBool(m, "state_in_key", false);
  if (info.action_horizon < 1 || info.action_dim < 1 || info.num_steps < 1 ||
      info.output_action_dim < 1 || info.output_action_dim > info.action_dim) {
    return absl::InvalidArgumentError(
        "action_horizon, action_dim, num_steps >= 1 and output_action_dim in "
        "[1, action_dim] required");
  }
  RETURN_IF_ERROR(GetFloats(m, "action_scale", &info.action_scale));
  RETURN_IF_ERROR(GetFloats(m, "action_offset", &info.action_offset));
  RETURN_IF_ERROR(ValidateActionMap(info));
  ASSIGN_OR_RETURN(std::string inputs, Get(m, "encode_inputs"));
  ASSIGN_OR_RETURN(std::string outputs, Get(m, "encode_outputs"));
  c.encode_inputs = Names(inputs);
  c.encode_outputs = Names(outputs);
  if (std::find(c.encode_outputs.begin(), c.encode_outputs.end(),
                "key_source") == c.encode_outputs.end()) {
    return absl::InvalidArgumentError("encode_outputs must name key_source");
  }
  if (auto it = m.find("tokenizer"); it != m.end() && !it->second.empty()) {
    c.tokenizer = it->second;
    ASSIGN_OR_RETURN(c.tokenizer_options.prompt_length,
                     GetInt(m, "prompt_length"));
    ASSIGN_OR_RETURN(c.tokenizer_options.pad_id, GetInt(m, "pad_token_id", 0));
    c.tokenizer_options.add_bos = GetBool(m, "add_bos", true);
    info.prompt_length = c.tokenizer_options.prompt_length;
    ASSIGN_OR_RETURN(c.prompt, GetPrompt(m, info));
  }
  for (const std::string& name : c.encode_inputs) {
    const bool token = name == "instruction_tokens" || name == "instruction_mask";
    const bool observed =
        std::any_of(info.observation_spec.begin(), info.observation_spec.end(),
                    [&](const TensorSpec& s) { return s.name == name; });
    if ((token && c.tokenizer.empty()) || (!token && !observed)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "encode input '", name, "' is neither in observation_spec nor a "
          "token input of a model with a tokenizer"));
    }
  }
  return c;
}

}  // namespace actioncache::engine
