// Kinematics of the SO-101 arm (TheRobotStudio SO-ARM100, so101 URDF,
// approximate): a 5-DoF arm plus a jaw gripper, driven by six absolute
// joint targets in radians, as LeRobot drives the real arm.
//
// Frames: x forward from the base, y to the left, z up, metres; the base
// plate is at z = 0 on the table. The chain, simplified to the arm's
// vertical plane rotated by shoulder_pan:
//   shoulder_lift axis at r = 0.030, z = 0.149 (0.095 + 0.054)
//   upper arm 0.1164 m (0.113 with a 0.028 offset), lower arm 0.135 m,
//   wrist_flex to gripper tip 0.159 m (0.061 + 0.098).
// shoulder_lift is measured from vertical (0 = upper arm straight up,
// positive leans forward); elbow_flex and wrist_flex add to it, so the
// tool direction angle is lift + elbow + wrist (pi = pointing down).
//
// Thread-safety: value types and pure functions.
#ifndef ACTIONCACHE_SIM_SO101_H_
#define ACTIONCACHE_SIM_SO101_H_

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>

namespace actioncache::sim {

enum Joint { kPan = 0, kLift, kElbow, kWrist, kRoll, kGripper, kNumJoints };

using Joints = std::array<double, kNumJoints>;

struct JointLimit {
  double lo, hi;
};

// Limits in radians (the gripper: -0.175 closed hard, 1.745 wide open).
const std::array<JointLimit, kNumJoints>& JointLimits();
Joints Clamp(const Joints& q);

// Positions along the chain for drawing and contact checks (metres, in
// the base frame).
struct ArmPose {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();
  Eigen::Vector3d shoulder = Eigen::Vector3d::Zero();
  Eigen::Vector3d elbow = Eigen::Vector3d::Zero();
  Eigen::Vector3d wrist = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  double tool_angle = 0;  // lift + elbow + wrist; pi points straight down
  double yaw = 0;         // pan + roll when pointing down (grasp yaw)
};

ArmPose ForwardKinematics(const Joints& q);

// Joints placing the tip at `tip` with the tool pointing down: the tool
// angle (pi = straight down) closest to `preferred_tool_angle` that the
// joint limits allow, between pi - 0.9 (tilted back, for far targets) and
// pi + 0.6 (tilted forward, for near ones); the given wrist roll and
// gripper opening; nullopt if out of reach. Elbow-up solution.
std::optional<Joints> InverseKinematicsDown(const Eigen::Vector3d& tip,
                                            double roll, double gripper,
                                            double preferred_tool_angle = M_PI);

// Home posture: arm folded up and back, gripper open.
Joints HomeJoints();

// The arm's geometry in metres: the shoulder joint's offset out from the
// pan axis and its height, the upper arm, the forearm, and wrist flex to
// the tip between the jaws. ForwardKinematics uses these.
struct ArmGeometry {
  double shoulder_r = 0.030, shoulder_z = 0.149;
  double upper = 0.1164, lower = 0.135, tool = 0.159;
};
inline constexpr ArmGeometry kArm{};

inline constexpr double kGripperOpen = 1.2;
inline constexpr double kGripperClosed = 0.0;

// Whether jaws at `gripper` (the joint's angle) are shut far enough to
// hold (or have let go of) a body.
inline bool JawsClosed(double gripper) { return gripper < 0.3; }
inline bool JawsClosed(const Joints& q) { return JawsClosed(q[kGripper]); }

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_SO101_H_
