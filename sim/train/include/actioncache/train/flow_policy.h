// The demo policy: a small vision-language-action flow policy for the
// simulated SO-101, trained in C++ with LibTorch on the scripted expert's
// demonstrations and saved as TorchScript meeting the model contract
// (DESIGN section 3), so policy_server serves it like any other model.
//
//   encoder   two cameras (uint8 [S, S, 3]) -> 3 strided convs each;
//             [features, joint state, bag of instruction words] -> MLP
//             -> condition c; key_source = [conv features, c]
//   head      velocity(x, tau, c): MLP over [x (H x 6), c, sin/cos(tau)]
//             with `head_layers` hidden layers of `head_hidden` units;
//             its cost per step dominates a ten-step Predict
//   training  flow matching, openpi convention (noise at tau = 1):
//             x_tau = tau * eps + (1 - tau) * a, target eps - a
//
// Training is deterministic for a given seed and thread count.
#ifndef ACTIONCACHE_TRAIN_FLOW_POLICY_H_
#define ACTIONCACHE_TRAIN_FLOW_POLICY_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/sim/demos.h"

namespace actioncache::train {

struct FlowPolicyConfig {
  std::string model_name = "so101-demo-flow-policy";
  int image_size = 64;
  int horizon = 10;    // H
  int num_steps = 10;  // N
  int conv_channels = 32;
  int cond_dim = 256;
  int head_hidden = 1024;
  int head_layers = 3;
  std::vector<std::string> vocab;  // instruction words; empty: from demos
};

struct TrainOptions {
  int epochs = 20;
  int batch_size = 64;
  double learning_rate = 1e-3;
  uint64_t seed = 0;
  int threads = 2;
  int log_every = 100;  // batches between progress lines
};

struct TrainReport {
  double first_epoch_loss = 0;
  double last_epoch_loss = 0;
  int64_t samples = 0;
  int64_t parameters = 0;
};

// Trains on `demos` and writes the TorchScript policy to `out_path`.
absl::StatusOr<TrainReport> TrainFlowPolicy(
    const FlowPolicyConfig& config, const std::vector<sim::DemoSample>& demos,
    const TrainOptions& options, const std::string& out_path,
    std::ostream& log);

// The words of every instruction in `demos`, sorted.
std::vector<std::string> InstructionVocabulary(
    const std::vector<sim::DemoSample>& demos);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_FLOW_POLICY_H_
