// Corrections for the demo policy (DAgger): a trained policy runs the
// tasks in the simulator, in process, through the engine's own flow
// sampler, and the scripted expert labels the states it visits with the
// joint targets it would command there (sim::ExpertCorrector). Training
// on demonstrations plus corrections teaches the policy to recover from
// where its own errors take it.
//
// Robots run in lockstep batches (one encode and one sampler schedule per
// batch), in a fixed order with noise drawn per episode and call, so a
// collection is deterministic for a given model, options and thread count.
#ifndef ACTIONCACHE_TRAIN_CORRECTIONS_H_
#define ACTIONCACHE_TRAIN_CORRECTIONS_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"
#include "actioncache/sim/demos.h"

namespace actioncache::train {

struct CorrectionOptions {
  std::vector<std::string> tasks = sim::TaskNames();
  uint64_t first_seed = 0;  // layouts first_seed .. first_seed + layouts - 1
  int layouts = 100;        // per task
  int execute_steps = 5;    // of each chunk, as the fleet's robots do
  int every = 2;            // label one visited step in `every`
  int batch = 16;           // robots run together
  uint64_t noise_seed = 0;
  // Of a grasping task, leave out the states whose jaws are shut on
  // anything but the named object (a missed grasp, a distractor): their
  // labels let go, and they look much like a carry.
  bool skip_missed_grasps = false;
  // Where the policy's chunk has not taken a mode, label with one drawn at
  // random (sim::ModeChoice::draw_undecided) rather than the nearest.
  bool draw_undecided_modes = false;
};

// How the policy's jaws first shut in an episode: holding the body the
// instruction names, within `near` of it (sim::Task::ExpertWaypoints'
// first spot) without holding it (the wrong roll, too high), further
// away, or never.
struct FirstGrasps {
  static constexpr double kNear = 0.02;  // m, the grasps' reach
  int held = 0, near = 0, off = 0, never = 0;
};

struct CorrectionSet {
  std::vector<sim::DemoSample> samples;  // visited states, expert chunks
  int episodes = 0, successes = 0;       // of the policy
  std::map<std::string, int> successes_by_task;
  // Of the tasks whose expert shuts the jaws on something.
  std::map<std::string, FirstGrasps> first_grasps_by_task;
};

// Runs the policy on every layout of every task and labels its states.
absl::StatusOr<CorrectionSet> CollectCorrections(
    engine::ModelBackend& policy, const CorrectionOptions& options);

// The simulator's observation as the model contract's tensors.
engine::Observation ToEngineObservation(const sim::SimObservation& o);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_CORRECTIONS_H_
