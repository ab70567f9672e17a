// Writes a TorchScript policy built in C++ (torch::jit::Module::define),
// the way the project's trainer builds its models, its contract attributes
// set by SetContractAttributes (model_contract.h) as the trainer's are.
// Analytic, like the Python one, but with the other time convention and a
// learnable-style parameter:
//   key_source = state * scale                         (D = 3)
//   velocity   = scale * (cond["target"] - x) * (1 - tau)
// Usage: make_cpp_policy OUT.pt [SCALE]   (SCALE 2 by default; another
// value is the same model "retrained": one weight changed)
#include <torch/script.h>

#include <iostream>
#include <string>

#include "actioncache/engine/model_contract.h"

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: make_cpp_policy OUT.pt [SCALE]\n";
    return 2;
  }
  const double scale = argc == 3 ? std::stod(argv[2]) : 2.0;
  torch::jit::Module m("CppPolicy");
  m.register_parameter("scale", torch::full({1}, scale), false);
  actioncache::engine::ModelContract c;
  c.model_name = "cpp-test-policy";
  c.action_horizon = 3;
  c.action_dim = 1;
  c.num_steps = 4;
  c.time_convention = actioncache::engine::TimeConvention::kNoiseAt0;
  c.observation_spec = {{"state", actioncache::engine::DType::kFloat32, {3}}};
  if (const auto s = actioncache::engine::SetContractAttributes(c, m); !s.ok()) {
    std::cerr << s << "\n";
    return 1;
  }
  m.define(R"(
    def encode(self, obs: Dict[str, Tensor], instruction: str) -> Dict[str, Tensor]:
        state = obs["state"]
        return {"key_source": state * self.scale, "target": state[:, 0]}

    def velocity(self, x: Tensor, tau: Tensor, cond: Dict[str, Tensor]) -> Tensor:
        t = cond["target"].view(-1, 1, 1)
        return self.scale * (t - x) * (1.0 - tau.view(-1, 1, 1))
  )");
  m.save(argv[1]);
  return 0;
}
