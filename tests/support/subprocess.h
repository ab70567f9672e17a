// Helpers for integration tests that start project binaries: the
// Subprocess launcher (from ac_common) and per-test temp directories.
#ifndef ACTIONCACHE_TESTS_SUPPORT_SUBPROCESS_H_
#define ACTIONCACHE_TESTS_SUPPORT_SUBPROCESS_H_

#include <string>

#include "actioncache/common/subprocess.h"

namespace actioncache::testing {

using ::actioncache::Subprocess;

// A fresh empty directory under the test temp dir.
std::string MakeTempDir(const std::string& prefix);

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_SUPPORT_SUBPROCESS_H_
