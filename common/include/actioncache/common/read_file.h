// Reads a whole file (certificates, keys, token files).
#ifndef ACTIONCACHE_COMMON_READ_FILE_H_
#define ACTIONCACHE_COMMON_READ_FILE_H_

#include <string>

#include "absl/status/statusor.h"

namespace actioncache {

// The file's bytes; INVALID_ARGUMENT if it cannot be opened.
absl::StatusOr<std::string> ReadFileToString(const std::string& path);

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_READ_FILE_H_
