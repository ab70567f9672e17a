// Building the demo policy's TorchScript module (internal): its metadata,
// weights and buffers, and the methods of its variant (policy_script.h);
// and reading a saved one's configuration back. For the trainer's .cc
// files, which include LibTorch; this header declares its types only.
#ifndef ACTIONCACHE_TRAIN_SRC_POLICY_MODEL_H_
#define ACTIONCACHE_TRAIN_SRC_POLICY_MODEL_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/train/flow_policy.h"
#include "policy_script.h"

namespace torch::jit {
struct Module;
}  // namespace torch::jit

namespace actioncache::train {

// A policy of `c` with weights drawn from LibTorch's generator (in a
// fixed order, so a seed gives the same weights), reading `vocab`, with
// its key made from `key_source`.
absl::StatusOr<torch::jit::Module> BuildPolicy(
    const FlowPolicyConfig& c, const std::vector<std::string>& vocab,
    KeySource key_source);

// A policy of `c` under `key_source` holding `trained`'s weights.
absl::StatusOr<torch::jit::Module> WithKeySource(
    const torch::jit::Module& trained, const FlowPolicyConfig& c,
    const std::vector<std::string>& vocab, KeySource key_source);

// The configuration a saved demo policy was built with, from its
// attributes and parameter shapes; its vocabulary into `vocab`.
FlowPolicyConfig ConfigOf(const torch::jit::Module& m,
                          std::vector<std::string>& vocab);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_POLICY_MODEL_H_
