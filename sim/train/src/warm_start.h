// Fine-tuning's start (internal): a fresh demo policy holding the weights
// of a saved one (TrainOptions::init_from). For the trainer's .cc files,
// which include LibTorch; this header declares its types only.
#ifndef ACTIONCACHE_TRAIN_SRC_WARM_START_H_
#define ACTIONCACHE_TRAIN_SRC_WARM_START_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/train/flow_policy.h"

namespace torch::jit {
struct Module;
}  // namespace torch::jit

namespace actioncache::train {

// A fresh policy of `c`'s shape holding the weights saved at `path`, whose
// vocabulary replaces `vocab`. The saved head may be narrower than `c`'s
// (the same layers, fewer units): it is widened without changing what it
// computes. InvalidArgument where `path` was built with another
// configuration.
absl::StatusOr<torch::jit::Module> StartFrom(const std::string& path,
                                             const FlowPolicyConfig& c,
                                             std::vector<std::string>& vocab);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_WARM_START_H_
