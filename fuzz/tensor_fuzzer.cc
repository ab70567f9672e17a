// actioncache.v1.Tensor from arbitrary bytes through the wire checks and
// the float32 decoder: never a crash, and a decoded tensor always holds
// exactly its shape's elements.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "actioncache/rpc/tensor_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  actioncache::v1::Tensor tensor;
  if (!tensor.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto count = actioncache::rpc::CheckTensor("t", tensor);
  auto floats = actioncache::rpc::DecodeFloat32("t", tensor);
  if (floats.ok() && (!count.ok() || int64_t(floats->size()) != *count)) {
    std::abort();  // decoded what the wire check refused, or miscounted
  }
  const int64_t shape[] = {4};
  (void)actioncache::rpc::DecodeFloat32("t", tensor, shape);
  return 0;
}
