#include "crash_points.h"

#ifdef ACTIONCACHE_CRASH_POINTS
#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <string>

namespace actioncache::cache {
namespace {

struct Target {
  std::string name;  // empty: no crash point armed
  long pass = 1;
};

Target Armed() {
  const char* env = std::getenv("ACTIONCACHE_CRASH_AT");
  Target t;
  if (env == nullptr) return t;
  t.name = env;
  if (const size_t colon = t.name.find(':'); colon != std::string::npos) {
    t.pass = std::strtol(t.name.c_str() + colon + 1, nullptr, 10);
    t.name.resize(colon);
  }
  return t;
}

}  // namespace

void CrashPoint(const char* name) {
  static const Target target = Armed();
  static std::atomic<long> passes{0};
  if (target.name.empty() || target.name != name) return;
  if (passes.fetch_add(1) + 1 >= target.pass) raise(SIGKILL);
}

}  // namespace actioncache::cache
#endif
