// The TorchScript backend's metadata (internal): the model contract's
// attributes, the weights digest and the tokenizer a model asks for. Part
// of the backend, so it may include LibTorch in its .cc.
#ifndef ACTIONCACHE_ENGINE_SRC_TORCHSCRIPT_METADATA_H_
#define ACTIONCACHE_ENGINE_SRC_TORCHSCRIPT_METADATA_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"
#include "actioncache/engine/prompt_template.h"
#include "actioncache/engine/tokenizer.h"

namespace torch::jit {
struct Module;
}  // namespace torch::jit

namespace actioncache::engine {

// Reads the contract's metadata attributes (model_name ... observation_spec)
// and checks that encode and velocity exist.
absl::StatusOr<ModelInfo> ReadInfo(const torch::jit::Module& m);
// WeightsDigest of every parameter and buffer, in the module's named order.
std::string DigestWeights(const torch::jit::Module& m);
// The tokenizer named by the optional `tokenizer`, `prompt_length`,
// `pad_token_id` and `add_bos` attributes (tokenizer.h), its file beside
// `model_path`; null for a model without a `tokenizer` attribute.
// The attributes prompt_template, prompt_state_input, prompt_state_bins,
// prompt_state_scale and prompt_state_offset (prompt_template.h),
// validated against `info`; the default template where there are none.
absl::StatusOr<PromptTemplate> ReadPromptTemplate(const torch::jit::Module& m,
                                                  const ModelInfo& info);

absl::StatusOr<std::unique_ptr<Tokenizer>> LoadModelTokenizer(
    const torch::jit::Module& m, const std::string& model_path);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_SRC_TORCHSCRIPT_METADATA_H_
