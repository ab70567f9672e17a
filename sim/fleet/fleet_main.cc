// fleet: K simulated SO-101 robots against a running policy_server.
//   build/sim/fleet/fleet --policy_target=127.0.0.1:50051 --robots=8 --episodes=48
#include <fstream>
#include <iostream>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/fleet/fleet.h"

ABSL_FLAG(std::string, policy_target, "127.0.0.1:50051", "policy_server host:port");
ABSL_FLAG(int32_t, robots, 8, "concurrent robots K");
ABSL_FLAG(int32_t, episodes, 24, "episodes in total");
ABSL_FLAG(std::string, tasks, "press_button,pick_place,drawer",
          "comma-separated tasks, run round-robin");
ABSL_FLAG(uint64_t, first_seed, 1000, "first layout seed");
ABSL_FLAG(int32_t, execute_steps, 5, "steps of each chunk executed");
ABSL_FLAG(bool, bypass_cache, false, "Predict without the cache");
ABSL_FLAG(bool, read_only_cache, false, "look up but never stage");
ABSL_FLAG(double, t_hit, 0, "T_hit override (0: the namespace's default)");
ABSL_FLAG(int32_t, n_hit, -1, "N_hit override (-1: server default)");
ABSL_FLAG(uint64_t, noise_seed, 0, "base noise seed (0: fresh noise)");
ABSL_FLAG(std::string, run_id, "",
          "episode id prefix; empty: fleet-<start time in ms> (ids must be "
          "new to a cache that remembers earlier runs)");
ABSL_FLAG(std::string, csv, "", "write one row per episode here");
ABSL_FLAG(int32_t, robot_nice, 0,
          "nice value of the robot threads, so the simulator yields the CPU "
          "to servers on the same machine (0: unchanged)");

namespace {

namespace fleet = actioncache::fleet;

void PrintRow(const std::string& label, const fleet::FleetSummary& s) {
  std::cout << absl::StrFormat(
      "| %s | %d | %.1f%% | %.1f%% | %.3f | %.2f | %.0f | %.0f |\n", label,
      s.episodes, 100 * s.success_rate(), 100 * s.hit_rate(),
      s.mean_hit_similarity(), s.mean_nfe(), s.mean_head_us(),
      s.mean_total_us());
}

void WriteCsv(const std::string& path,
              const std::vector<fleet::EpisodeResult>& episodes) {
  std::ofstream out(path);
  out << "task,seed,success,steps,predicts,hits,fallbacks,nfe,head_us,"
         "total_us,reason\n";
  for (const auto& e : episodes) {
    out << e.task << "," << e.seed << "," << e.success << "," << e.steps
        << "," << e.predicts << "," << e.hits << "," << e.fallbacks << ","
        << e.nfe << "," << e.head_us << "," << e.total_us << ",\"" << e.reason
        << "\"\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Runs simulated SO-101 robots against a policy_server.\n"
      "Usage: fleet --policy_target=127.0.0.1:50051 --robots=8");
  fleet::FleetOptions o;
  o.policy_target = absl::GetFlag(FLAGS_policy_target);
  o.robots = absl::GetFlag(FLAGS_robots);
  o.robot_nice = absl::GetFlag(FLAGS_robot_nice);
  o.episodes = absl::GetFlag(FLAGS_episodes);
  o.tasks = absl::StrSplit(absl::GetFlag(FLAGS_tasks), ',');
  o.first_seed = absl::GetFlag(FLAGS_first_seed);
  o.execute_steps = absl::GetFlag(FLAGS_execute_steps);
  o.predict.bypass_cache = absl::GetFlag(FLAGS_bypass_cache);
  o.predict.read_only_cache = absl::GetFlag(FLAGS_read_only_cache);
  if (absl::GetFlag(FLAGS_t_hit) > 0) {
    o.predict.t_hit = static_cast<float>(absl::GetFlag(FLAGS_t_hit));
  }
  if (absl::GetFlag(FLAGS_n_hit) >= 0) o.predict.n_hit = absl::GetFlag(FLAGS_n_hit);
  o.noise_seed = absl::GetFlag(FLAGS_noise_seed);
  o.run_id = absl::GetFlag(FLAGS_run_id);
  if (o.run_id.empty()) {
    o.run_id = absl::StrCat("fleet-", absl::ToUnixMillis(absl::Now()));
  }
  auto episodes = fleet::RunFleet(o);
  if (!episodes.ok()) {
    std::cerr << "fleet failed: " << episodes.status() << "\n";
    return 1;
  }
  std::cout << "| task | episodes | SR | hit rate | mean hit sim | mean NFE | "
               "head us / call | total us / call |\n"
               "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& t : o.tasks) PrintRow(t, fleet::Summarise(*episodes, t));
  PrintRow("all", fleet::Summarise(*episodes));
  if (!absl::GetFlag(FLAGS_csv).empty()) WriteCsv(absl::GetFlag(FLAGS_csv), *episodes);
  return 0;
}
