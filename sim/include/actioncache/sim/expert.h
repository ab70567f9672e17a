// Scripted expert: Cartesian waypoints for the gripper tip, turned into
// joint targets by inverse kinematics. Its demonstrations are multimodal
// on purpose: each demo draws a mode (e.g. pass an obstacle on its left or
// on its right), and the average of two modes fails, which is what makes a
// one-step flow sample fail where a ten-step sample succeeds.
//
// Thread-safety: an Expert is used from one thread.
#ifndef ACTIONCACHE_SIM_EXPERT_H_
#define ACTIONCACHE_SIM_EXPERT_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {

// Joint targets that move the tip along straight segments through the
// waypoints at about `speed` metres per step, from the arm's pose `from`.
absl::StatusOr<std::vector<Joints>> PlanThrough(
    const Joints& from, const std::vector<Waypoint>& waypoints,
    double speed = 0.008);

class Expert {
 public:
  // `mode` picks among the task's equally valid strategies (0 or 1).
  Expert(const Task& task, int mode) : task_(task), mode_(mode) {}
  // The whole plan for the task as laid out now (call after Reset).
  absl::StatusOr<std::vector<Joints>> Plan() const;

 private:
  const Task& task_;
  const int mode_;
};

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_EXPERT_H_
