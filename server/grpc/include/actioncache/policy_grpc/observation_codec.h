// actioncache.v1.Observation -> engine::Observation: wire checks (dtype,
// shape, byte count) before the engine's spec validation.
#ifndef ACTIONCACHE_POLICY_GRPC_OBSERVATION_CODEC_H_
#define ACTIONCACHE_POLICY_GRPC_OBSERVATION_CODEC_H_

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"
#include "actioncache/v1/policy_service.pb.h"

namespace actioncache::policy_grpc {

absl::StatusOr<engine::Observation> DecodeObservation(
    const v1::Observation& proto);
void EncodeObservation(const engine::Observation& obs, v1::Observation* out);

absl::StatusOr<engine::DType> FromProto(v1::DType dtype);
v1::DType ToProto(engine::DType dtype);

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_OBSERVATION_CODEC_H_
