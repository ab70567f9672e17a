// Arbitrary bytes as a recorded query trace (ReadTrace reads a file, so
// each input is written to one per process first).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "actioncache/cache/trace.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path =
      "/tmp/actioncache_trace_fuzzer." + std::to_string(getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  (void)actioncache::cache::ReadTrace(path);
  return 0;
}
