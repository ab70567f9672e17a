// PNG encoding of an Image: 8-bit truecolour (colour type 2), no
// interlace, filter type 0 on every row, one zlib-compressed IDAT chunk.
// Charts are flat colours, so unfiltered rows already compress well.
//
//   RETURN_IF_ERROR(report::WritePng("hit_rate.png", image));
//
// Thread-safety: pure functions (WritePng touches only its path).
#ifndef ACTIONCACHE_REPORT_PNG_H_
#define ACTIONCACHE_REPORT_PNG_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/report/image.h"

namespace actioncache::report {

// The PNG file's bytes. InvalidArgument for an empty image (PNG needs
// width and height >= 1).
absl::StatusOr<std::string> EncodePng(const Image& image);

// EncodePng, then WriteFile.
absl::Status WritePng(const std::string& path, const Image& image);

}  // namespace actioncache::report

#endif  // ACTIONCACHE_REPORT_PNG_H_
