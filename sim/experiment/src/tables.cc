// The report tables (reports.h).
#include <string>

#include "absl/strings/str_format.h"
#include "actioncache/experiment/reports.h"
#include "actioncache/sim/task.h"

namespace actioncache::experiment {
namespace {

using report::Fixed;
using report::MeanStd;
using report::Table;

double Ms(double us) { return us / 1000.0; }

// Action head plus what the cache costs on the way: projection and lookup.
double HeadWithCacheUs(const fleet::FleetSummary& s) {
  return s.predicts ? static_cast<double>(s.head_us + s.projection_us +
                                          s.lookup_us) / s.predicts
                    : 0;
}

void AddRow(Table& t, std::vector<std::string> cells) {
  t.AddRow(std::move(cells)).IgnoreError();  // widths match the headers
}

// "mean ± std" over noise seeds, in %.
std::string SrPercent(const Rates& r) {
  return MeanStd(100 * r.sr_mean, 100 * r.sr_std, 1);
}
std::string HitPercent(const Rates& r) {
  return MeanStd(100 * r.hit_mean, 100 * r.hit_std, 1);
}

}  // namespace

Table Table1(const ExperimentResults& r) {
  Table t({"Method", "SR %", "head ms / call", "hit path ms", "speedup on hits",
           "head+proj+lookup ms (all calls)", "speedup (all calls)",
           "hit rate %", "top-1 sim",
           "mean NFE"});
  const double base = r.table1.empty() ? 0 : r.table1[0].pooled.mean_head_us();
  for (const Measured& m : r.table1) {
    const fleet::FleetSummary& s = m.pooled;
    const double all = HeadWithCacheUs(s), hit = s.mean_hit_path_us();
    const bool cached = s.lookups > 0;
    auto speedup = [&](double us) {
      return us > 0 ? absl::StrFormat("%.1fx", base / us) : std::string("-");
    };
    AddRow(t, {m.label, SrPercent(m),
               Fixed(Ms(s.mean_head_us()), 2),
               s.hits ? Fixed(Ms(hit), 2) : "-", s.hits ? speedup(hit) : "-",
               Fixed(Ms(all), 2), speedup(all),
               cached ? HitPercent(m) : "-",
               cached ? Fixed(s.mean_top1_similarity(), 3) : "-",
               Fixed(s.mean_nfe(), 2)});
  }
  return t;
}

Table Table1ByTask(const ExperimentResults& r) {
  Table t({"Method", "task", "episodes", "SR %", "hit rate %"});
  const std::vector<std::string> tasks = sim::TaskNames();
  for (const Measured& m : r.table1) {
    for (size_t i = 0; i < m.by_task.size() && i < tasks.size(); ++i) {
      const Rates& rates = m.by_task_rates[i];
      AddRow(t, {m.label, tasks[i], std::to_string(m.by_task[i].episodes),
                 SrPercent(rates),
                 m.pooled.lookups > 0 ? HitPercent(rates) : "-"});
    }
  }
  return t;
}

Table LatencyTable(const ExperimentResults& r) {
  Table t({"Method", "encode ms", "key projection ms", "lookup ms",
           "action head ms", "total ms"});
  for (const Measured& m : r.table1) {
    const fleet::FleetSummary& s = m.pooled;
    const double n = s.predicts ? static_cast<double>(s.predicts) : 1;
    AddRow(t, {m.label, Fixed(Ms(s.encode_us / n), 2),
               Fixed(Ms(s.projection_us / n), 3), Fixed(Ms(s.lookup_us / n), 3),
               Fixed(Ms(s.head_us / n), 2), Fixed(Ms(s.total_us / n), 2)});
  }
  return t;
}

Table ReplayTable(const ExperimentResults& r) {
  Table t({"policy", "C", "T_hit", "lookups", "hits", "hit rate %",
           "mean hit sim"});
  for (const ReplayRow& row : r.replay) {
    AddRow(t, {row.policy, std::to_string(r.options.replay_capacity),
               Fixed(row.t_hit, 2), std::to_string(row.result.lookups),
               std::to_string(row.result.hits),
               Fixed(100 * row.result.hit_rate(), 1),
               Fixed(row.result.mean_hit_similarity(), 3)});
  }
  return t;
}

Table NearReplayTable(const ExperimentResults& r) {
  Table t({"policy", "C", "T_hit", "hit reaches the policy after (events)",
           "hit rate %", "evictions", "same victims %", "same entries kept %"});
  for (const NearReplayRow& row : r.near_replay) {
    AddRow(t, {r.options.policy, std::to_string(r.options.replay_capacity),
               Fixed(r.options.t_hit, 2), std::to_string(row.delay),
               Fixed(100 * row.result.hit_rate(), 1),
               std::to_string(row.result.evictions),
               Fixed(100 * row.vs_immediate.same_victims, 1),
               Fixed(100 * row.vs_immediate.same_final_entries, 1)});
  }
  return t;
}

Table SweepTable(const ExperimentResults& r) {
  Table t({"keys", "C", "N_hit", "T_hit", "SR %", "hit rate %", "top-1 sim"});
  for (const auto& [name, sweep] :
       {std::pair{"encoder outputs", &r.t_sweep_outputs},
        std::pair{"encoder inputs", &r.t_sweep_inputs}}) {
    for (const SweepPoint& p : *sweep) {
      AddRow(t, {name, std::to_string(r.options.capacity),
                 std::to_string(kSweepNHit), Fixed(p.x, 2), SrPercent(p.m),
                 HitPercent(p.m), Fixed(p.m.pooled.mean_top1_similarity(), 3)});
    }
  }
  return t;
}

Table CapacityTable(const ExperimentResults& r) {
  Table t({"C", "N_hit", "T_hit", "SR %", "hit rate %", "top-1 sim"});
  for (const SweepPoint& p : r.capacity_sweep) {
    AddRow(t, {absl::StrFormat("%.0f", p.x), std::to_string(kSweepNHit),
               Fixed(r.options.t_hit, 2), SrPercent(p.m), HitPercent(p.m),
               Fixed(p.m.pooled.mean_top1_similarity(), 3)});
  }
  return t;
}

}  // namespace actioncache::experiment
