// Writes the benchmark policy: a TorchScript flow policy built in C++
// whose action head dominates a ten-step Predict on CPU, as in real VLAs
// (the paper reports the head at 37-66% of end-to-end latency).
//
//   observation: state float32 [32], camera uint8 [64, 64, 3]
//   encode:   f = [pixels / 255, state] (12,320); c = relu(f W_c) (512)
//             key_source = [f, c tiled 8x] (D = 16,416)
//   velocity: MLP([x (H*A = 300), c, tau]) with 4 hidden layers of 1,024
//   H = 50, A = 6, N = 10, noise_at_1; weights from a fixed seed.
//
// Usage: make_bench_policy OUT.pt
#include <torch/script.h>
#include <torch/torch.h>

#include <iostream>

#include "actioncache/engine/model_contract.h"

namespace {

namespace engine = actioncache::engine;

void AddLinear(torch::jit::Module& m, const std::string& name, int64_t in,
               int64_t out) {
  const double scale = std::sqrt(2.0 / in);
  m.register_parameter(name + "_w", torch::randn({in, out}) * scale, false);
  m.register_parameter(name + "_b", torch::zeros({out}), false);
}

engine::ModelContract Contract() {
  engine::ModelContract c;
  c.model_name = "bench-flow-policy";
  c.action_horizon = 50;
  c.action_dim = 6;
  c.num_steps = 10;
  c.time_convention = engine::TimeConvention::kNoiseAt1;
  c.observation_spec = {{"state", engine::DType::kFloat32, {32}},
                        {"camera", engine::DType::kUInt8, {64, 64, 3}}};
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_bench_policy OUT.pt\n";
    return 2;
  }
  torch::manual_seed(2024);
  torch::jit::Module m("BenchPolicy");
  if (const auto s = engine::SetContractAttributes(Contract(), m); !s.ok()) {
    std::cerr << s << "\n";
    return 1;
  }
  AddLinear(m, "cond", 12320, 512);
  AddLinear(m, "in", 300 + 512 + 1, 1024);
  AddLinear(m, "h1", 1024, 1024);
  AddLinear(m, "h2", 1024, 1024);
  AddLinear(m, "h3", 1024, 1024);
  AddLinear(m, "out", 1024, 300);
  m.define(R"(
    def encode(self, obs: Dict[str, Tensor], instruction: str) -> Dict[str, Tensor]:
        state = obs["state"]
        b = state.shape[0]
        f = torch.cat([obs["camera"].reshape(b, -1).float() / 255.0, state], 1)
        c = torch.relu(torch.addmm(self.cond_b, f, self.cond_w))
        return {"key_source": torch.cat([f, c.repeat(1, 8)], 1), "cond": c}

    def velocity(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) -> Tensor:
        b = x.shape[0]
        h = torch.cat([x.reshape(b, -1), cond["cond"], tau.view(b, 1)], 1)
        h = torch.relu(torch.addmm(self.in_b, h, self.in_w))
        h = torch.relu(torch.addmm(self.h1_b, h, self.h1_w))
        h = torch.relu(torch.addmm(self.h2_b, h, self.h2_w))
        h = torch.relu(torch.addmm(self.h3_b, h, self.h3_w))
        return torch.addmm(self.out_b, h, self.out_w).view(b, 50, 6)
  )");
  m.save(argv[1]);
  return 0;
}
