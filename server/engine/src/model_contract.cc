// The model contract's metadata attributes, set on a C++-built module.
#include "actioncache/engine/model_contract.h"

#include <torch/script.h>

#include "absl/strings/str_cat.h"

namespace actioncache::engine {
namespace {

// List[Tuple[str, str, List[int]]], the type ReadInfo reads.
c10::TypePtr ObservationSpecType() {
  return c10::ListType::create(c10::TupleType::create(
      {c10::StringType::get(), c10::StringType::get(),
       c10::ListType::ofInts()}));
}

c10::impl::GenericList ObservationSpecValue(
    const std::vector<TensorSpec>& specs, const c10::TypePtr& type) {
  c10::impl::GenericList list(type->expectRef<c10::ListType>().getElementType());
  for (const TensorSpec& s : specs) {
    list.push_back(c10::ivalue::Tuple::create(
        {s.name, std::string(DTypeName(s.dtype)), c10::List<int64_t>(s.shape)}));
  }
  return list;
}

}  // namespace

absl::Status SetContractAttributes(const ModelContract& c,
                                   torch::jit::Module& m) {
  if (c.action_horizon < 1 || c.action_dim < 1 || c.num_steps < 1) {
    return absl::InvalidArgumentError(
        "action_horizon, action_dim and num_steps must be >= 1");
  }
  try {
    m.register_attribute("model_name", c10::StringType::get(), c.model_name);
    m.register_attribute("action_horizon", c10::IntType::get(),
                         int64_t{c.action_horizon});
    m.register_attribute("action_dim", c10::IntType::get(),
                         int64_t{c.action_dim});
    m.register_attribute("num_steps", c10::IntType::get(),
                         int64_t{c.num_steps});
    m.register_attribute("time_convention", c10::StringType::get(),
                         std::string(TimeConventionName(c.time_convention)));
    const c10::TypePtr spec_type = ObservationSpecType();
    m.register_attribute("observation_spec", spec_type,
                         ObservationSpecValue(c.observation_spec, spec_type));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot set the contract attributes: ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace actioncache::engine
