// The encoder's fixed (weightless) terms, computed by the policy's own
// methods: the edge orientation maps and the tip's pose.
#include <torch/script.h>
#include <torch/torch.h>

#include "actioncache/train/flow_policy.h"
#include "policy_model.h"

namespace actioncache::train {
namespace {

// The smallest policy for images of `image_size` with both optional
// terms, to run one of the encoder's fixed methods.
absl::StatusOr<torch::jit::Module> FixedPartsOnly(int image_size) {
  FlowPolicyConfig c;
  c.image_size = image_size;
  c.conv_channels = 2;
  c.cond_dim = c.head_hidden = 2;
  c.head_layers = 1;
  c.edge_orientation = c.tip_pose = true;
  return BuildPolicy(c, {"word"}, KeySource::kEncoderOutputs);
}

std::vector<float> ToVector(const at::Tensor& t) {
  const at::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

absl::StatusOr<std::vector<float>> EdgeOrientationMaps(const sim::Image& image) {
  if (image.height != image.width || image.height <= 0 ||
      image.rgb.size() != static_cast<size_t>(image.height) * image.width * 3) {
    return absl::InvalidArgumentError("need a square RGB image");
  }
  absl::StatusOr<torch::jit::Module> m = FixedPartsOnly(image.height);
  if (!m.ok()) return m.status();
  torch::NoGradGuard no_grad;
  const at::Tensor x =
      torch::from_blob(const_cast<uint8_t*>(image.rgb.data()),
                       {1, image.height, image.width, 3}, torch::kUInt8)
          .permute({0, 3, 1, 2})
          .to(torch::kFloat) / 255.0;
  return ToVector(m->run_method("orientation", x).toTensor());
}

std::vector<float> PoseTerms(const sim::Joints& q) {
  absl::StatusOr<torch::jit::Module> m = FixedPartsOnly(8);
  if (!m.ok()) return {};
  torch::NoGradGuard no_grad;
  std::vector<float> state(q.begin(), q.end());
  return ToVector(m->run_method("pose", torch::tensor(state).view({1, -1}))
                      .toTensor());
}

}  // namespace actioncache::train
