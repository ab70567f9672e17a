// TorchScript source of the demo policy's methods (internal). Dimensions
// come from the parameters' shapes and the metadata attributes; the
// velocity method is generated (VelocityScript) because the number of
// hidden layers is a parameter.
#ifndef ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
#define ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_

#include <string>

namespace actioncache::train {

inline constexpr char kPolicyScript[] = R"(
def cnn(self, img: Tensor, w1: Tensor, b1: Tensor, w2: Tensor, b2: Tensor,
        w3: Tensor, b3: Tensor) -> Tensor:
    x = img.permute(0, 3, 1, 2).float() / 255.0
    x = torch.relu(torch.conv2d(x, w1, b1, [2, 2], [1, 1]))
    x = torch.relu(torch.conv2d(x, w2, b2, [2, 2], [1, 1]))
    x = torch.relu(torch.conv2d(x, w3, b3, [2, 2], [1, 1]))
    return x.reshape(x.shape[0], -1)

def features(self, overhead: Tensor, wrist: Tensor, state: Tensor,
             words: Tensor) -> Dict[str, Tensor]:
    a = self.cnn(overhead, self.o1_w, self.o1_b, self.o2_w, self.o2_b,
                 self.o3_w, self.o3_b)
    w = self.cnn(wrist, self.w1_w, self.w1_b, self.w2_w, self.w2_b,
                 self.w3_w, self.w3_b)
    f = torch.cat([a, w], 1)
    c = torch.relu(torch.addmm(self.e1_b, torch.cat([f, state, words], 1),
                               self.e1_w))
    c = torch.relu(torch.addmm(self.e2_b, c, self.e2_w))
    return {"key_source": torch.cat([f, c], 1), "cond": c}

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

// velocity(x, tau, cond) with hidden layers h0 .. h{layers-1}.
std::string VelocityScript(int layers);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_POLICY_SCRIPT_H_
