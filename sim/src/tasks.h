// Task constructors behind MakeTask and helpers they share (internal).
#ifndef ACTIONCACHE_SIM_SRC_TASKS_H_
#define ACTIONCACHE_SIM_SRC_TASKS_H_

#include <Eigen/Core>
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

// a . b, summed x, y, z in that order. Eigen's dot() and norm() leave the
// order of a sum of three to its vectorizer (and so to the build's
// instruction set), and the expert's plans are fixed to the bit.
inline double Dot(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return a.x() * b.x() + a.y() * b.y() + a.z() * b.z();
}

// |b - a|, in the order Dot sums.
inline double Distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  return std::sqrt(Dot(d, d));
}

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

// Where `body` stands on the table (x, y).
inline Eigen::Vector2d Centre(const Body& body) {
  return Eigen::Vector2d(body.x, body.y);
}

// Whether the table point `p` (x, y) lies on `body`, grown by `margin`.
bool Covers(const Body& body, const Eigen::Vector2d& p, double margin);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_SRC_TASKS_H_
