#include "actioncache/engine/model_file.h"

#include "absl/strings/match.h"
#include "actioncache/engine/aoti_backend.h"
#include "actioncache/engine/torchscript_backend.h"

namespace actioncache::engine {

absl::StatusOr<std::unique_ptr<ModelBackend>> LoadModelFile(
    const ModelFileOptions& options) {
  if (absl::EndsWith(options.path, ".pt2")) return LoadAotiModel(options);
  return LoadTorchScriptModel(options);
}

bool AotiPackagesSupported() {
#ifdef AC_WITH_AOTI
  return true;
#else
  return false;
#endif
}

}  // namespace actioncache::engine
