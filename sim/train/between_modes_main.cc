// between_modes: how often a trained policy leaves the states between the
// expert's two modes (train::SampleBetweenModes), after 1 or more steps
// along their average.
//   build/sim/train/between_modes --model=models/demo_policy.pt --steps=5,8
#include <iostream>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/train/between_modes.h"

ABSL_FLAG(std::string, model, "models/demo_policy.pt", "TorchScript policy");
ABSL_FLAG(std::string, task, "press_button", "a task whose modes part first");
ABSL_FLAG(uint64_t, first_seed, 200000, "first layout seed");
ABSL_FLAG(int32_t, layouts, 30, "layouts");
ABSL_FLAG(std::string, steps, "5,8", "steps along the modes' average (list)");
ABSL_FLAG(int32_t, samples, 16, "chunks drawn per layout");
ABSL_FLAG(double, leave, 0.015, "metres toward a mode that count as leaving");
ABSL_FLAG(int32_t, threads, 1, "LibTorch threads");

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "How often a policy's chunks leave the line between the expert's "
      "modes.\nUsage: between_modes --model=P.pt --steps=5,8");
  namespace train = actioncache::train;
  auto policy = actioncache::engine::LoadTorchScriptModel(
      {absl::GetFlag(FLAGS_model), "cpu", absl::GetFlag(FLAGS_threads)});
  if (!policy.ok()) {
    std::cerr << policy.status() << "\n";
    return 1;
  }
  for (absl::string_view s : absl::StrSplit(absl::GetFlag(FLAGS_steps), ',')) {
    train::BetweenModesOptions o;
    o.task = absl::GetFlag(FLAGS_task);
    o.first_seed = absl::GetFlag(FLAGS_first_seed);
    o.layouts = absl::GetFlag(FLAGS_layouts);
    o.samples = absl::GetFlag(FLAGS_samples);
    o.leave = absl::GetFlag(FLAGS_leave);
    if (!absl::SimpleAtoi(s, &o.steps)) {
      std::cerr << "--steps: not a number: " << s << "\n";
      return 1;
    }
    auto r = train::SampleBetweenModes(**policy, o);
    if (!r.ok()) {
      std::cerr << r.status() << "\n";
      return 1;
    }
    std::cout << o.task << ", " << o.steps << " steps along the modes' average: "
              << r->left << " of " << r->samples << " chunks end at least "
              << o.leave * 100 << " cm toward a mode ("
              << 100.0 * r->left / std::max(1, r->samples) << "%)" << std::endl;
  }
  return 0;
}
