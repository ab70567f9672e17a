// Arbitrary bytes as a JPEG camera frame: an image comes back only with
// a shape [H, W, 3] inside the size limit and exactly its bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "actioncache/policy_grpc/jpeg.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace pg = actioncache::policy_grpc;
  auto image = pg::DecodeJpeg(std::string(reinterpret_cast<const char*>(data), size));
  if (!image.ok()) return 0;
  const auto& s = image->shape;
  if (s.size() != 3 || s[2] != 3 || s[0] < 1 || s[1] < 1 ||
      s[0] > pg::kMaxJpegSide || s[1] > pg::kMaxJpegSide ||
      int64_t(image->data.size()) != s[0] * s[1] * 3) {
    std::abort();
  }
  return 0;
}
