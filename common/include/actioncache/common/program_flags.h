// Command-line parsing shared by the project's programs: --help lists the
// program's own flags (those defined in a file ending in `suffix`, its
// main.cc or *_bench.cc), not every Abseil flag linked in.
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

// Returns the positional arguments (argv[0] first).
inline std::vector<char*> ParseProgramFlags(int argc, char** argv,
                                            const std::string& usage,
                                            const std::string& suffix =
                                                "main.cc") {
  absl::SetProgramUsageMessage(usage);
  absl::FlagsUsageConfig config;
  config.contains_help_flags = [suffix](absl::string_view path) {
    return absl::EndsWith(path, suffix);
  };
  absl::SetFlagsUsageConfig(config);
  return absl::ParseCommandLine(argc, argv);
}

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_PROGRAM_FLAGS_H_
