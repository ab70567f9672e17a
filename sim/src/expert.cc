#include "actioncache/sim/expert.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace actioncache::sim {

absl::StatusOr<std::vector<Joints>> PlanThrough(
    const Joints& from, const std::vector<Waypoint>& waypoints, double speed) {
  std::vector<Joints> plan;
  const ArmPose start = ForwardKinematics(from);
  Vec3 at = start.tip;
  double tool_angle = start.tool_angle;
  for (const Waypoint& w : waypoints) {
    const double dist = std::sqrt((w.tip.x - at.x) * (w.tip.x - at.x) +
                                  (w.tip.y - at.y) * (w.tip.y - at.y) +
                                  (w.tip.z - at.z) * (w.tip.z - at.z));
    const int n = std::max(1, static_cast<int>(std::ceil(dist / speed)));
    for (int i = 1; i <= n; ++i) {
      const double f = static_cast<double>(i) / n;
      const Vec3 p{at.x + f * (w.tip.x - at.x), at.y + f * (w.tip.y - at.y),
                   at.z + f * (w.tip.z - at.z)};
      std::optional<Joints> q =
          InverseKinematicsDown(p, w.roll, w.gripper, tool_angle);
      if (!q) {
        return absl::OutOfRangeError(absl::StrCat(
            "waypoint (", p.x, ", ", p.y, ", ", p.z, ") is out of reach"));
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
