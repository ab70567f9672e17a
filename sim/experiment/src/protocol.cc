#include "actioncache/experiment/protocol.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/experiment/services.h"
#include "actioncache/sim/task.h"
#include "src/replay_study.h"

namespace actioncache::experiment {
namespace {

// A policy server's flags; lookups go to the cache service unless
// `cache_mode` says otherwise (its query trace, which the replacement-policy
// replay reads, records only the lookups it answers itself).
std::vector<std::string> ServerFlags(const ExperimentOptions& o,
                                     const std::string& model,
                                     const std::string& ns, int64_t capacity,
                                     const std::string& cache_mode = "remote") {
  return {absl::StrCat("--model=", model),
          absl::StrCat("--cache_mode=", cache_mode),
          absl::StrCat("--cache_namespace=", ns),
          absl::StrCat("--capacity=", capacity),
          absl::StrCat("--policy=", o.policy),
          absl::StrCat("--threads=", o.threads),
          absl::StrCat("--blas_threads=", o.blas_threads),
          absl::StrCat("--t_hit=", o.t_hit), "--n_hit_levels=0,1,2",
          absl::StrCat("--prefetch_head=",
                       o.prefetch_head ? "true" : "false")};
}

fleet::PredictSettings CacheOptions(float t_hit, int n_hit) {
  fleet::PredictSettings p;
  p.read_only_cache = true;
  p.t_hit = t_hit;
  p.n_hit = n_hit;
  return p;
}

fleet::PredictSettings Bypass() {
  fleet::PredictSettings p;
  p.bypass_cache = true;
  return p;
}

// Runs fleets against the started services and keeps run ids unique.
class Runner {
 public:
  Runner(const ExperimentOptions& o, Services& s, std::ostream& log)
      : o_(o), services_(s), log_(log) {}

  // Full NFE with T_hit = 1 on the prefill layouts; successes commit.
  absl::StatusOr<fleet::FleetSummary> Prefill(const std::string& server) {
    fleet::PredictSettings p;
    p.t_hit = 1.0f;
    ASSIGN_OR_RETURN(std::vector<fleet::EpisodeResult> e,
                     Fleet(server, p, o_.prefill_seed, o_.prefill_episodes, 7));
    const fleet::FleetSummary s = fleet::Summarise(e);
    log_ << absl::StrFormat("prefill %s: %d/%d episodes succeeded\n", server,
                            s.successes, s.episodes)
         << std::flush;
    return s;
  }

  absl::StatusOr<Measured> Measure(const std::string& label,
                                   const std::string& server,
                                   const fleet::PredictSettings& p) {
    const std::vector<std::string> tasks = sim::TaskNames();
    std::vector<fleet::FleetSummary> runs;
    std::vector<std::vector<fleet::FleetSummary>> task_runs(tasks.size());
    for (int n = 0; n < o_.noise_seeds; ++n) {
      ASSIGN_OR_RETURN(std::vector<fleet::EpisodeResult> e,
                       Fleet(server, p, o_.eval_seed, o_.eval_episodes,
                             1000 + 17 * n));
      runs.push_back(fleet::Summarise(e));
      for (size_t t = 0; t < tasks.size(); ++t) {
        task_runs[t].push_back(fleet::Summarise(e, tasks[t]));
      }
    }
    Measured m = Combine(label, std::move(runs), task_runs);
    log_ << absl::StrFormat(
                "%-34s SR %5.1f%% +- %4.1f  hit %5.1f%%  head %6.0f us\n",
                label, 100 * m.sr_mean, 100 * m.sr_std, 100 * m.hit_mean,
                m.pooled.mean_head_us())
         << std::flush;
    return m;
  }

 private:
  absl::StatusOr<std::vector<fleet::EpisodeResult>> Fleet(
      const std::string& server, const fleet::PredictSettings& p, uint64_t seed,
      int episodes, uint64_t noise_seed) {
    fleet::FleetOptions f;
    f.policy_target = services_.target(server);
    f.robots = o_.robots;
    f.episodes = episodes;
    f.first_seed = seed;
    f.execute_steps = o_.execute_steps;
    f.robot_nice = o_.robot_nice;
    f.predict = p;
    f.noise_seed = noise_seed;
    f.run_id = absl::StrCat(server, "-run", ++runs_);
    return fleet::RunFleet(f);
  }

