// Plots and the report files (reports.h).
#include "actioncache/experiment/reports.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/report/plot.h"
#include "actioncache/sim/task.h"

namespace actioncache::experiment {
namespace {

using report::LinePlot;
using report::Series;

Series SweepSeries(const std::string& name, const std::vector<SweepPoint>& ps,
                   bool success) {
  Series s{name, {}, {}};
  for (const SweepPoint& p : ps) {
    s.x.push_back(p.x);
    s.y.push_back(100 * (success ? p.m.sr_mean : p.m.hit_mean));
  }
  return s;
}

LinePlot Percent(std::string title, std::string x_label) {
  LinePlot p;
  p.title = std::move(title);
  p.x_label = std::move(x_label);
  p.y_label = "%";
  p.y_min = 0;
  p.y_max = 100;
  return p;
}

report::BarChart TaskBars(const ExperimentResults& r);

absl::Status Plots(const ExperimentResults& r, const std::string& dir) {
  LinePlot replay = Percent("Hit rate vs T_hit at C = 100 (trace replay)", "T_hit");
  for (const ReplayRow& row : r.replay) {
    if (replay.series.empty() || replay.series.back().name != row.policy) {
      replay.series.push_back({row.policy, {}, {}});
    }
    replay.series.back().x.push_back(row.t_hit);
    replay.series.back().y.push_back(100 * row.result.hit_rate());
  }
  RETURN_IF_ERROR(report::WritePlotPng(dir + "/replay.png", replay));
  LinePlot sweep = Percent("SR and hit rate vs T_hit (N_hit = 1)", "T_hit");
  sweep.series = {SweepSeries("SR, output keys", r.t_sweep_outputs, true),
                  SweepSeries("hit rate, output keys", r.t_sweep_outputs, false)};
  if (!r.t_sweep_inputs.empty()) {
    sweep.series.push_back(SweepSeries("SR, input keys", r.t_sweep_inputs, true));
    sweep.series.push_back(
        SweepSeries("hit rate, input keys", r.t_sweep_inputs, false));
  }
  RETURN_IF_ERROR(report::WritePlotPng(dir + "/t_hit_sweep.png", sweep));
  LinePlot cap = Percent(absl::StrFormat("SR and hit rate vs cache size "
                                         "(T_hit = %.2f, N_hit = 1)",
                                         r.options.t_hit),
                         "capacity C");
  cap.x_log = true;
  cap.series = {SweepSeries("SR", r.capacity_sweep, true),
                SweepSeries("hit rate", r.capacity_sweep, false)};
  RETURN_IF_ERROR(report::WritePlotPng(dir + "/capacity_sweep.png", cap));
  return report::WriteBarChartPng(dir + "/table1_by_task.png", TaskBars(r));
}

// Success rate of each Table 1 row, one bar per task.
report::BarChart TaskBars(const ExperimentResults& r) {
  report::BarChart bars;
  bars.title = "Success rate per task";
  bars.y_label = "SR %";
  bars.y_min = 0;
  bars.y_max = 100;
  const std::vector<std::string> tasks = sim::TaskNames();
  for (size_t t = 0; t < tasks.size(); ++t) bars.series.push_back({tasks[t], {}});
  for (const Measured& m : r.table1) {
    bars.categories.push_back(m.label);
    for (size_t t = 0; t < tasks.size() && t < m.by_task.size(); ++t) {
      bars.series[t].values.push_back(100 * m.by_task[t].success_rate());
    }
  }
  return bars;
}

absl::Status WriteTable(const std::string& dir, const std::string& name,
                        const report::Table& t, std::string& md) {
  RETURN_IF_ERROR(report::WriteFile(dir + "/" + name + ".md", t.ToMarkdown()));
  RETURN_IF_ERROR(report::WriteFile(dir + "/" + name + ".csv", t.ToCsv()));
  absl::StrAppend(&md, t.ToMarkdown(), "\n");
  return absl::OkStatus();
}

std::string Setup(const ExperimentResults& r) {
  const ExperimentOptions& o = r.options;
  return absl::StrFormat(
      "K = %d robots, %d prefill episodes (layouts from seed %d, T_hit = 1, "
      "%d succeeded and committed), %d evaluation episodes per condition "
      "(layouts from seed %d) x %d noise seeds (mean ± std over noise "
      "seeds), cache C = %d (%s), T_hit = %.2f unless stated, "
      "%d of each chunk's steps executed. Wall time %.0f s.\n\n",
      o.robots, o.prefill_episodes, o.prefill_seed, r.prefill.successes,
      o.eval_episodes, o.eval_seed, o.noise_seeds, o.capacity, o.policy,
      o.t_hit, o.execute_steps, r.seconds);
}

}  // namespace

absl::Status WriteReports(const ExperimentResults& r, const std::string& dir) {
  std::string md = "# ActionCache on the simulated SO-101 fleet\n\n" + Setup(r);
  absl::StrAppend(&md, "## Table 1\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "table1", Table1(r), md));
  absl::StrAppend(&md, "![SR per task](table1_by_task.png)\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "table1_by_task", Table1ByTask(r), md));
  absl::StrAppend(&md, "## Per-step latency (Table 2)\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "latency", LatencyTable(r), md));
  absl::StrAppend(&md, absl::StrFormat(
      "## Replacement policies at C = %d (offline replay)\n\n"
      "The online traffic (prefill lookups and commits: %d lookups, %d "
      "commits) replayed per policy. Belady here is an approximate MIN "
      "(with similarity hits the optimum is not known): a heuristic "
      "reference, not a bound.\n\n![replay](replay.png)\n\n",
      r.options.replay_capacity, r.replay_lookups, r.replay_commits));
  RETURN_IF_ERROR(WriteTable(dir, "replay", ReplayTable(r), md));
  absl::StrAppend(&md,
      "A near cache reports its hits in batches, so they reach the "
      "replacement policy late. The same traffic replayed with the live "
      "policy, each hit applied a number of trace events after it "
      "happened, against every hit at once:\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "near_cache_replay", NearReplayTable(r), md));
  absl::StrAppend(&md, "## T_hit and key source\n\n![sweep](t_hit_sweep.png)\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "t_hit_sweep", SweepTable(r), md));
  absl::StrAppend(&md, "## Cache size\n\n![capacity](capacity_sweep.png)\n\n");
  RETURN_IF_ERROR(WriteTable(dir, "capacity_sweep", CapacityTable(r), md));
  RETURN_IF_ERROR(Plots(r, dir));
  return report::WriteFile(dir + "/report.md", md);
}

}  // namespace actioncache::experiment
