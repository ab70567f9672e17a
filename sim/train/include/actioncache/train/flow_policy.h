// The demo policy: a small vision-language-action flow policy for the
// simulated SO-101, trained in C++ with LibTorch on the scripted expert's
// demonstrations and saved as TorchScript meeting the model contract
// (DESIGN section 3), so policy_server serves it like any other model.
//
//   encoder   two cameras (uint8 [S, S, 3]) -> 2 strided convs and a
//             spatial-softmax keypoint conv each (keypoints and the
//             maps' elongation; optionally the orientation of the edges
//             under them, modulo a half and a quarter turn), plus pooled
//             features;
//             [features, joint state, (optionally the tip's pose,
//             PoseTerms), bag of instruction words] -> MLP
//             -> condition c; key_source = [camera features, c]
//   head      denoise(x, tau, c) = state + MLP over [x - state (H x 6), c,
//             sin/cos(tau)]: the clean chunk a^ as an offset from the
//             joint state; velocity(x, tau, c) = (x - a^) / tau, which is
//             E[eps - a | x] when a^ = E[a | x]
//             with `head_layers` hidden layers of `head_hidden` units;
//             its cost per step dominates a ten-step Predict
//   training  flow matching, openpi convention (noise at tau = 1):
//             x_tau = tau * eps + (1 - tau) * a, loss |a^ - a|^2 (the
//             velocity loss weighted by tau^2: precise final chunks)
//
// Training (Adam, cosine learning-rate decay, an exponential moving
// average of the weights saved) is deterministic for a given seed and
// thread count.
#ifndef ACTIONCACHE_TRAIN_FLOW_POLICY_H_
#define ACTIONCACHE_TRAIN_FLOW_POLICY_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/sim/demos.h"
#include "actioncache/sim/render.h"
#include "actioncache/sim/so101.h"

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
  // Optional encoder terms: the orientation of the edges under each
  // keypoint map (EdgeOrientationMaps), and the tip's pose by forward
  // kinematics in the condition (PoseTerms).
  bool edge_orientation = false;
  bool tip_pose = false;
  std::vector<std::string> vocab;  // instruction words; empty: from demos
};

struct TrainOptions {
  int epochs = 20;
  int batch_size = 64;
  double learning_rate = 1e-3;
  uint64_t seed = 0;
  int threads = 2;
  int log_every = 100;  // batches between progress lines
  double ema_decay = 0.999;  // of the saved (averaged) weights
  int noise_samples = 2;     // (tau, eps) draws per observation and step
  // Chunks as a cache hit starts them. A hit starts its last N_hit steps
  // from a chunk generated for another state, which differs from this
  // state's chunk by more than the little noise left at tau = N_hit / N.
  // With `hit_shift` above 0, a share `hit_shift_share` of the draws at
  // tau below `hit_shift_below` noise the target chunk shifted by a
  // random offset and a random drift over the horizon (per joint, normal,
  // `hit_shift` rad for the arm's four lifting and turning joints,
  // `hit_shift_roll` for the wrist roll, none for the gripper), and
  // still learn the unshifted chunk: the head learns to bring such a
  // chunk back to what this state's condition asks for.
  double hit_shift = 0;
  double hit_shift_roll = 0;
  double hit_shift_below = 0.2;
  double hit_shift_share = 1;
  bool save_every_epoch = false;  // also write out_path after each epoch
  // If set, training starts from this saved demo policy's weights (and
  // its vocabulary) instead of random ones: fine-tuning, e.g. on
  // corrections. Its configuration must match, but for a head that may
  // be wider (head_hidden): the saved head is widened without changing
  // what it computes, the added units taking part as training goes on.
  std::string init_from;
  // If set, the same weights are also saved here with key_source made
  // from the encoder's inputs (pixels, state, words) instead of its outputs.
  std::string inputs_key_out;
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

// Rewrites a saved demo policy with keys from the encoder's inputs (what
// TrainOptions::inputs_key_out writes), without training.
absl::Status SaveWithInputKeys(const std::string& trained_path,
                               const std::string& out_path);

// Rewrites a saved demo policy whose key is made from its encoder's
// outputs so that the key is centred on the mean key source of `samples`
// (and, with `standardize`, scaled to unit spread per dimension). The
// encoder's outputs are mostly rectified, so uncentred keys of any two
// states point much the same way; centred, their cosine similarity
// compares how the states differ from the average one. The model's name
// changes with it ("+centered-keys", "+standardized-keys"), and with it
// the key-space fingerprint.
absl::Status SaveWithCenteredKeys(const std::string& trained_path,
                                  const std::vector<sim::DemoSample>& samples,
                                  bool standardize,
                                  const std::string& out_path);

// The encoder's edge orientation maps of one camera image, as the policy
// computes them: 5 maps of G x G grid cells (G = (size + 3) / 4), flat,
// map-major: the doubled edge angle (cos, sin; a block's long side), the
// quadrupled one (cos, sin; a square's faces), each weighted by edge
// energy, and the energy. Needs a square image.
absl::StatusOr<std::vector<float>> EdgeOrientationMaps(const sim::Image& image);

// What the encoder reads from the joint state `q` about the jaws: the
// tip's x, y, z in decimetres by forward kinematics, and cos, sin of the
// grasp yaw, of twice and of four times it (9 terms).
std::vector<float> PoseTerms(const sim::Joints& q);

// The words of every instruction in `demos`, sorted.
std::vector<std::string> InstructionVocabulary(
    const std::vector<sim::DemoSample>& demos);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_FLOW_POLICY_H_
