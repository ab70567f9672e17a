// Crash points for the store's crash tests: AC_CRASH_POINT("commit.before_sync")
// kills the process with SIGKILL when the environment variable
// ACTIONCACHE_CRASH_AT names that point ("NAME", or "NAME:N" for its N-th
// pass). Compiled in only with ACTIONCACHE_CRASH_POINTS (builds with tests;
// scripts/build.sh, not the container images), and a no-op otherwise.
//
// Points: commit.before_write, commit.before_sync, commit.after_sync,
// outcome.before_sync, outcome.after_sync, evict.before_sync,
// purge.before_sync, checkpoint.before_sync.
//
// Thread-safety: safe from any thread.
#ifndef ACTIONCACHE_CACHE_SRC_CRASH_POINTS_H_
#define ACTIONCACHE_CACHE_SRC_CRASH_POINTS_H_

namespace actioncache::cache {

#ifdef ACTIONCACHE_CRASH_POINTS
void CrashPoint(const char* name);
#define AC_CRASH_POINT(name) ::actioncache::cache::CrashPoint(name)
#else
#define AC_CRASH_POINT(name) \
  do {                       \
  } while (0)
#endif

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_CRASH_POINTS_H_
