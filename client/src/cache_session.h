// A scripted fleet session against any cache::Cache: synthetic robots run
// episodes of a few tasks, look up each step's key, stage the misses, and
// commit on success or abort on failure. It exercises every cache call
// and prints how the hit rate grows as successful episodes populate the
// cache.
#ifndef ACTIONCACHE_CLIENT_CACHE_SESSION_H_
#define ACTIONCACHE_CLIENT_CACHE_SESSION_H_

#include <cstdint>
#include <ostream>
#include <string>

#include "absl/status/status.h"
#include "actioncache/cache/cache.h"

namespace actioncache::client {

struct SessionOptions {
  std::string ns = "session";
  int episodes = 60;
  int steps = 20;          // control steps per episode
  int tasks = 3;
  int key_dim = 500;       // d
  int layouts = 6;             // layouts per task
  double layout_spread = 0.7;  // layout offset relative to the key norm
  double noise = 0.1;          // per-step noise relative to the key norm
  double success_rate = 0.8;
  float t_hit = 0.85f;
  int64_t capacity = 3000;
  uint64_t seed = 1;
  int report_every = 10;   // episodes per table row
};

absl::Status RunSession(cache::Cache& cache, const SessionOptions& options,
                        std::ostream& out);

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_CACHE_SESSION_H_
