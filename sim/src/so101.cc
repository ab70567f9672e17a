#include "actioncache/sim/so101.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace actioncache::sim {
namespace {

constexpr double kShoulderR = kArm.shoulder_r, kShoulderZ = kArm.shoulder_z;
constexpr double kUpper = kArm.upper, kLower = kArm.lower, kTool = kArm.tool;

}  // namespace

const std::array<JointLimit, kNumJoints>& JointLimits() {
  static const std::array<JointLimit, kNumJoints> limits = {{
      {-1.92, 1.92},    // shoulder_pan
      {-1.745, 1.745},  // shoulder_lift
      {-1.69, 1.69},    // elbow_flex
      {-1.658, 1.658},  // wrist_flex
      {-2.793, 2.793},  // wrist_roll
      {-0.175, 1.745},  // gripper
  }};
  return limits;
}

Joints Clamp(const Joints& q) {
  Joints out = q;
  for (int j = 0; j < kNumJoints; ++j) {
    out[j] = std::clamp(q[j], JointLimits()[j].lo, JointLimits()[j].hi);
  }
  return out;
}

ArmPose ForwardKinematics(const Joints& q) {
  const double c = std::cos(q[kPan]), s = std::sin(q[kPan]);
  auto world = [&](double r, double z) { return Vec3{r * c, r * s, z}; };
  ArmPose p;
  p.base = Vec3{0, 0, 0};
  double r = kShoulderR, z = kShoulderZ;
  p.shoulder = world(r, z);
  double angle = q[kLift];
  r += kUpper * std::sin(angle);
  z += kUpper * std::cos(angle);
  p.elbow = world(r, z);
  angle += q[kElbow];
  r += kLower * std::sin(angle);
  z += kLower * std::cos(angle);
  p.wrist = world(r, z);
  angle += q[kWrist];
  r += kTool * std::sin(angle);
  z += kTool * std::cos(angle);
  p.tip = world(r, z);
  p.tool_angle = angle;
  p.yaw = q[kPan] + q[kRoll];
  return p;
}

namespace {

// Planar IK for a given tool angle phi (from vertical, pi = down).
std::optional<Joints> SolveWithToolAngle(const Vec3& tip, double phi,
                                         double roll, double gripper) {
  Joints q{};
  q[kPan] = std::atan2(tip.y, tip.x);
  const double r = std::hypot(tip.x, tip.y) - kTool * std::sin(phi) -
                   kShoulderR;
  const double z = tip.z - kTool * std::cos(phi) - kShoulderZ;
  const double cos_elbow =
      (r * r + z * z - kUpper * kUpper - kLower * kLower) /
      (2 * kUpper * kLower);
  if (cos_elbow < -1 || cos_elbow > 1) return std::nullopt;
  // Elbow up: the upper arm leans forward less than the line to the wrist.
  q[kElbow] = std::acos(cos_elbow);
  const double inner = std::atan2(kLower * std::sin(q[kElbow]),
                                  kUpper + kLower * std::cos(q[kElbow]));
  q[kLift] = std::atan2(r, z) - inner;
  q[kWrist] = phi - q[kLift] - q[kElbow];
  q[kRoll] = roll;
  q[kGripper] = gripper;
  for (int j = 0; j < kNumJoints; ++j) {
    if (q[j] < JointLimits()[j].lo || q[j] > JointLimits()[j].hi) {
      return std::nullopt;
    }
  }
  return q;
}

}  // namespace

std::optional<Joints> InverseKinematicsDown(const Vec3& tip, double roll,
                                            double gripper,
                                            double preferred_tool_angle) {
  // Tool angles from pi - 0.9 (tilted back, for far targets) to pi + 0.6
  // (tilted forward, for near ones), tried nearest the preferred first so
  // consecutive solutions along a path stay continuous.
  std::vector<double> angles;
  for (double a = M_PI - 0.9; a <= M_PI + 0.6 + 1e-9; a += 0.025) {
    angles.push_back(a);
  }
  std::stable_sort(angles.begin(), angles.end(), [&](double x, double y) {
    return std::abs(x - preferred_tool_angle) <
           std::abs(y - preferred_tool_angle);
  });
  for (double a : angles) {
    if (auto q = SolveWithToolAngle(tip, a, roll, gripper)) return q;
  }
  return std::nullopt;
}

Joints HomeJoints() {
  return Joints{0.0, -0.3, 1.5, 1.2, 0.0, kGripperOpen};
}

}  // namespace actioncache::sim
