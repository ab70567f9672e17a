// actioncache.v1.Observation from arbitrary bytes through the policy
// server's decoding (raw tensors and JPEG images) and the engine's spec
// check, for a model of state float32 [4] and camera uint8 [8, 8, 3].
#include <cstddef>
#include <cstdint>

#include "actioncache/engine/model.h"
#include "actioncache/policy_grpc/observation_codec.h"

namespace {

actioncache::engine::ModelInfo Spec() {
  using actioncache::engine::DType;
  actioncache::engine::ModelInfo info;
  info.model_name = "fuzz";
  info.action_horizon = 2;
  info.action_dim = 2;
  info.num_steps = 10;
  info.observation_spec = {{"state", DType::kFloat32, {4}},
                           {"camera", DType::kUInt8, {8, 8, 3}}};
  return info;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const actioncache::engine::ModelInfo info = Spec();
  actioncache::v1::Observation proto;
  if (!proto.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto obs = actioncache::policy_grpc::DecodeObservation(proto);
  if (!obs.ok()) return 0;
  (void)actioncache::engine::ValidateObservation(info, *obs);
  return 0;
}
