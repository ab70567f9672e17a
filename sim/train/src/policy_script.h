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
// joint state.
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

// The encoder methods with key_source made from the encoder's outputs
// (features and condition) or from its inputs (pixels, state, words).
enum class KeySource { kEncoderOutputs, kEncoderInputs };
std::string PolicyScript(KeySource source);

// velocity(x, tau, cond) with hidden layers h0 .. h{layers-1}.
std::string VelocityScript(int layers);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
