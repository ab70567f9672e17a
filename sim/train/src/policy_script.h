// TorchScript source of the demo policy's methods (internal). Dimensions
// come from the parameters' shapes and the metadata attributes.
//
// Each camera: two strided convs, the second modulated by the instruction
// (FiLM: per-channel scale and shift from the bag of words, so the maps
// can pick out the named object), then one conv read out as
// spatial-softmax keypoints (expected x, y of each channel, sub-cell
// precise; a learned gain, starting high, keeps the maps from staying
// flat), the elongation of each map under a softer gain (the second
// moments sxx - syy and sxy: which way a block lies), and the globally
// pooled features; the head sees the noisy chunk relative to the current
// joint state. Optional (FlowPolicyConfig): the orientation of the edges
// under each keypoint map, and the tip's pose by forward kinematics for
// the condition.
//
// A variant's source is a sequence of whole methods, each of fixed text:
// the methods every variant shares, and for each choice the one method
// that makes it (the cache key's source, the edge terms, the pose terms).
// Only denoise() is written per variant, one line per hidden layer.
// Nothing is searched for or replaced in the text.
#ifndef ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
#define ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_

#include <string>

namespace actioncache::train {

// What key_source is made from: the encoder's outputs (features and
// condition), those centred and scaled per dimension (buffers key_mean
// and key_scale), or the encoder's inputs (pixels, state, words).
enum class KeySource { kEncoderOutputs, kCenteredOutputs, kEncoderInputs };

struct PolicyVariant {
  KeySource key_source = KeySource::kEncoderOutputs;
  bool edge_orientation = false;  // edges' orientation under the keypoints
  bool tip_pose = false;          // the tip's pose in the condition
  int head_layers = 1;            // denoise()'s hidden layers h0 ..
};

// Every method of `variant`: encode(), velocity() and what they call.
std::string PolicyScript(const PolicyVariant& variant);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
