#include "actioncache/rpc/log_level.h"

#include <spdlog/spdlog.h>

#include <string>

#include "absl/strings/str_cat.h"

namespace actioncache::rpc {

absl::Status SetLogLevel(absl::string_view name) {
  const spdlog::level::level_enum level =
      spdlog::level::from_str(std::string(name));
  if (level == spdlog::level::off && name != "off") {
    return absl::InvalidArgumentError(absl::StrCat(
        "--log_level=", name,
        ": not one of trace, debug, info, warn, error, critical, off"));
  }
  spdlog::set_level(level);
  return absl::OkStatus();
}

}  // namespace actioncache::rpc
