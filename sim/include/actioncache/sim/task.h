// Start here for the simulator. A Task is one tabletop episode for the
// simulated SO-101: Reset(seed) lays out the table and picks the
// instruction, Step(targets) moves the arm one control step (30 Hz)
// toward six absolute joint targets, and reports when the episode is
// over and whether it succeeded.
//
//   auto task = MakeTask("press_button");
//   task->Reset(layout_seed);
//   while (!r.done) r = task->Step(policy(Observe(*task)));
//
// Thread-safety: a Task is used from one thread.
#ifndef ACTIONCACHE_SIM_TASK_H_
#define ACTIONCACHE_SIM_TASK_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "actioncache/sim/scene.h"

namespace actioncache::sim {

// A gripper-tip waypoint of a scripted expert.
struct Waypoint {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  double roll = 0;
  double gripper = kGripperOpen;
  int hold = 0;  // extra steps to stay here (e.g. while the jaws close)
  // > 0: the task needs the tip within this many metres of here (a grasp,
  // a release, the end of a push); 0: anywhere on the way by will do.
  double reach = 0;
};

struct StepResult {
  bool done = false;
  bool success = false;
  std::string reason;  // why the episode ended ("pressed the red button")
};

class Task {
 public:
  virtual ~Task() = default;
  virtual std::string name() const = 0;
  // New layout from `seed`: bodies, instruction, arm at home.
  virtual void Reset(uint64_t seed) = 0;
  virtual StepResult Step(const Joints& targets) = 0;

  // The scripted expert's tip waypoints for this layout. `mode` (0 or 1)
  // picks one of two equally valid strategies; mode -1 is their average,
  // which the tasks are laid out to make fail.
  virtual std::vector<Waypoint> ExpertWaypoints(int mode) const = 0;

  // Whether the jaws hold the body the instruction names (tasks that
  // grasp nothing: never).
  virtual bool HoldsTarget() const { return false; }

  // Whether jaws shutting at `pose` now would hold that body (never while
  // it is held, or for tasks that grasp nothing).
  virtual bool WouldHold(const ArmPose& /*pose*/) const { return false; }

  // Whether that body has been let go of where the task wants it (the
  // drawer's cube in the tray); never for tasks that grasp nothing or
  // whose placing ends the episode.
  virtual bool TargetPlaced() const { return false; }

  virtual const Scene& scene() const = 0;
  virtual const std::string& instruction() const = 0;
  virtual int steps() const = 0;
  virtual int max_steps() const = 0;
};

// "press_button", "pick_place" or "drawer"; nullptr for an unknown name.
std::unique_ptr<Task> MakeTask(const std::string& name);
std::vector<std::string> TaskNames();

// Joints move toward their targets by at most this much per step
// (rad per 1/30 s, about 3.6 rad/s).
inline constexpr double kMaxJointStep = 0.12;

// One control step of the arm: every joint moves toward its (clamped)
// target by at most kMaxJointStep, and the table stops the tip (the arm
// stalls on the surface rather than passing through it).
Joints MoveToward(const Joints& current, const Joints& targets);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_TASK_H_
