// The experiment's reports, as Markdown and CSV tables in one directory,
// plus report.md that shows them all with the figures that
// scripts/plot_reports.py draws from the CSV files (replay, t_hit_sweep,
// capacity_sweep and table1_by_task, as .png and .svg). A "mean ± std"
// column of a table is two columns in its CSV file: "<name>" and
// "<name> std" (report::Table::ToCsv).
//
//   table1          base NFE 10 / 1, ActionCache N_hit 2 / 1 / 0, and
//                   N_hit 1 / 0 through a near cache: SR, action-head
//                   latency, speedup, hit rate, top-1 similarity
//   table1_by_task  the same rows per task (SR and hit rate over noise
//                   seeds)
//   latency         per-step latency breakdown (the paper's Table 2)
//   replay          hit rate vs T_hit per replacement policy at capacity
//                   100, from the recorded traffic (Belady approximate)
//   near_cache_replay  the live policy on that traffic with hits reaching
//                   it late (a near cache's batched reports) against at once
//   t_hit_sweep     SR and hit rate vs T_hit at N_hit = kSweepNHit, keys
//                   from encoder outputs and from encoder inputs
//   capacity_sweep  SR and hit rate vs cache size at N_hit = kSweepNHit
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

// Writes every table (.md, .csv) and report.md.
absl::Status WriteReports(const ExperimentResults& r, const std::string& dir);

}  // namespace actioncache::experiment

#endif  // ACTIONCACHE_EXPERIMENT_REPORTS_H_
