// A ModelBackend for AOTInductor packages (".pt2", torch.export then
// torch._inductor), loaded with torch::inductor::AOTIModelPackageLoader:
// built where the engine is compiled against LibTorch 2.6 or later; other
// builds answer UNIMPLEMENTED. actioncache/export.py's export_aoti_package
// writes such packages.
//
// One package holds two models, "encode" and "velocity", with flat tensor
// lists in and out, and the contract in the package metadata
// (PackageContract below, the same keys in both models):
//   encode(<encode_inputs>) -> <encode_outputs>
//       encode_inputs: the observation tensors in observation_spec order,
//       then "instruction_tokens" and "instruction_mask" for a model with
//       a tokenizer (a package cannot read an instruction string);
//       encode_outputs: "key_source" and the condition tensors;
//   velocity(x, tau, <encode_outputs>) -> v.
// The batch dimension must be dynamic in both. Loading runs WarmUpModel.
#ifndef ACTIONCACHE_ENGINE_AOTI_BACKEND_H_
#define ACTIONCACHE_ENGINE_AOTI_BACKEND_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"
#include "actioncache/engine/model_file.h"
#include "actioncache/engine/prompt_template.h"
#include "actioncache/engine/tokenizer.h"

namespace actioncache::engine {

// The contract as package metadata (all values strings):
//   model_name, action_horizon, action_dim, output_action_dim, num_steps,
//   time_convention, state_in_key ("true"/"false"),
//   observation_spec  "name:dtype:d0xd1x...;name:dtype:d0;..."
//                     (a scalar per row has an empty shape: "name:dtype:"),
//   encode_inputs     comma-separated input names, in order,
//   encode_outputs    comma-separated output names, in order,
//   tokenizer, prompt_length, pad_token_id, add_bos (token models only),
//   action_scale, action_offset (comma-separated floats; optional),
//   prompt_template, prompt_state_input, prompt_state_bins,
//   prompt_state_scale, prompt_state_offset (prompt_template.h; optional).
struct PackageContract {
  ModelInfo info;
  std::vector<std::string> encode_inputs;
  std::vector<std::string> encode_outputs;
  std::string tokenizer;  // file beside the package; empty: none
  TokenizerOptions tokenizer_options;
  PromptTemplate prompt;
};

absl::StatusOr<PackageContract> ParsePackageContract(
    const std::map<std::string, std::string>& metadata);

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadAotiModel(
    const ModelFileOptions& options);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_AOTI_BACKEND_H_
