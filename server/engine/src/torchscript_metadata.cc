// The model contract's metadata, read from a TorchScript module.
#include "torchscript_metadata.h"

#include <torch/script.h>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/flow_sampler.h"
#include "actioncache/engine/weights_digest.h"

namespace actioncache::engine {

absl::StatusOr<ModelInfo> ReadInfo(const torch::jit::Module& m) {
  ModelInfo info;
  info.model_name = m.attr("model_name").toStringRef();
  info.action_horizon = static_cast<int>(m.attr("action_horizon").toInt());
  info.action_dim = static_cast<int>(m.attr("action_dim").toInt());
  info.num_steps = static_cast<int>(m.attr("num_steps").toInt());
  ASSIGN_OR_RETURN(info.time_convention,
                   ParseTimeConvention(m.attr("time_convention").toStringRef()));
  for (const c10::IValue& item : m.attr("observation_spec").toListRef()) {
    const auto& tuple = item.toTupleRef().elements();
    if (tuple.size() != 3) {
      return absl::InvalidArgumentError(
          "observation_spec entries must be (name, dtype, shape)");
    }
    TensorSpec spec;
    spec.name = tuple[0].toStringRef();
    ASSIGN_OR_RETURN(spec.dtype, ParseDType(tuple[1].toStringRef()));
    for (const c10::IValue& dim : tuple[2].toListRef()) {
      spec.shape.push_back(dim.toInt());
    }
    info.observation_spec.push_back(std::move(spec));
  }
  if (info.action_horizon < 1 || info.action_dim < 1 || info.num_steps < 1) {
    return absl::InvalidArgumentError(
        "action_horizon, action_dim and num_steps must be >= 1");
  }
  if (m.hasattr("output_action_dim")) {
    info.output_action_dim =
        static_cast<int>(m.attr("output_action_dim").toInt());
    if (info.output_action_dim < 1 || info.output_action_dim > info.action_dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          "output_action_dim must be in [1, action_dim = ", info.action_dim,
          "]"));
    }
  }
  if (m.hasattr("state_in_key")) {
    info.state_in_key = m.attr("state_in_key").toBool();
  }
  for (auto [name, values] : {std::pair{"action_scale", &info.action_scale},
                              std::pair{"action_offset", &info.action_offset}}) {
    if (!m.hasattr(name)) continue;
    for (const c10::IValue& v : m.attr(name).toListRef()) {
      values->push_back(static_cast<float>(v.toDouble()));
    }
  }
  RETURN_IF_ERROR(ValidateActionMap(info));
  for (const char* method : {"encode", "velocity"}) {
    if (!m.find_method(method)) {
      return absl::InvalidArgumentError(
          absl::StrCat("model has no method '", method, "'"));
    }
  }
  return info;
}

std::string DigestWeights(const torch::jit::Module& m) {
  WeightsDigest d;
  auto add = [&](const std::string& name, const at::Tensor& t) {
    const at::Tensor host = t.detach().to(at::kCPU).contiguous();
    const std::vector<int64_t> shape(host.sizes().begin(), host.sizes().end());
    d.Add(name, c10::toString(host.scalar_type()), shape,
          absl::string_view(static_cast<const char*>(host.data_ptr()),
                            host.nbytes()));
  };
  for (const auto& p : m.named_parameters(/*recurse=*/true)) add(p.name, p.value);
  for (const auto& b : m.named_buffers(/*recurse=*/true)) {
    add("buffer:" + b.name, b.value);
  }
  return d.Finish();
}

absl::StatusOr<PromptTemplate> ReadPromptTemplate(const torch::jit::Module& m,
                                                  const ModelInfo& info) {
  PromptTemplate t;
  if (m.hasattr("prompt_template")) {
    t.text = m.attr("prompt_template").toStringRef();
  }
  if (m.hasattr("prompt_state_input")) {
    t.state_input = m.attr("prompt_state_input").toStringRef();
  }
  if (m.hasattr("prompt_state_bins")) {
    t.state_bins = static_cast<int>(m.attr("prompt_state_bins").toInt());
  }
  for (auto [name, values] :
       {std::pair{"prompt_state_scale", &t.state_scale},
        std::pair{"prompt_state_offset", &t.state_offset}}) {
    if (!m.hasattr(name)) continue;
    for (const c10::IValue& v : m.attr(name).toListRef()) {
      values->push_back(static_cast<float>(v.toDouble()));
    }
  }
  RETURN_IF_ERROR(ValidatePromptTemplate(t, info));
  return t;
}

absl::StatusOr<std::unique_ptr<Tokenizer>> LoadModelTokenizer(
    const torch::jit::Module& m, const std::string& model_path) {
  if (!m.hasattr("tokenizer")) return std::unique_ptr<Tokenizer>();
  if (!m.hasattr("prompt_length")) {
    return absl::InvalidArgumentError(
        "a model with a tokenizer must set prompt_length");
  }
  TokenizerOptions o;
  o.prompt_length = static_cast<int>(m.attr("prompt_length").toInt());
  if (m.hasattr("pad_token_id")) {
    o.pad_id = static_cast<int>(m.attr("pad_token_id").toInt());
  }
  if (m.hasattr("add_bos")) o.add_bos = m.attr("add_bos").toBool();
  const std::string name = m.attr("tokenizer").toStringRef();
  const size_t slash = model_path.rfind('/');
  const std::string dir =
      slash == std::string::npos ? "." : model_path.substr(0, slash);
  return LoadSentencePieceTokenizer(
      name.empty() || name[0] == '/' ? name : dir + "/" + name, o);
}

}  // namespace actioncache::engine
