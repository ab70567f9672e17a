// evaluate: the paper's evaluation on the simulated fleet, end to end.
// Starts cache_service and policy_servers from the build tree, prefills the
// cache, runs every condition with K robots, replays the recorded traffic,
// writes the reports (Markdown and CSV tables; scripts/plot_reports.py
// draws the figures from the CSV files) and prints Table 1.
//   build/sim/experiment/evaluate --model=models/demo_policy.pt
//       --inputs_model=models/demo_policy_input_keys.pt --out_dir=reports
#include <filesystem>
#include <iostream>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/experiment/protocol.h"
#include "actioncache/experiment/reports.h"

ABSL_FLAG(std::string, bin_dir, "build", "build tree with the service binaries");
ABSL_FLAG(std::string, model, "", "TorchScript policy, keys from encoder outputs (required)");
ABSL_FLAG(std::string, inputs_model, "",
          "the same policy with keys from encoder inputs ('': skip that study)");
ABSL_FLAG(std::string, out_dir, "reports", "where the reports are written");
ABSL_FLAG(std::string, work_dir, "", "logs, database, trace (default out_dir/work)");
ABSL_FLAG(int32_t, robots, 8, "concurrent robots K");
ABSL_FLAG(int32_t, prefill_episodes, 150, "prefill episodes (T_hit = 1)");
ABSL_FLAG(int32_t, eval_episodes, 60, "episodes per condition and noise seed");
ABSL_FLAG(int32_t, noise_seeds, 3, "noise seeds per condition");
ABSL_FLAG(double, t_hit, 0.85, "T_hit of the Table 1 rows");
ABSL_FLAG(std::string, t_hits, "0.80,0.85,0.90,0.95", "T_hit sweep");
ABSL_FLAG(std::string, capacities, "100,300,1000", "cache-size sweep");
ABSL_FLAG(int64_t, capacity, 3000, "live cache capacity");
ABSL_FLAG(std::string, policy, "lfu", "live replacement policy");
ABSL_FLAG(int32_t, execute_steps, 5, "steps of each chunk executed");
ABSL_FLAG(int32_t, threads, 1, "LibTorch threads per policy_server");
ABSL_FLAG(int32_t, blas_threads, 1,
          "OpenBLAS threads per policy_server (0: one per core)");
ABSL_FLAG(bool, near_cache_rows, true,
          "Table 1 also measures N_hit = 1 and 0 on a policy server with "
          "--cache_mode=near (lookups answered in process), beside the "
          "main server's remote lookups");
ABSL_FLAG(bool, prefetch_head, true,
          "policy_server --prefetch_head (the head's weights kept warm while "
          "a lookup is in flight)");
ABSL_FLAG(int32_t, robot_nice, 10,
          "nice value of the simulated robots' threads (0: same priority "
          "as the servers)");

namespace {

template <typename T>
std::vector<T> ParseList(const std::string& text) {
  std::vector<T> out;
  for (absl::string_view part : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    double v = 0;
    if (!absl::SimpleAtod(part, &v)) {
      std::cerr << "not a number: " << part << "\n";
      std::exit(2);
    }
    out.push_back(static_cast<T>(v));
  }
  return out;
}

actioncache::experiment::ExperimentOptions OptionsFromFlags() {
  actioncache::experiment::ExperimentOptions o;
  o.bin_dir = absl::GetFlag(FLAGS_bin_dir);
  o.model = absl::GetFlag(FLAGS_model);
  o.inputs_model = absl::GetFlag(FLAGS_inputs_model);
  o.work_dir = absl::GetFlag(FLAGS_work_dir).empty()
                   ? absl::GetFlag(FLAGS_out_dir) + "/work"
                   : absl::GetFlag(FLAGS_work_dir);
  o.robots = absl::GetFlag(FLAGS_robots);
  o.prefill_episodes = absl::GetFlag(FLAGS_prefill_episodes);
  o.eval_episodes = absl::GetFlag(FLAGS_eval_episodes);
  o.noise_seeds = absl::GetFlag(FLAGS_noise_seeds);
  o.t_hit = static_cast<float>(absl::GetFlag(FLAGS_t_hit));
  o.t_hits = ParseList<float>(absl::GetFlag(FLAGS_t_hits));
  o.capacities = ParseList<int64_t>(absl::GetFlag(FLAGS_capacities));
  o.capacity = absl::GetFlag(FLAGS_capacity);
  o.policy = absl::GetFlag(FLAGS_policy);
  o.execute_steps = absl::GetFlag(FLAGS_execute_steps);
  o.robot_nice = absl::GetFlag(FLAGS_robot_nice);
  o.threads = absl::GetFlag(FLAGS_threads);
  o.blas_threads = absl::GetFlag(FLAGS_blas_threads);
  o.prefetch_head = absl::GetFlag(FLAGS_prefetch_head);
  o.near_cache_rows = absl::GetFlag(FLAGS_near_cache_rows);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Runs the ActionCache evaluation on the simulated SO-101 fleet.\n"
      "Usage: evaluate --model=demo_policy.pt --out_dir=reports");
  namespace ex = actioncache::experiment;
  ex::ExperimentOptions o = OptionsFromFlags();
  if (o.model.empty()) {
    std::cerr << "--model is required\n";
    return 2;
  }
  std::filesystem::create_directories(o.work_dir);
  auto results = ex::RunExperiment(o, std::cout);
  if (!results.ok()) {
    std::cerr << "evaluation failed: " << results.status()
              << " (server logs in " << o.work_dir << ")\n";
    return 1;
  }
  const std::string out = absl::GetFlag(FLAGS_out_dir);
  if (auto s = ex::WriteReports(*results, out); !s.ok()) {
    std::cerr << "writing reports failed: " << s << "\n";
    return 1;
  }
  std::cout << "\nTable 1 (" << out << "/report.md has every table; "
            << "scripts/plot_reports.py " << out << " draws the figures)\n\n"
            << ex::Table1(*results).ToMarkdown();
  return 0;
}
