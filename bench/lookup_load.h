// Concurrent lookup clients against a cache_service on 127.0.0.1, for the
// benchmarks: each client has its own TCP connection (as separate robots
// have) and one call in flight, issued again as soon as it returns.
//
// kSync clients are one thread each, blocked in the RemoteCache client
// (what a policy server does). kCallback clients use gRPC's callback API:
// the next call is issued from the last one's completion, so no thread of
// ours wakes per call. Both send the same requests.
#ifndef ACTIONCACHE_BENCH_LOOKUP_LOAD_H_
#define ACTIONCACHE_BENCH_LOOKUP_LOAD_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/time/time.h"

namespace actioncache::bench {

enum class ClientApi { kSync, kCallback };

struct LoadOptions {
  int port = 0;
  int clients = 8;
  ClientApi api = ClientApi::kSync;
  absl::Duration duration = absl::Seconds(5);
  std::string ns;
  std::string fingerprint;
  int key_dim = 0;
  // Each call's keys (batch * key_dim floats), used in turn; a call with
  // more than one key is a LookupBatch.
  std::vector<std::vector<float>> calls;
};

struct LoadResult {
  std::vector<double> latency_us;  // one per completed call
  int64_t errors = 0;
  double process_cpu_s = 0;  // this process's CPU time during the run
  double client_cpu_s = -1;  // the client threads' share (kSync only)
};

// Not thread-safe against itself: one load at a time per process.
LoadResult RunLookupLoad(const LoadOptions& options);

}  // namespace actioncache::bench

#endif  // ACTIONCACHE_BENCH_LOOKUP_LOAD_H_
