#include "support/subprocess.h"

#include <stdlib.h>

#include <gtest/gtest.h>

namespace actioncache::testing {

std::string MakeTempDir(const std::string& prefix) {
  std::string tmpl = ::testing::TempDir() + "/" + prefix + "XXXXXX";
  char* dir = mkdtemp(tmpl.data());
  return dir ? std::string(dir) : std::string();
}

}  // namespace actioncache::testing
