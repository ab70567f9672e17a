#include "actioncache/policy_grpc/observation_codec.h"

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/policy_grpc/jpeg.h"
#include "actioncache/rpc/tensor_codec.h"

namespace actioncache::policy_grpc {

absl::StatusOr<engine::DType> FromProto(v1::DType d) {
  switch (d) {
    case v1::DTYPE_FLOAT32: return engine::DType::kFloat32;
    case v1::DTYPE_FLOAT16: return engine::DType::kFloat16;
    case v1::DTYPE_BFLOAT16: return engine::DType::kBFloat16;
    case v1::DTYPE_FLOAT64: return engine::DType::kFloat64;
    case v1::DTYPE_UINT8: return engine::DType::kUInt8;
    case v1::DTYPE_INT32: return engine::DType::kInt32;
    case v1::DTYPE_INT64: return engine::DType::kInt64;
    case v1::DTYPE_BOOL: return engine::DType::kBool;
    default: return absl::InvalidArgumentError("unknown dtype");
  }
}

v1::DType ToProto(engine::DType d) {
  switch (d) {
    case engine::DType::kFloat32: return v1::DTYPE_FLOAT32;
    case engine::DType::kFloat16: return v1::DTYPE_FLOAT16;
    case engine::DType::kBFloat16: return v1::DTYPE_BFLOAT16;
    case engine::DType::kFloat64: return v1::DTYPE_FLOAT64;
    case engine::DType::kUInt8: return v1::DTYPE_UINT8;
    case engine::DType::kInt32: return v1::DTYPE_INT32;
    case engine::DType::kInt64: return v1::DTYPE_INT64;
    case engine::DType::kBool: return v1::DTYPE_BOOL;
  }
  return v1::DTYPE_UNSPECIFIED;
}

absl::StatusOr<engine::Observation> DecodeObservation(
    const v1::Observation& proto) {
  engine::Observation obs;
  obs.instruction = proto.instruction();
  for (const auto& [name, t] : proto.tensors()) {
    const std::string field = absl::StrCat("observation '", name, "'");
    RETURN_IF_ERROR(rpc::CheckTensor(field, t).status());
    engine::HostTensor host;
    ASSIGN_OR_RETURN(host.dtype, FromProto(t.dtype()));
    host.shape.assign(t.shape().begin(), t.shape().end());
    host.data = t.data();
    obs.tensors.emplace(name, std::move(host));
  }
  for (const auto& [name, jpeg] : proto.jpeg_images()) {
    if (obs.tensors.count(name)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "observation '", name, "' is sent both raw and as JPEG"));
    }
    ASSIGN_OR_RETURN(engine::HostTensor image, DecodeJpeg(jpeg));
    obs.tensors.emplace(name, std::move(image));
  }
  return obs;
}

void EncodeObservation(const engine::Observation& obs, v1::Observation* out) {
  out->set_instruction(obs.instruction);
  for (const auto& [name, t] : obs.tensors) {
    v1::Tensor& p = (*out->mutable_tensors())[name];
    p.set_dtype(ToProto(t.dtype));
    p.mutable_shape()->Assign(t.shape.begin(), t.shape.end());
    p.set_data(t.data);
  }
}

}  // namespace actioncache::policy_grpc
