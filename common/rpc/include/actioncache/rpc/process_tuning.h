// Process-wide settings the servers take at start-up, before any thread.
//
// Abseil's mutex deadlock detection is on in Debian's libabsl: every lock
// acquisition records an edge in a global lock graph. gRPC's own locks are
// absl::Mutex too, so under load the graph costs about 15% of the cache
// service's CPU (bench/cache_lookup_bench --clients). The servers turn it
// off unless --mutex_deadlock_detection is given; the tests keep it on.
#ifndef ACTIONCACHE_RPC_PROCESS_TUNING_H_
#define ACTIONCACHE_RPC_PROCESS_TUNING_H_

namespace actioncache::rpc {

// Applies --mutex_deadlock_detection. Call once from main, after parsing
// flags and before starting threads.
void TuneServerProcess();

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_PROCESS_TUNING_H_
