#include "actioncache/sim/expert.h"

#include <Eigen/Core>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "tasks.h"

namespace actioncache::sim {

absl::StatusOr<std::vector<Joints>> PlanThrough(
    const Joints& from, const std::vector<Waypoint>& waypoints, double speed) {
  std::vector<Joints> plan;
  const ArmPose start = ForwardKinematics(from);
  Eigen::Vector3d at = start.tip;
  double tool_angle = start.tool_angle;
  for (const Waypoint& w : waypoints) {
    const double dist = Distance(at, w.tip);
    const int n = std::max(1, static_cast<int>(std::ceil(dist / speed)));
    for (int i = 1; i <= n; ++i) {
      const double f = static_cast<double>(i) / n;
      const Eigen::Vector3d p = at + f * (w.tip - at);
      std::optional<Joints> q =
          InverseKinematicsDown(p, w.roll, w.gripper, tool_angle);
      if (!q) {
        return absl::OutOfRangeError(absl::StrCat("waypoint (", p.x(), ", ",
                                                  p.y(), ", ", p.z(),
                                                  ") is out of reach"));
      }
      tool_angle = ForwardKinematics(*q).tool_angle;
      plan.push_back(*q);
    }
    plan.insert(plan.end(), w.hold, plan.back());
    at = w.tip;
  }
  return plan;
}

absl::StatusOr<std::vector<Joints>> Expert::Plan() const {
  return PlanThrough(task_.scene().joints, task_.ExpertWaypoints(mode_));
}

}  // namespace actioncache::sim
