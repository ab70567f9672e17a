// Conversions between actioncache.v1.Tensor and C++ float buffers.
//
// Decoding checks the wire invariants before anything is copied: a known
// dtype, dimensions >= 1, and data of exactly prod(shape) * size(dtype)
// bytes. Finiteness and semantic shape checks belong to the consumer.
#ifndef ACTIONCACHE_RPC_TENSOR_CODEC_H_
#define ACTIONCACHE_RPC_TENSOR_CODEC_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "actioncache/v1/tensor.pb.h"

namespace actioncache::rpc {

// Bytes per element; 0 for DTYPE_UNSPECIFIED or unknown values.
size_t DTypeSize(v1::DType dtype);

// Checks dtype, shape and byte count; returns the element count.
absl::StatusOr<int64_t> CheckTensor(absl::string_view field,
                                    const v1::Tensor& tensor);

// A FLOAT32 tensor of any shape as floats. INVALID_ARGUMENT for any other
// dtype or an inconsistent tensor.
absl::StatusOr<std::vector<float>> DecodeFloat32(absl::string_view field,
                                                 const v1::Tensor& tensor);
// Like DecodeFloat32, and the shape must equal `shape`.
absl::StatusOr<std::vector<float>> DecodeFloat32(
    absl::string_view field, const v1::Tensor& tensor,
    absl::Span<const int64_t> shape);

void EncodeFloat32(absl::Span<const float> values,
                   absl::Span<const int64_t> shape, v1::Tensor* out);

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_TENSOR_CODEC_H_
