#include "actioncache/sim/task.h"

#include <algorithm>

#include "tasks.h"

namespace actioncache::sim {

namespace {

Joints Partial(const Joints& from, const Joints& to, double f) {
  Joints q = from;
  for (int j = 0; j < kNumJoints; ++j) q[j] += f * (to[j] - from[j]);
  return q;
}

// The table stops the arm: the largest part of the move from `from` to
// `to` that keeps the tip on or above the table (bisection, ~1 mm).
Joints StopAtTable(const Joints& from, const Joints& to) {
  if (ForwardKinematics(to).tip.z() >= 0) return to;
  double lo = 0, hi = 1;
  for (int i = 0; i < 10; ++i) {
    const double mid = (lo + hi) / 2;
    (ForwardKinematics(Partial(from, to, mid)).tip.z() >= 0 ? lo : hi) = mid;
  }
  return Partial(from, to, lo);
}

}  // namespace

Joints MoveToward(const Joints& current, const Joints& targets) {
  const Joints goal = Clamp(targets);
  Joints next = current;
  for (int j = 0; j < kNumJoints; ++j) {
    next[j] += std::clamp(goal[j] - current[j], -kMaxJointStep, kMaxJointStep);
  }
  return StopAtTable(current, next);
}

std::vector<Waypoint> CarryWaypoints(const Body& body, double grasp_z,
                                     const Body& place, double place_z,
                                     double roll, double cruise) {
  const double open = kGripperOpen, shut = kGripperClosed;
  const double neutral = HomeJoints()[kRoll];
  return {
      {{body.x, body.y, cruise}, neutral, open, 0},
      {{body.x, body.y, cruise}, roll, open, TurnSteps(neutral, roll)},
      {{body.x, body.y, grasp_z}, roll, open, 0, kSpotReach},
      {{body.x, body.y, grasp_z}, roll, shut, 12, kSpotReach},
      {{body.x, body.y, cruise}, roll, shut, 0},
      {{place.x, place.y, cruise}, roll, shut, 0},
      {{place.x, place.y, place_z}, roll, shut, 0, kSpotReach},
      {{place.x, place.y, place_z}, roll, open, 12, kSpotReach},
  };
}

std::unique_ptr<Task> MakeTask(const std::string& name) {
  if (name == "press_button") return NewPressButtonTask();
  if (name == "pick_place") return NewPickPlaceTask();
  if (name == "drawer") return NewDrawerTask();
  return nullptr;
}

std::vector<std::string> TaskNames() {
  return {"press_button", "pick_place", "drawer"};
}

}  // namespace actioncache::sim
