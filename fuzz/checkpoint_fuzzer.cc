// Arbitrary bytes as a replacement-policy checkpoint blob: decoding never
// crashes, and what decodes encodes back to a blob that decodes the same.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "checkpoint_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace c = actioncache::cache;
  auto decoded =
      c::DecodeCheckpoint(std::string(reinterpret_cast<const char*>(data), size));
  if (!decoded.ok()) return 0;
  auto again = c::DecodeCheckpoint(c::EncodeCheckpoint(*decoded));
  if (!again.ok() || again->records != decoded->records ||
      again->hits != decoded->hits || again->misses != decoded->misses) {
    std::abort();
  }
  return 0;
}
