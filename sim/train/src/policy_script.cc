// The demo policy's TorchScript methods, whole, and which of them make
// up each variant.
#include "policy_script.h"

#include "absl/strings/str_cat.h"

namespace actioncache::train {
namespace {

// The methods every variant shares. camera() leaves the edge terms to
// edge_terms() and features() the pose terms to pose_terms(), and the
// cache key's source to cache_key_source(): one of each is added.
constexpr char kSharedScript[] = R"(
def keypoints(self, x: Tensor, film: Tensor, w1: Tensor, b1: Tensor,
              w2: Tensor, b2: Tensor, w3: Tensor,
              b3: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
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
    shape = torch.cat([kx, ky, 10.0 * (sxx - syy), 20.0 * sxy], 1)
    return p, shape, pooled

def camera(self, img: Tensor, film: Tensor, w1: Tensor, b1: Tensor,
           w2: Tensor, b2: Tensor, w3: Tensor, b3: Tensor) -> Tensor:
    x = img.permute(0, 3, 1, 2).float() / 255.0
    p, shape, pooled = self.keypoints(x, film, w1, b1, w2, b2, w3, b3)
    return torch.cat([shape, self.edge_terms(x, p), pooled], 1)

def features(self, overhead: Tensor, wrist: Tensor, state: Tensor,
             words: Tensor) -> Dict[str, Tensor]:
    a = self.camera(overhead, torch.addmm(self.fo_b, words, self.fo_w),
                    self.o1_w, self.o1_b, self.o2_w, self.o2_b,
                    self.o3_w, self.o3_b)
    w = self.camera(wrist, torch.addmm(self.fw_b, words, self.fw_w),
                    self.w1_w, self.w1_b, self.w2_w, self.w2_b,
                    self.w3_w, self.w3_b)
    f = torch.cat([a, w], 1)
    e = torch.cat([f, state, self.pose_terms(state), words], 1)
    c = torch.relu(torch.addmm(self.e1_b, e, self.e1_w))
    c = torch.relu(torch.addmm(self.e2_b, c, self.e2_w))
    return {"key_source": self.cache_key_source(overhead, wrist, state,
                                                words, f, c),
            "cond": c, "state": state}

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

def velocity(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) -> Tensor:
    a = self.denoise(x, tau, cond)
    return (x - a) / tau.clamp(min=0.02).view(-1, 1, 1)
)";

constexpr char kKeyFromOutputs[] = R"(
def cache_key_source(self, overhead: Tensor, wrist: Tensor, state: Tensor,
                     words: Tensor, f: Tensor, c: Tensor) -> Tensor:
    return torch.cat([f, c], 1)
)";

constexpr char kKeyFromCenteredOutputs[] = R"(
def cache_key_source(self, overhead: Tensor, wrist: Tensor, state: Tensor,
                     words: Tensor, f: Tensor, c: Tensor) -> Tensor:
    return (torch.cat([f, c], 1) - self.key_mean) * self.key_scale
)";

constexpr char kKeyFromInputs[] = R"(
def cache_key_source(self, overhead: Tensor, wrist: Tensor, state: Tensor,
                     words: Tensor, f: Tensor, c: Tensor) -> Tensor:
    return torch.cat([overhead.reshape(overhead.shape[0], -1).float() / 255.0,
                      wrist.reshape(wrist.shape[0], -1).float() / 255.0,
                      state, words], 1)
)";

constexpr char kNoEdgeTerms[] = R"(
def edge_terms(self, x: Tensor, p: Tensor) -> Tensor:
    return p.new_zeros([p.shape[0], 0])
)";

// The edges' orientation where each keypoint map lies (p), normalised by
// their energy there: 4 terms per map, each in [-1, 1].
//
// orientation(): edge orientation maps on the keypoint grid. With g the
// Sobel gradient of each colour channel and z = (gx + i gy)^2
// (e = |g|^2), the doubled angle z (edges modulo a half turn: a block's
// long side) and z^2 / e (modulo a quarter turn: a square's faces, whose
// second moments are the same at every angle), summed over channels,
// pooled per grid cell and blurred over the neighbouring cells, and the
// edge energy e. The image's own border is no edge.
constexpr char kEdgeTerms[] = R"(
def edge_terms(self, x: Tensor, p: Tensor) -> Tensor:
    at = torch.bmm(p, self.orientation(x).transpose(1, 2))
    turn = at[:, :, 0:4] / (at[:, :, 4:5] + 1e-3)
    return turn.reshape(turn.shape[0], -1)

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

constexpr char kNoPoseTerms[] = R"(
def pose_terms(self, state: Tensor) -> Tensor:
    return state.new_zeros([state.shape[0], 0])
)";

// pose(): where the jaws are, by the arm's forward kinematics (self.arm:
// shoulder offset and height, upper arm, forearm, tool): the tip's x, y,
// z in decimetres and the grasp yaw (pan + roll) as cos and sin, also
// doubled and quadrupled (the jaws' half- and quarter-turn symmetries).
constexpr char kPoseTerms[] = R"(
def pose_terms(self, state: Tensor) -> Tensor:
    return self.pose(state)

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

const char* KeySourceScript(KeySource source) {
  switch (source) {
    case KeySource::kEncoderOutputs: return kKeyFromOutputs;
    case KeySource::kCenteredOutputs: return kKeyFromCenteredOutputs;
    case KeySource::kEncoderInputs: return kKeyFromInputs;
  }
  return kKeyFromOutputs;
}

// denoise(x, tau, cond): the clean chunk, by hidden layers h0 ..
// h{layers - 1} and the output layer.
std::string DenoiseScript(int layers) {
  std::string s =
      "\ndef denoise(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) "
      "-> Tensor:\n"
      "    b = x.shape[0]\n"
      "    t = tau.view(b, 1) * self.freqs.view(1, -1)\n"
      "    state = cond[\"state\"].unsqueeze(1)\n"
      "    h = torch.cat([(x - state).reshape(b, -1), cond[\"cond\"], "
      "torch.sin(t), torch.cos(t)], 1)\n";
  for (int i = 0; i < layers; ++i) {
    absl::StrAppend(&s, "    h = torch.relu(torch.addmm(self.h", i,
                    "_b, h, self.h", i, "_w))\n");
  }
  absl::StrAppend(&s,
                  "    return state + torch.addmm(self.out_b, h, self.out_w)"
                  ".view(b, self.action_horizon, self.action_dim)\n");
  return s;
}

}  // namespace

std::string PolicyScript(const PolicyVariant& v) {
  return absl::StrCat(kSharedScript, KeySourceScript(v.key_source),
                      v.edge_orientation ? kEdgeTerms : kNoEdgeTerms,
                      v.tip_pose ? kPoseTerms : kNoPoseTerms,
                      DenoiseScript(v.head_layers));
}

}  // namespace actioncache::train
