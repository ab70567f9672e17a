// Start here for the fleet: K simulated SO-101 robots running episodes
// concurrently against a real policy_server over gRPC, tasks round-robin,
// each episode ended with EndEpisode(success or failure) so the cache's
// commit-on-success is exercised for real.
//
// A robot observes, calls Predict, executes the first `execute_steps` of
// the returned chunk (receding horizon), and repeats until the task ends.
//
// Thread-safety: RunFleet is reentrant; it owns its robot threads.
#ifndef ACTIONCACHE_FLEET_FLEET_H_
#define ACTIONCACHE_FLEET_FLEET_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace actioncache::fleet {

// How each Predict uses the cache (policy_server's PredictOptions; the
// noise seed is FleetOptions::noise_seed). Unset values take the server's
// defaults.
struct PredictSettings {
  bool bypass_cache = false;     // no lookup, no staging (full NFE)
  bool read_only_cache = false;  // look up, never stage
  std::optional<float> t_hit;    // hit threshold, in (0, 1]
  std::optional<int> n_hit;      // denoising steps after a hit
};

struct FleetOptions {
  std::string policy_target = "127.0.0.1:50051";
  int robots = 8;                 // K
  int episodes = 24;              // in total, over all robots
  std::vector<std::string> tasks = {"press_button", "pick_place", "drawer"};
  uint64_t first_seed = 1000;     // layouts first_seed, first_seed + 1, ...
  int execute_steps = 5;          // of each H-step chunk
  PredictSettings predict;        // bypass, read-only, T_hit, N_hit
  uint64_t noise_seed = 0;        // 0: fresh noise per call
  std::string run_id = "fleet";   // prefix of episode ids
  // Nice value of the robot threads (0: unchanged). Real robots are other
  // machines; when simulated ones share the servers' cores, a positive
  // value keeps their rendering from delaying the servers' threads.
  int robot_nice = 0;
};

struct EpisodeResult {
  std::string task;
  uint64_t seed = 0;
  bool success = false;
  std::string reason;
  int steps = 0, predicts = 0, hits = 0, fallbacks = 0;
  int lookups = 0;  // Predicts that searched the cache
  int64_t nfe = 0;
  double hit_similarity_sum = 0;
  double top1_similarity_sum = 0;  // over lookups, hit or not
  // Sums over the episode's Predicts, microseconds.
  int64_t encode_us = 0, projection_us = 0, lookup_us = 0, head_us = 0,
          total_us = 0;
  // The same over its hits only (the hit path).
  int64_t hit_projection_us = 0, hit_lookup_us = 0, hit_head_us = 0;
};

struct FleetSummary {
  int episodes = 0, successes = 0;
  int64_t predicts = 0, hits = 0, fallbacks = 0, nfe = 0, lookups = 0;
  double hit_similarity_sum = 0, top1_similarity_sum = 0;
  int64_t encode_us = 0, projection_us = 0, lookup_us = 0, head_us = 0,
          total_us = 0;
  int64_t hit_projection_us = 0, hit_lookup_us = 0, hit_head_us = 0;
  // Pools another summary's counts and sums into this one.
  FleetSummary& operator+=(const FleetSummary& other);
  double success_rate() const;
  double hit_rate() const;
  double mean_hit_similarity() const;
  double mean_top1_similarity() const;  // over lookups
  double mean_nfe() const;
  double mean_head_us() const;  // per Predict
  double mean_total_us() const;
  // Action head plus key projection and lookup, per hit.
  double mean_hit_path_us() const;
};

absl::StatusOr<std::vector<EpisodeResult>> RunFleet(const FleetOptions& options);
FleetSummary Summarise(const std::vector<EpisodeResult>& episodes,
                       const std::string& task = "");

}  // namespace actioncache::fleet

#endif  // ACTIONCACHE_FLEET_FLEET_H_
