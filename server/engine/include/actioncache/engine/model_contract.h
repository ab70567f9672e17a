// Writing the model contract's metadata attributes (DESIGN section 3) on a
// TorchScript module built in C++: every C++ model writer (the trainer,
// the benchmark and test policies) sets them through this one function,
// so they agree with what the TorchScript backend reads (ReadInfo). The
// Python writers' twin is client/python/actioncache/contract.py.
//
//   engine::ModelContract contract;
//   contract.model_name = "my-policy";
//   contract.action_horizon = 10;
//   ...
//   RETURN_IF_ERROR(engine::SetContractAttributes(contract, module));
//   module.define(...);  // encode, velocity: may read self.action_horizon
//
// The module type is only declared here: callers are LibTorch .cc files,
// and this header includes no LibTorch header.
//
// Thread-safety: SetContractAttributes changes the module; no other
// thread may use it meanwhile.
#ifndef ACTIONCACHE_ENGINE_MODEL_CONTRACT_H_
#define ACTIONCACHE_ENGINE_MODEL_CONTRACT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "actioncache/engine/flow_sampler.h"
#include "actioncache/engine/model.h"

namespace torch::jit {
struct Module;
}  // namespace torch::jit

namespace actioncache::engine {

// The contract's required attributes, by their attribute names.
struct ModelContract {
  std::string model_name;
  int action_horizon = 0;  // H
  int action_dim = 0;      // A
  int num_steps = 0;       // N
  TimeConvention time_convention = TimeConvention::kNoiseAt1;
  // (name, dtype name, shape without B) per input, in this order.
  std::vector<TensorSpec> observation_spec;
};

// Registers `contract`'s attributes on `module` with the types the
// backend reads: str, int, int, int, str, List[Tuple[str, str, List[int]]].
// InvalidArgument where H, A or N is below 1, or where LibTorch refuses
// one (an attribute of that name and another type).
absl::Status SetContractAttributes(const ModelContract& contract,
                                   torch::jit::Module& module);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_MODEL_CONTRACT_H_
