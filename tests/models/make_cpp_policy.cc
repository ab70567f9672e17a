// Writes a TorchScript policy built in C++ (torch::jit::Module::define),
// the way the project's trainer builds its models. Analytic, like the
// Python one, but with the other time convention and a learnable-style
// parameter:
//   key_source = state * scale                         (D = 3)
//   velocity   = scale * (cond["target"] - x) * (1 - tau)
// Usage: make_cpp_policy OUT.pt [SCALE]   (SCALE 2 by default; another
// value is the same model "retrained": one weight changed)
#include <torch/script.h>

#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: make_cpp_policy OUT.pt [SCALE]\n";
    return 2;
  }
  const double scale = argc == 3 ? std::stod(argv[2]) : 2.0;
  torch::jit::Module m("CppPolicy");
  m.register_parameter("scale", torch::full({1}, scale), false);
  m.register_attribute("model_name", c10::StringType::get(),
                       std::string("cpp-test-policy"));
  m.register_attribute("action_horizon", c10::IntType::get(), int64_t{3});
  m.register_attribute("action_dim", c10::IntType::get(), int64_t{1});
  m.register_attribute("num_steps", c10::IntType::get(), int64_t{4});
  m.register_attribute("time_convention", c10::StringType::get(),
                       std::string("noise_at_0"));
  auto spec_type = c10::ListType::create(c10::TupleType::create(
      {c10::StringType::get(), c10::StringType::get(),
       c10::ListType::ofInts()}));
  c10::impl::GenericList spec(spec_type->getElementType());
  spec.push_back(c10::ivalue::Tuple::create(
      {std::string("state"), std::string("float32"),
       c10::List<int64_t>({3})}));
  m.register_attribute("observation_spec", spec_type, spec);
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
