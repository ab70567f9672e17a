#include "sample_results.h"

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "actioncache/sim/task.h"

namespace actioncache::testing {
namespace {

using experiment::Measured;

// One task's 4 episodes of one seed: 100 Predicts, `hits` of them hits.
fleet::FleetSummary Part(int successes, int hits, bool cached) {
  fleet::FleetSummary s;
  s.episodes = 4;
  s.successes = successes;
  s.predicts = 100;
  s.hits = hits;
  s.lookups = cached ? s.predicts : 0;
  s.nfe = 10 * (s.predicts - hits) + hits;
  s.top1_similarity_sum = cached ? 0.9 * s.lookups : 0;
  s.hit_similarity_sum = 0.95 * hits;
  s.head_us = 30000 * (s.predicts - hits) + 5000 * hits;
  s.hit_head_us = 5000 * hits;
  s.encode_us = 10000 * s.predicts;
  s.total_us = s.encode_us + s.head_us;
  return s;
}

// `sr` successes of 4 per task (one fewer in the first task on the
// second seed); `hits` of 100 Predicts in the first task, 5 more in each
// next one; no lookups without hits.
Measured Condition(const std::string& label, int sr, int hits) {
  const size_t tasks = sim::TaskNames().size();
  const bool cached = hits > 0;
  std::vector<fleet::FleetSummary> runs(2);
  std::vector<std::vector<fleet::FleetSummary>> task_runs(tasks);
  for (size_t seed = 0; seed < runs.size(); ++seed) {
    for (size_t t = 0; t < tasks; ++t) {
      const int gap = seed == 1 && t == 0 && sr > 0 ? 1 : 0;
      task_runs[t].push_back(
          Part(sr - gap, cached ? hits + 5 * int(t) : 0, cached));
      runs[seed] += task_runs[t].back();
    }
  }
  return experiment::Combine(label, std::move(runs), task_runs);
}

}  // namespace

experiment::ExperimentResults SampleResults() {
  experiment::ExperimentResults r;
  r.options.noise_seeds = 2;
  r.options.capacities = {100, 300, 1000};
  r.prefill.episodes = 20;
  r.prefill.successes = 15;
  r.table1 = {Condition("Base NFE=10", 3, 0), Condition("Base NFE=1", 1, 0),
              Condition("ActionCache N_hit=2", 3, 60),
              Condition("ActionCache N_hit=1", 3, 50),
              Condition("ActionCache N_hit=0", 0, 50),
              Condition("ActionCache N_hit=1, near cache", 3, 50),
              Condition("ActionCache N_hit=0, near cache", 0, 50)};
  for (float t : r.options.t_hits) {
    const int hits = static_cast<int>(400 * (1 - t));
    r.t_sweep_outputs.push_back({t, Condition("outputs", 3, hits)});
    r.t_sweep_inputs.push_back({t, Condition("inputs", 2, hits - 10)});
  }
  for (int64_t c : r.options.capacities) {
    r.capacity_sweep.push_back(
        {double(c), Condition(absl::StrCat("capacity C=", c), 2, int(c / 50))});
  }
  r.capacity_sweep.push_back({double(r.options.capacity), r.table1[3]});
  for (const char* policy : {"LRU", "LFU", "FIFO", "Random", "Belady (approx.)"}) {
    for (float t : r.options.t_hits) {
      eval::ReplayResult result;
      result.lookups = 200;
      result.hits = static_cast<int64_t>(800 * (1 - t)) + policy[0] % 7;
      result.hit_similarity_sum = 0.95 * result.hits;
      r.replay.push_back({policy, t, result});
    }
  }
  r.replay_lookups = 200;
  r.replay_commits = 30;
  for (int64_t delay : {0, 16, 256}) {
    experiment::NearReplayRow row;
    row.delay = delay;
    row.result.lookups = 200;
    row.result.hits = 80 - delay / 64;
    row.vs_immediate = {delay ? 0.9 : 1.0, delay ? 0.95 : 1.0};
    r.near_replay.push_back(row);
  }
  r.seconds = 1;
  return r;
}

}  // namespace actioncache::testing
