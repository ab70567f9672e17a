// Start here for the evaluation. The paper's protocol on the simulated
// fleet, through the real services:
//
//   1. prefill: robots run prefill layouts at full NFE with T_hit = 1 (no
//      hit is possible), so successful episodes commit the policy's own
//      chunks to the cache;
//   2. evaluate: the same robots run disjoint layouts under each condition
//      (base NFE 10 and 1, ActionCache N_hit 2/1/0, T_hit sweeps, keys
//      from encoder inputs, cache sizes), read-only so every condition and
//      noise seed sees the same cache; mean and std over noise seeds;
//   3. replay the recorded online traffic (prefill lookups and commits)
//      offline at capacity 100 under each replacement policy.
//
// Thread-safety: RunExperiment is called from one thread.
#ifndef ACTIONCACHE_EXPERIMENT_PROTOCOL_H_
#define ACTIONCACHE_EXPERIMENT_PROTOCOL_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/eval/trace_replay.h"
#include "actioncache/fleet/fleet.h"

namespace actioncache::experiment {

struct ExperimentOptions {
  std::string bin_dir = "build";   // build tree with both service binaries
  std::string model;               // TorchScript policy (keys from outputs)
  std::string inputs_model;        // same weights, keys from inputs ("": skip)
  std::string work_dir = "eval_work";
  int robots = 8;                  // K
  int execute_steps = 5;
  // The simulated robots share the servers' cores here; real robots are
  // other machines. Their threads run at this nice value so the servers'
  // latencies are the servers' own (FleetOptions::robot_nice).
  int robot_nice = 10;
  int prefill_episodes = 150;
  uint64_t prefill_seed = 0;       // layouts prefill_seed ...
  int eval_episodes = 60;          // per condition and noise seed
  uint64_t eval_seed = 100000;     // layouts eval_seed ... (disjoint)
  int noise_seeds = 3;
  float t_hit = 0.85f;             // T_hit of the Table 1 rows
  std::vector<float> t_hits = {0.80f, 0.85f, 0.90f, 0.95f};
  int64_t capacity = 3000;         // live cache capacity C
  std::string policy = "lfu";      // live replacement policy
  std::vector<int64_t> capacities = {100, 300, 1000};  // cache-size sweep
  int64_t replay_capacity = 100;
  int threads = 1;                 // LibTorch threads per policy_server
  // policy_server --blas_threads: 1, as the servers share two cores with
  // each other and the simulated robots.
  int blas_threads = 1;
  // policy_server --prefetch_head, for the same reason.
  bool prefetch_head = true;
  // Table 1 also measures N_hit = 1 and 0 through a second policy server
  // whose lookups a near cache answers (--cache_mode=near, without
  // --prefetch_head), beside the main server's lookups over gRPC, in the
  // same run.
  bool near_cache_rows = true;
};

// N_hit of the T_hit and capacity sweeps.
inline constexpr int kSweepNHit = 1;

// Success and hit rate: mean and sample standard deviation over runs.
struct Rates {
  double sr_mean = 0, sr_std = 0, hit_mean = 0, hit_std = 0;
};
Rates RatesOf(const std::vector<fleet::FleetSummary>& runs);

// One condition measured over several noise seeds.
struct Measured : Rates {
  std::string label;
  std::vector<fleet::FleetSummary> runs;  // one per noise seed
  fleet::FleetSummary pooled;             // all runs together
  std::vector<fleet::FleetSummary> by_task;  // pooled, per task
  std::vector<Rates> by_task_rates;          // per task, over noise seeds
};

struct SweepPoint {
  double x = 0;  // T_hit or capacity
  Measured m;
};

struct ReplayRow {
  std::string policy;
  float t_hit = 0;
  eval::ReplayResult result;
};

// The same replay with hits reaching the replacement policy `delay` trace
// events late, as a near cache's batched reports make them, against the
// replay with every hit at once.
struct NearReplayRow {
  int64_t delay = 0;
  eval::ReplayResult result;
  eval::ReplayAgreement vs_immediate;
};

struct ExperimentResults {
  ExperimentOptions options;
  fleet::FleetSummary prefill;        // the outputs-key prefill
  // NFE 10, NFE 1, N_hit 2, 1, 0, then (near_cache_rows) N_hit 1, 0
  // through the near cache.
  std::vector<Measured> table1;
  std::vector<SweepPoint> t_sweep_outputs, t_sweep_inputs;  // N_hit = 1
  std::vector<SweepPoint> capacity_sweep;                   // at options.t_hit
  std::vector<ReplayRow> replay;      // at options.replay_capacity
  int64_t replay_lookups = 0, replay_commits = 0;
  // The live policy at options.t_hit and replay_capacity; the first row
  // has delay 0.
  std::vector<NearReplayRow> near_replay;
  double seconds = 0;
};

absl::StatusOr<ExperimentResults> RunExperiment(const ExperimentOptions& o,
                                                std::ostream& log);

// The runs pooled, with the mean and sample standard deviation of their
// success and hit rates; `task_runs[t]` holds task t's part of each run.
Measured Combine(std::string label, std::vector<fleet::FleetSummary> runs,
                 const std::vector<std::vector<fleet::FleetSummary>>& task_runs);

}  // namespace actioncache::experiment

#endif  // ACTIONCACHE_EXPERIMENT_PROTOCOL_H_
