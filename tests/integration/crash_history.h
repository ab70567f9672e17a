// The set checker of the cache_service crash tests: writers stage and
// commit or abort episodes, and record each outcome once the service
// acknowledged it; Verify then looks every recorded key up and counts
//   lost        acknowledged entries missing, or with another id  must be 0
//   unexpected  entries visible that must not be: of acknowledged
//               aborts, purges or evictions                       must be 0
//   partial     episodes with some but not all entries visible
//               (none of whose entries was evicted)               must be 0
// Each key is a random vector, so a read-only lookup of it finds its own
// entry at similarity ~1 or nothing close.
#ifndef ACTIONCACHE_TESTS_INTEGRATION_CRASH_HISTORY_H_
#define ACTIONCACHE_TESTS_INTEGRATION_CRASH_HISTORY_H_

#include <atomic>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/cache/cache.h"
#include "actioncache/common/splitmix64.h"
#include "cache_service_process.h"

namespace actioncache::testing {

inline constexpr char kCrashNs[] = "crash";
inline constexpr char kCrashFp[] = "fp-crash";
inline constexpr int kCrashDim = 64;

enum class Fate { kInFlight, kCommitted, kAborted, kPurged };

struct EpisodeLog {
  std::vector<std::vector<float>> keys;
  std::vector<cache::EntryId> ids;  // from the acknowledged Commit
  std::vector<bool> evicted;        // by an acknowledged eviction
  Fate fate = Fate::kInFlight;
};

// Thread-safety: all members guarded by mu.
struct History {
  absl::Mutex mu;
  std::map<std::string, EpisodeLog> episodes ABSL_GUARDED_BY(mu);
};

struct Check {
  int lost = 0, unexpected = 0, partial = 0, committed = 0, in_flight_landed = 0;
  int Errors() const { return lost + unexpected + partial; }
};

// The "crash" namespace (kCrashDim keys, values of 4), large enough that
// commits never evict; a no-op if it exists.
void CreateCrashNamespace(cache::Cache& cache);

// Runs episodes of 2 to 5 steps until `stop` or until a call fails (the
// service died); a third of them are aborted.
void Writer(cache::Cache& cache, int round, int w, History& h,
            std::atomic<bool>& stop);

// Per key of `log`, the id of the entry a lookup finds for it, if any.
std::vector<std::optional<cache::EntryId>> Visible(cache::Cache& cache,
                                                   const EpisodeLog& log);

// Looks up every recorded key (see the top of this file).
Check Verify(cache::Cache& cache, History& h);

// Starts `service` with ACTIONCACHE_CRASH_AT=`armed` ("POINT:N") in its
// environment (crash_points.h).
absl::Status StartArmed(CacheServiceProcess& service, const std::string& armed);

// "commit.before_sync" -> "commit_before_sync", for test names.
std::string CrashPointName(const ::testing::TestParamInfo<const char*>& info);

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_CRASH_HISTORY_H_
