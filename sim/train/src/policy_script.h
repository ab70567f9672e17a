// TorchScript source of the demo policy's methods (internal). Dimensions
// come from the parameters' shapes and the metadata attributes; the
// velocity method is generated (VelocityScript) because the number of
// hidden layers is a parameter, and KEY_SOURCE is replaced by the
// expression the cache key is made from (PolicyScript).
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
// under each keypoint map (kOrientationScript), and the tip's pose by
// forward kinematics for the condition (kPoseScript); PolicyScript splices
// them in, and leaves the script as it is without them.
#ifndef ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
#define ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_

#include <string>

namespace actioncache::train {

inline constexpr char kPolicyScript[] = R"(
def camera(self, img: Tensor, film: Tensor, w1: Tensor, b1: Tensor,
           w2: Tensor, b2: Tensor, w3: Tensor, b3: Tensor) -> Tensor:
    x = img.permute(0, 3, 1, 2).float() / 255.0
    x = torch.relu(torch.conv2d(x, w1, b1, [2, 2], [1, 1]))
    x = torch.conv2d(x, w2, b2, [2, 2], [1, 1])
    gamma, beta = film.unsqueeze(2).unsqueeze(3).chunk(2, 1)
    x = torch.relu(x * (1.0 + gamma) + beta)
    pooled = x.mean([2, 3])
    m = torch.conv2d(x, w3, b3, [1, 1], [1, 1])
    m = m.reshape(m.shape[0], m.shape[1], -1)
    p = torch.softmax(m * self.kp_gain, 2)
    kx = (p * self.grid_x).sum(2)
    ky = (p * self.grid_y).sum(2)
    q = torch.softmax(m * self.shape_gain, 2)
    qx = (q * self.grid_x).sum(2)
    qy = (q * self.grid_y).sum(2)
    sxx = (q * self.grid_x * self.grid_x).sum(2) - qx * qx
    syy = (q * self.grid_y * self.grid_y).sum(2) - qy * qy
    sxy = (q * self.grid_x * self.grid_y).sum(2) - qx * qy
    return torch.cat([kx, ky, 10.0 * (sxx - syy), 20.0 * sxy, pooled], 1)

def features(self, overhead: Tensor, wrist: Tensor, state: Tensor,
             words: Tensor) -> Dict[str, Tensor]:
    a = self.camera(overhead, torch.addmm(self.fo_b, words, self.fo_w),
                    self.o1_w, self.o1_b, self.o2_w, self.o2_b,
                    self.o3_w, self.o3_b)
    w = self.camera(wrist, torch.addmm(self.fw_b, words, self.fw_w),
                    self.w1_w, self.w1_b, self.w2_w, self.w2_b,
                    self.w3_w, self.w3_b)
    f = torch.cat([a, w], 1)
    c = torch.relu(torch.addmm(self.e1_b, torch.cat([f, state, words], 1),
                               self.e1_w))
    c = torch.relu(torch.addmm(self.e2_b, c, self.e2_w))
    return {"key_source": KEY_SOURCE, "cond": c, "state": state}

def words(self, instruction: str, batch: int) -> Tensor:
    v = torch.zeros([len(self.vocab)])
    for word in instruction.split(" "):
        for i in range(len(self.vocab)):
            if self.vocab[i] == word:
                v[i] = 1.0
    return v.unsqueeze(0).expand(batch, len(self.vocab))

def encode(self, obs: Dict[str, Tensor], instruction: str) -> Dict[str, Tensor]:
    state = obs["state"]
    words = self.words(instruction, state.shape[0]).to(state.device)
    return self.features(obs["overhead"], obs["wrist"], state, words)

)";

inline constexpr char kOrientationScript[] = R"(
# Edge orientation maps on the keypoint grid: with g the Sobel gradient of
# each colour channel and z = (gx + i gy)^2 (e = |g|^2), the doubled
# angle z (edges modulo a half turn: a block's long side) and z^2 / e
# (modulo a quarter turn: a square's faces, whose second moments are the
# same at every angle), summed over channels, pooled per grid cell and
# blurred over the neighbouring cells, and the edge energy e. The image's
# own border is no edge.
def orientation(self, x: Tensor) -> Tensor:
    g = torch.conv2d(x, self.sobel, None, [1, 1], [0, 0], [1, 1], 3)
    g = g.reshape(g.shape[0], 3, 2, g.shape[2], g.shape[3])
    gx = g[:, :, 0]
    gy = g[:, :, 1]
    a = gx * gx - gy * gy
    b = 2.0 * gx * gy
    e = gx * gx + gy * gy
    n = e + 1e-6
    o = torch.stack([a.sum(1), b.sum(1), ((a * a - b * b) / n).sum(1),
                     (2.0 * a * b / n).sum(1), e.sum(1)], 1)
    # No edges in the outermost pixels (rather than the image's border).
    o = torch.constant_pad_nd(o, [1, 1 + (4 - x.shape[3] % 4) % 4,
                                  1, 1 + (4 - x.shape[2] % 4) % 4], 0.0)
    o = torch.conv2d(o, self.pool, None, [4, 4], [0, 0], [1, 1], 5)
    o = torch.conv2d(o, self.blur, None, [1, 1], [1, 1], [1, 1], 5)
    return o.reshape(o.shape[0], 5, -1)
)";

inline constexpr char kPoseScript[] = R"(
# Where the jaws are, by the arm's forward kinematics (self.arm: shoulder
# offset and height, upper arm, forearm, tool): the tip's x, y, z in
# decimetres and the grasp yaw (pan + roll) as cos and sin, also doubled
# and quadrupled (the jaws' half- and quarter-turn symmetries).
def pose(self, q: Tensor) -> Tensor:
    a = self.arm
    lift = q[:, 1]
    elbow = lift + q[:, 2]
    wrist = elbow + q[:, 3]
    r = a[0] + a[2] * torch.sin(lift) + a[3] * torch.sin(elbow) + a[4] * torch.sin(wrist)
    z = a[1] + a[2] * torch.cos(lift) + a[3] * torch.cos(elbow) + a[4] * torch.cos(wrist)
    yaw = q[:, 0] + q[:, 4]
    return torch.stack([10.0 * r * torch.cos(q[:, 0]),
                        10.0 * r * torch.sin(q[:, 0]), 10.0 * z,
                        torch.cos(yaw), torch.sin(yaw),
                        torch.cos(2.0 * yaw), torch.sin(2.0 * yaw),
                        torch.cos(4.0 * yaw), torch.sin(4.0 * yaw)], 1)
)";

// The encoder methods with key_source made from the encoder's outputs
// (features and condition), from them centred and scaled per dimension
// (buffers key_mean and key_scale), or from its inputs (pixels, state,
// words), with the optional edge orientation and tip pose terms.
enum class KeySource { kEncoderOutputs, kCenteredOutputs, kEncoderInputs };
struct EncoderTerms {
  bool edge_orientation = false;
  bool tip_pose = false;
};
std::string PolicyScript(KeySource source, EncoderTerms terms);

// velocity(x, tau, cond) with hidden layers h0 .. h{layers-1}.
std::string VelocityScript(int layers);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
