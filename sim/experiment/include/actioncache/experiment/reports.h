// The experiment's reports, as Markdown and CSV tables and PNG plots in
// one directory, plus report.md that shows them all:
//
//   table1          base NFE 10 / 1, ActionCache N_hit 2 / 1 / 0, and
//                   N_hit 1 / 0 through a near cache: SR, action-head
//                   latency, speedup, hit rate, top-1 similarity
//   table1_by_task  the same rows per task
//   latency         per-step latency breakdown (the paper's Table 2)
//   replay          hit rate vs T_hit per replacement policy at capacity
//                   100, from the recorded traffic (Belady approximate)
//   near_cache_replay  the live policy on that traffic with hits reaching
//                   it late (a near cache's batched reports) against at once
//   t_hit_sweep     SR and hit rate vs T_hit, keys from encoder outputs
//                   and from encoder inputs
//   capacity_sweep  SR and hit rate vs cache size
//
// Thread-safety: pure functions of the results.
#ifndef ACTIONCACHE_EXPERIMENT_REPORTS_H_
#define ACTIONCACHE_EXPERIMENT_REPORTS_H_

#include <string>

#include "absl/status/status.h"
#include "actioncache/experiment/protocol.h"
#include "actioncache/report/table.h"

namespace actioncache::experiment {

report::Table Table1(const ExperimentResults& r);
report::Table Table1ByTask(const ExperimentResults& r);
report::Table LatencyTable(const ExperimentResults& r);
report::Table ReplayTable(const ExperimentResults& r);
report::Table NearReplayTable(const ExperimentResults& r);
report::Table SweepTable(const ExperimentResults& r);
report::Table CapacityTable(const ExperimentResults& r);

// Writes every table (.md, .csv), every plot (.png) and report.md.
absl::Status WriteReports(const ExperimentResults& r, const std::string& dir);

}  // namespace actioncache::experiment

#endif  // ACTIONCACHE_EXPERIMENT_REPORTS_H_
