// LoadAotiModel where the engine is built against LibTorch older than 2.6,
// which has no AOTInductor package loader.
#include "actioncache/engine/aoti_backend.h"

#include "absl/strings/str_cat.h"

namespace actioncache::engine {

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadAotiModel(
    const ModelFileOptions& options) {
  return absl::UnimplementedError(absl::StrCat(
      "'", options.path, "' is an AOTInductor package; this build's LibTorch "
      "is older than 2.6 and cannot load one (build against LibTorch >= 2.6, "
      "or export the model as TorchScript)"));
}

}  // namespace actioncache::engine
