// Command-line parsing shared by the project's programs: --help lists the
// program's own flags (those defined in a file ending in one of
// `suffixes`: its main.cc or *_bench.cc, and the servers' shared flags),
// not every Abseil flag linked in.
//
// Header-only; a program using it links absl::flags_parse and
// absl::flags_usage itself.
#ifndef ACTIONCACHE_COMMON_PROGRAM_FLAGS_H_
#define ACTIONCACHE_COMMON_PROGRAM_FLAGS_H_

#include <string>
#include <vector>

#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"

namespace actioncache {

// Returns the positional arguments (argv[0] first). --help lists the
// flags of the files whose path ends in one of `suffixes`.
inline std::vector<char*> ParseProgramFlags(
    int argc, char** argv, const std::string& usage,
    std::vector<std::string> suffixes = {"main.cc"}) {
  absl::SetProgramUsageMessage(usage);
  absl::FlagsUsageConfig config;
  config.contains_help_flags = [suffixes](absl::string_view path) {
    for (const std::string& suffix : suffixes) {
      if (absl::EndsWith(path, suffix)) return true;
    }
    return false;
  };
  absl::SetFlagsUsageConfig(config);
  return absl::ParseCommandLine(argc, argv);
}

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_PROGRAM_FLAGS_H_
