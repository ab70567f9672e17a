// The servers' --log_level: one of spdlog's level names, refused otherwise
// (spdlog alone would read an unknown name as "off").
#ifndef ACTIONCACHE_RPC_LOG_LEVEL_H_
#define ACTIONCACHE_RPC_LOG_LEVEL_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace actioncache::rpc {

// Sets the default logger's level from "trace", "debug", "info", "warn",
// "error", "critical" or "off"; INVALID_ARGUMENT for any other name.
absl::Status SetLogLevel(absl::string_view name);

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_LOG_LEVEL_H_
