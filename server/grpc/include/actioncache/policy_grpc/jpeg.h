// JPEG camera frames -> uint8 [H, W, 3] host tensors (libjpeg-turbo).
#ifndef ACTIONCACHE_POLICY_GRPC_JPEG_H_
#define ACTIONCACHE_POLICY_GRPC_JPEG_H_

#include <string>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"

namespace actioncache::policy_grpc {

// Largest width or height accepted, so a tiny file cannot claim a huge
// image (decompression bomb).
inline constexpr int kMaxJpegSide = 4096;

// INVALID_ARGUMENT for anything that is not a baseline or progressive
// JPEG of at most kMaxJpegSide pixels a side.
absl::StatusOr<engine::HostTensor> DecodeJpeg(const std::string& bytes);

// Baseline JPEG of an RGB uint8 [H, W, 3] tensor (for clients and tests).
absl::StatusOr<std::string> EncodeJpeg(const engine::HostTensor& rgb,
                                       int quality = 90);

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_JPEG_H_
