// Loading a model file behind the ModelBackend interface, by its type:
//
//   "*.pt2"    an AOTInductor package (aoti_backend.h) holding the models
//              "encode" and "velocity"; served where the engine was built
//              against LibTorch 2.6 or later, UNIMPLEMENTED otherwise;
//   otherwise  a TorchScript file (torchscript_backend.h).
//
//   ASSIGN_OR_RETURN(auto model, LoadModelFile({"policy.pt2", "cuda:0"}));
#ifndef ACTIONCACHE_ENGINE_MODEL_FILE_H_
#define ACTIONCACHE_ENGINE_MODEL_FILE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"

namespace actioncache::engine {

struct ModelFileOptions {
  std::string path;
  // "cpu" or "cuda:N".
  std::string device = "cpu";
  // LibTorch intra-op threads (process-wide); 0 leaves LibTorch's setting.
  int threads = 0;
  // Threads of the OpenBLAS that LibTorch runs its GEMMs on, where it does
  // (process-wide; ignored with another BLAS). LibTorch's count does not
  // reach it, and its workers spin between calls: on cores shared with
  // other busy processes, 1 keeps them free. 0 leaves OpenBLAS's own (one
  // per core), the faster choice on cores of its own.
  int blas_threads = 0;
  // TorchScript only, process-wide: LibTorch's profiling graph executor
  // (its default) re-optimises a method over its first calls and ran this
  // project's reference VLA slowly for up to 6 encode calls (70 ms against
  // 4 ms); the legacy executor settled by the third at the same steady
  // speed. false selects the legacy one.
  bool jit_profiling = false;
};

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadModelFile(
    const ModelFileOptions& options);

// Whether this build serves AOTInductor packages (LibTorch >= 2.6).
bool AotiPackagesSupported();

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_MODEL_FILE_H_
