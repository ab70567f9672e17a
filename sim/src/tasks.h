// Task constructors behind MakeTask and helpers they share (internal).
#ifndef ACTIONCACHE_SIM_SRC_TASKS_H_
#define ACTIONCACHE_SIM_SRC_TASKS_H_

#include <cmath>
#include <memory>
#include <vector>

#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {

std::unique_ptr<Task> NewPressButtonTask();
std::unique_ptr<Task> NewPickPlaceTask();
std::unique_ptr<Task> NewDrawerTask();

// Waypoint::reach of the spots where the jaws grasp or let go.
inline constexpr double kSpotReach = 0.01;

// Angle wrapped to (-pi, pi].
double WrapAngle(double a);

// Grasping, shared by the tasks that pick things up.
struct GraspRule {
  double reach = 0.02;         // tip to body centre, horizontally
  double axis = 0;             // grasp yaw that holds, relative to body yaw
  int symmetry = 2;            // equivalent axes per turn (2 bar, 4 square)
  double tolerance = 0.3;      // rad
};

// Whether jaws closing at `pose` hold `body`: the tip over its centre,
// below its top, and the grasp yaw on one of its grasp axes.
bool GraspHolds(const GraspRule& rule, const ArmPose& pose, const Body& body);

// The expert's script for carrying `body` onto `place`, shared by the
// tasks that pick things up: over the body at `cruise` height with the
// wrist at its neutral roll, the jaws turned to `roll` there (where the
// wrist camera sees the body), down to `grasp_z`, shut, back up, over
// `place`, down to `place_z`, open.
std::vector<Waypoint> CarryWaypoints(const Body& body, double grasp_z,
                                     const Body& place, double place_z,
                                     double roll, double cruise);

// A held body follows the tip, hanging `below` it (never under the table).
void CarryWith(const ArmPose& pose, double below, Body& body);

// Steps the wrist takes to turn from roll `from` to `to` at full speed,
// the hold of a waypoint that only turns the jaws.
inline int TurnSteps(double from, double to) {
  return static_cast<int>(std::ceil(std::abs(to - from) / kMaxJointStep)) + 1;
}

// Uniform double in [lo, hi).
inline double UniformIn(SplitMix64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
}

// Whether the table point (x, y) lies on `body`, grown by `margin`.
bool Covers(const Body& body, double x, double y, double margin);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_SRC_TASKS_H_
