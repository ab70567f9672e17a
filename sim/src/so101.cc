#include "actioncache/sim/so101.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace actioncache::sim {
namespace {

constexpr double kUpper = kArm.upper, kLower = kArm.lower, kTool = kArm.tool;
// The shoulder joint in the arm's plane: out from the pan axis, up.
Eigen::Vector2d Shoulder() {
  return Eigen::Vector2d(kArm.shoulder_r, kArm.shoulder_z);
}

// A link of `length` in the arm's plane at `angle` from vertical.
Eigen::Vector2d Link(double length, double angle) {
  return length * Eigen::Vector2d(std::sin(angle), std::cos(angle));
}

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
  // From the arm's plane (r out from the pan axis, z up) to the base frame.
  auto world = [&](const Eigen::Vector2d& rz) {
    return Eigen::Vector3d(rz.x() * c, rz.x() * s, rz.y());
  };
  ArmPose p;
  p.base = Eigen::Vector3d::Zero();
  Eigen::Vector2d rz = Shoulder();
  p.shoulder = world(rz);
  double angle = q[kLift];
  rz += Link(kUpper, angle);
  p.elbow = world(rz);
  angle += q[kElbow];
  rz += Link(kLower, angle);
  p.wrist = world(rz);
  angle += q[kWrist];
  rz += Link(kTool, angle);
  p.tip = world(rz);
  p.tool_angle = angle;
  p.yaw = q[kPan] + q[kRoll];
  return p;
}

namespace {

// Planar IK for a given tool angle phi (from vertical, pi = down).
std::optional<Joints> SolveWithToolAngle(const Eigen::Vector3d& tip, double phi,
                                         double roll, double gripper) {
  Joints q{};
  q[kPan] = std::atan2(tip.y(), tip.x());
  // The wrist relative to the shoulder, in the arm's plane (std::hypot:
  // Eigen's norm() rounds differently, and the plans are fixed to the bit).
  const Eigen::Vector2d wrist =
      Eigen::Vector2d(std::hypot(tip.x(), tip.y()), tip.z()) -
      Link(kTool, phi) - Shoulder();
  const double cos_elbow =
      (wrist.squaredNorm() - kUpper * kUpper - kLower * kLower) /
      (2 * kUpper * kLower);
  if (cos_elbow < -1 || cos_elbow > 1) return std::nullopt;
  // Elbow up: the upper arm leans forward less than the line to the wrist.
  q[kElbow] = std::acos(cos_elbow);
  const double inner = std::atan2(kLower * std::sin(q[kElbow]),
                                  kUpper + kLower * std::cos(q[kElbow]));
  q[kLift] = std::atan2(wrist.x(), wrist.y()) - inner;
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

std::optional<Joints> InverseKinematicsDown(const Eigen::Vector3d& tip,
                                            double roll, double gripper,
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
