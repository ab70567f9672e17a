// A ModelBackend for TorchScript files meeting the model contract
// (DESIGN section 3), whether saved by Python's torch.jit.save or built
// in C++. The file must provide:
//
//   encode(obs: Dict[str, Tensor], instruction: str) -> Dict[str, Tensor]
//       with "key_source" [B, D] among the outputs, all batched on dim 0;
//   velocity(x: Tensor[B, H, A], tau: Tensor[B],
//            cond: Dict[str, Tensor]) -> Tensor[B, H, A];
//   attributes model_name: str, action_horizon: int, action_dim: int,
//       num_steps: int, time_convention: str ("noise_at_0"/"noise_at_1"),
//       observation_spec: List[Tuple[str, str, List[int]]]
//       (name, dtype name such as "float32" or "uint8", shape without B);
//   optionally output_action_dim: int (the robot's width when A is
//       padded), state_in_key: bool, and the tokenizer attributes
//       (tokenizer.h).
//
// Loading runs WarmUpModel (model.h): each method twice on zero inputs,
// which measures D and checks the output shapes and the KV convention, so
// a broken model fails at start-up rather than on a robot's first call.
// LibTorch exceptions never leave the backend: every failure is an
// absl::Status. Most callers use LoadModelFile (model_file.h).
#ifndef ACTIONCACHE_ENGINE_TORCHSCRIPT_BACKEND_H_
#define ACTIONCACHE_ENGINE_TORCHSCRIPT_BACKEND_H_

#include <memory>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"
#include "actioncache/engine/model_file.h"

namespace actioncache::engine {

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadTorchScriptModel(
    const ModelFileOptions& options);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_TORCHSCRIPT_BACKEND_H_
