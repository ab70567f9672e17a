// Expert demonstrations for training the demo policy: the scripted expert
// runs each layout with a random mode (so the data is multimodal), and
// every control step of a successful episode becomes one sample: what the
// robot observed and the next H joint targets the expert commanded.
// Against covariate shift, the expert is now and then pushed off its plan
// for a few steps and replans from there; the pushed steps are not kept,
// the recovery is (noise injection in the manner of DART). Pushes come at
// random steps and, optionally, as the arm reaches a waypoint on its way
// to an object. Optionally, too, the expert hesitates where its two modes
// part: it follows their average for a few steps (not kept) before it
// goes on in its own mode from there (kept), so the data shows how to
// leave the states between the modes that a policy's sample can reach.
#ifndef ACTIONCACHE_SIM_DEMOS_H_
#define ACTIONCACHE_SIM_DEMOS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "actioncache/sim/observation.h"

namespace actioncache::sim {

struct DemoSample {
  SimObservation observation;
  std::vector<float> chunk;  // H x kNumJoints absolute joint targets
};

struct DemoOptions {
  std::vector<std::string> tasks = TaskNames();
  uint64_t first_seed = 0;  // layouts first_seed .. first_seed + layouts - 1
  int layouts = 100;        // per task
  int horizon = 10;         // H
  int image_size = 64;
  int every = 1;            // keep one step in `every`
  // Chance per step of starting a push, its length and its size (the
  // standard deviation of the offset added to each arm joint, rad).
  // perturb_probability = 0 gives the plain expert.
  double perturb_probability = 0.04;
  int perturb_steps = 6;
  double perturb_scale = 0.04;
  // The wrist roll's push, larger: its target comes from the scene (the
  // object's angle), and small pushes would let a policy read it off the
  // joint state instead of the images.
  double perturb_roll_scale = 0.04;
  // Chance of a push as the arm, jaws open and still, reaches each
  // waypoint on its way to an object (above it, turned above it), where a
  // policy's small errors matter most, and its size (rad per arm joint;
  // the roll's is perturb_roll_scale).
  double arrival_push_probability = 0;
  double arrival_push_scale = 0.08;
  // Pushes only while the jaws are still, holding them meanwhile, so that
  // no push makes the expert grasp or drop at random.
  bool hold_jaws_in_pushes = false;
  // Chance per episode that the expert, where its mode's waypoints first
  // differ from the average's, follows the average's plan for 1 to
  // hesitate_steps steps, then replans in its own mode from there.
  double hesitate_probability = 0;
  int hesitate_steps = 8;
  std::vector<std::string> hesitate_tasks;  // the tasks that do; empty: all
};

struct DemoSet {
  std::vector<DemoSample> samples;
  int episodes = 0, successes = 0;
  int perturbations = 0;  // pushes in the episodes (kept or not)
  int hesitations = 0;    // detours along the modes' average (kept or not)
};

DemoSet CollectDemos(const DemoOptions& options);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_DEMOS_H_
