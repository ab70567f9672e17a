// The report files (reports.h).
#include "actioncache/experiment/reports.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::experiment {
namespace {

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
  absl::StrAppend(&md, "The figures are drawn from the CSV files by "
                       "`scripts/plot_reports.py` (PNG and SVG).\n\n");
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
  return report::WriteFile(dir + "/report.md", md);
}

}  // namespace actioncache::experiment