  const ExperimentOptions& o_;
  Services& services_;
  std::ostream& log_;
  int runs_ = 0;
};

// The sweeps take Table 1's N_hit = 1 row (table1[3]) for their point at
// o.t_hit and o.capacity.
static_assert(kSweepNHit == 1);

// Table 1 and the T_hit sweep of the outputs-key namespace.
absl::Status MainStudy(const ExperimentOptions& o, Runner& run,
                       ExperimentResults& r) {
  ASSIGN_OR_RETURN(Measured nfe10, run.Measure("Base NFE=10", "main", Bypass()));
  ASSIGN_OR_RETURN(Measured nfe1, run.Measure("Base NFE=1", "nfe1", Bypass()));
  r.table1 = {nfe10, nfe1};
  for (int n_hit : {2, 1, 0}) {
    ASSIGN_OR_RETURN(
        Measured m, run.Measure(absl::StrCat("ActionCache N_hit=", n_hit),
                                "main", CacheOptions(o.t_hit, n_hit)));
    r.table1.push_back(m);
  }
  for (float t : o.t_hits) {
    Measured m = r.table1[3];  // N_hit = 1 at o.t_hit
    if (t != o.t_hit) {
      ASSIGN_OR_RETURN(m, run.Measure(absl::StrFormat("keys=outputs T_hit=%.2f", t),
                                      "main", CacheOptions(t, kSweepNHit)));
    }
    r.t_sweep_outputs.push_back({t, m});
  }
  return absl::OkStatus();
}

// N_hit = 1 and 0 again, on a server whose near cache answers lookups.
absl::Status NearCacheRows(const ExperimentOptions& o, Services& s, Runner& run,
                           ExperimentResults& r) {
  if (!o.near_cache_rows) return absl::OkStatus();
  std::vector<std::string> flags =
      ServerFlags(o, o.model, "outputs", o.capacity, "near");
  // An in-process lookup is shorter than the hand-off that keeping the
  // head warm during it costs (docs/PERFORMANCE.md, "Near cache").
  flags.push_back("--prefetch_head=false");
  RETURN_IF_ERROR(s.StartPolicyServer("near", flags));
  for (int n_hit : {1, 0}) {
    ASSIGN_OR_RETURN(
        Measured m,
        run.Measure(absl::StrCat("ActionCache N_hit=", n_hit, ", near cache"),
                    "near", CacheOptions(o.t_hit, n_hit)));
    r.table1.push_back(m);
  }
  return s.StopPolicyServer("near");
}

absl::Status InputsStudy(const ExperimentOptions& o, Services& s, Runner& run,
                         ExperimentResults& r) {
  if (o.inputs_model.empty()) return absl::OkStatus();
  RETURN_IF_ERROR(s.StartPolicyServer(
      "inputs", ServerFlags(o, o.inputs_model, "inputs", o.capacity)));
  RETURN_IF_ERROR(run.Prefill("inputs").status());
  for (float t : o.t_hits) {
    ASSIGN_OR_RETURN(Measured m,
                     run.Measure(absl::StrFormat("keys=inputs T_hit=%.2f", t),
                                 "inputs", CacheOptions(t, kSweepNHit)));
    r.t_sweep_inputs.push_back({t, m});
  }
  return s.StopPolicyServer("inputs");
}

absl::Status CapacityStudy(const ExperimentOptions& o, Services& s,
                           Runner& run, ExperimentResults& r) {
  for (int64_t c : o.capacities) {
    const std::string name = absl::StrCat("cap", c);
    RETURN_IF_ERROR(s.StartPolicyServer(name, ServerFlags(o, o.model, name, c)));
    RETURN_IF_ERROR(run.Prefill(name).status());
    ASSIGN_OR_RETURN(Measured m,
                     run.Measure(absl::StrCat("capacity C=", c), name,
                                 CacheOptions(o.t_hit, kSweepNHit)));
    r.capacity_sweep.push_back({static_cast<double>(c), m});
    RETURN_IF_ERROR(s.StopPolicyServer(name));
  }
  r.capacity_sweep.push_back({static_cast<double>(o.capacity), r.table1[3]});
  return absl::OkStatus();
}

}  // namespace

Rates RatesOf(const std::vector<fleet::FleetSummary>& runs) {
  Rates r;
  for (const fleet::FleetSummary& s : runs) {
    r.sr_mean += s.success_rate() / runs.size();
    r.hit_mean += s.hit_rate() / runs.size();
  }
  if (runs.size() > 1) {
    for (const fleet::FleetSummary& s : runs) {
      r.sr_std += std::pow(s.success_rate() - r.sr_mean, 2);
      r.hit_std += std::pow(s.hit_rate() - r.hit_mean, 2);
    }
    r.sr_std = std::sqrt(r.sr_std / (runs.size() - 1));
    r.hit_std = std::sqrt(r.hit_std / (runs.size() - 1));
  }
  return r;
}

Measured Combine(std::string label, std::vector<fleet::FleetSummary> runs,
                 const std::vector<std::vector<fleet::FleetSummary>>& task_runs) {
  Measured m;
  static_cast<Rates&>(m) = RatesOf(runs);
  m.label = std::move(label);
  for (const fleet::FleetSummary& s : runs) m.pooled += s;
  m.runs = std::move(runs);
  for (const std::vector<fleet::FleetSummary>& t : task_runs) {
    m.by_task.emplace_back();
    for (const fleet::FleetSummary& s : t) m.by_task.back() += s;
    m.by_task_rates.push_back(RatesOf(t));
  }
  return m;
}

absl::StatusOr<ExperimentResults> RunExperiment(const ExperimentOptions& o,
                                                std::ostream& log) {
  const absl::Time start = absl::Now();
  ExperimentResults r;
  r.options = o;
  ASSIGN_OR_RETURN(std::unique_ptr<Services> s,
                   Services::Start({o.bin_dir, o.work_dir}));
  RETURN_IF_ERROR(s->StartPolicyServer(
      "main", ServerFlags(o, o.model, "outputs", o.capacity)));
  std::vector<std::string> nfe1 = {
      absl::StrCat("--model=", o.model), "--num_steps=1", "--cache=none",
      absl::StrCat("--threads=", o.threads),
      absl::StrCat("--blas_threads=", o.blas_threads)};
  RETURN_IF_ERROR(s->StartPolicyServer("nfe1", nfe1));
  Runner run(o, *s, log);
  ASSIGN_OR_RETURN(r.prefill, run.Prefill("main"));
  RETURN_IF_ERROR(MainStudy(o, run, r));
  RETURN_IF_ERROR(s->StopPolicyServer("nfe1"));
  RETURN_IF_ERROR(NearCacheRows(o, *s, run, r));
  RETURN_IF_ERROR(InputsStudy(o, *s, run, r));
  RETURN_IF_ERROR(CapacityStudy(o, *s, run, r));
  RETURN_IF_ERROR(s->StopAll());
  RETURN_IF_ERROR(ReplayStudy(o, s->trace_path(), "outputs", r));
  r.seconds = absl::ToDoubleSeconds(absl::Now() - start);
  return r;
}

}  // namespace actioncache::experiment
