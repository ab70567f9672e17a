#include "actioncache/rpc/tensor_codec.h"

#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace actioncache::rpc {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "tensor bytes are little-endian on the wire");

size_t DTypeSize(v1::DType dtype) {
  switch (dtype) {
    case v1::DTYPE_FLOAT32:
    case v1::DTYPE_INT32: return 4;
    case v1::DTYPE_FLOAT16:
    case v1::DTYPE_BFLOAT16: return 2;
    case v1::DTYPE_FLOAT64:
    case v1::DTYPE_INT64: return 8;
    case v1::DTYPE_UINT8:
    case v1::DTYPE_BOOL: return 1;
    default: return 0;
  }
}

absl::StatusOr<int64_t> CheckTensor(absl::string_view field,
                                    const v1::Tensor& t) {
  const size_t elem = DTypeSize(t.dtype());
  if (elem == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": dtype is unspecified or unknown"));
  }
  int64_t n = 1;
  for (int64_t dim : t.shape()) {
    if (dim < 1 || n > std::numeric_limits<int64_t>::max() / dim) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": every dimension must be >= 1"));
    }
    n *= dim;
  }
  // Compared by division: n * elem can wrap around (shape [2^62] of
  // float32 would "need" 0 bytes).
  if (t.data().size() % elem != 0 ||
      static_cast<uint64_t>(n) != t.data().size() / elem) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": shape [", absl::StrJoin(t.shape(), ", "), "] needs ",
        static_cast<size_t>(n) * elem, " bytes, data has ", t.data().size()));
  }
  return n;
}

absl::StatusOr<std::vector<float>> DecodeFloat32(absl::string_view field,
                                                 const v1::Tensor& t) {
  if (t.dtype() != v1::DTYPE_FLOAT32) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": dtype must be FLOAT32"));
  }
  absl::StatusOr<int64_t> n = CheckTensor(field, t);
  if (!n.ok()) return n.status();
  std::vector<float> out(*n);
  std::memcpy(out.data(), t.data().data(), t.data().size());
  return out;
}

absl::StatusOr<std::vector<float>> DecodeFloat32(
    absl::string_view field, const v1::Tensor& t,
    absl::Span<const int64_t> shape) {
  if (!std::equal(t.shape().begin(), t.shape().end(), shape.begin(),
                  shape.end())) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": shape must be [", absl::StrJoin(shape, ", "), "], got [",
        absl::StrJoin(t.shape(), ", "), "]"));
  }
  return DecodeFloat32(field, t);
}

void EncodeFloat32(absl::Span<const float> values,
                   absl::Span<const int64_t> shape, v1::Tensor* out) {
  out->set_dtype(v1::DTYPE_FLOAT32);
  out->mutable_shape()->Assign(shape.begin(), shape.end());
  out->set_data(values.data(), values.size() * sizeof(float));
}

}  // namespace actioncache::rpc
