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

namespace {

void AddLinear(torch::jit::Module& m, const std::string& name, int64_t in,
               int64_t out) {
  const double scale = std::sqrt(2.0 / in);
  m.register_parameter(name + "_w", torch::randn({in, out}) * scale, false);
  m.register_parameter(name + "_b", torch::zeros({out}), false);
}

void AddMetadata(torch::jit::Module& m) {
  m.register_attribute("model_name", c10::StringType::get(),
                       std::string("bench-flow-policy"));
  m.register_attribute("action_horizon", c10::IntType::get(), int64_t{50});
  m.register_attribute("action_dim", c10::IntType::get(), int64_t{6});
  m.register_attribute("num_steps", c10::IntType::get(), int64_t{10});
  m.register_attribute("time_convention", c10::StringType::get(),
                       std::string("noise_at_1"));
  auto spec_type = c10::ListType::create(c10::TupleType::create(
      {c10::StringType::get(), c10::StringType::get(),
       c10::ListType::ofInts()}));
  c10::impl::GenericList spec(spec_type->getElementType());
  spec.push_back(c10::ivalue::Tuple::create(
      {std::string("state"), std::string("float32"), c10::List<int64_t>({32})}));
  spec.push_back(c10::ivalue::Tuple::create(
      {std::string("camera"), std::string("uint8"),
       c10::List<int64_t>({64, 64, 3})}));
  m.register_attribute("observation_spec", spec_type, spec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_bench_policy OUT.pt\n";
    return 2;
  }
  torch::manual_seed(2024);
  torch::jit::Module m("BenchPolicy");
  AddMetadata(m);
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
