// "put the cube in the drawer and close it" (multi-step): a cabinet with
// its drawer pulled out toward the robot, a cube on the table. Pick the
// cube, drop it into the drawer, push the handle until the drawer is shut.
// The jaws hold the cube when they close square to its faces; the expert
// grasps at the cube's angle (mode 0) or a quarter turn from it (mode 1),
// and the average (45 degrees) closes on the corners and slips. It
// travels with the wrist at its neutral roll and turns the jaws once above
// the cube, where the wrist camera sees it.
#include <cmath>

#include "absl/strings/str_cat.h"
#include "tasks.h"

namespace actioncache::sim {
namespace {

constexpr double kCube = 0.022;
constexpr double kCabinetDepth = 0.08, kCabinetWidth = 0.10,
                 kCabinetHeight = 0.05;
constexpr double kTrayFloor = 0.015, kOpen = 0.07, kShut = 0.006;
constexpr double kAlignTolerance = 0.3;
// Square jaws on a square cube: aligned modulo a quarter turn, on either
// pair of faces.
constexpr GraspRule kSquare{0.02, 0, 4, kAlignTolerance};
constexpr double kCruise = 0.08;

// bodies: 0 cabinet, 1 tray (the pulled-out part), 2 handle, 3 cube.
enum { kCabinet = 0, kTray, kHandle, kCubeBody };

class DrawerTask final : public Task {
 public:
  std::string name() const override { return "drawer"; }

  void Reset(uint64_t seed) override {
    SplitMix64 rng(seed);
    scene_ = Scene{};
    scene_.joints = HomeJoints();
    steps_ = 0;
    held_ = false;
    in_drawer_ = false;
    const double cy = UniformIn(rng, -0.07, 0.07);
    front_ = UniformIn(rng, 0.25, 0.28);
    scene_.bodies.push_back(Body{"cabinet", Shape::kBox, {120, 80, 50},
                                 front_ + kCabinetDepth / 2, cy, kCabinetDepth,
                                 kCabinetWidth, 0, kCabinetHeight});
    scene_.bodies.push_back(Body{"drawer", Shape::kBox, {170, 120, 70}, 0, cy,
                                 0, kCabinetWidth - 0.02, 0, kTrayFloor});
    scene_.bodies.push_back(Body{"handle", Shape::kBox, {60, 60, 60}, 0, cy,
                                 0.008, 0.04, 0, 0.035});
    PlaceCube(rng, cy);
    SetOpening(kOpen);
    instruction_ = "put the cube in the drawer and close it";
  }

  StepResult Step(const Joints& targets) override {
    ++steps_;
    const bool was_closed = JawsClosed(scene_.joints);
    scene_.joints = MoveToward(scene_.joints, targets);
    const ArmPose pose = ForwardKinematics(scene_.joints);
    const bool closed = JawsClosed(scene_.joints);
    if (StepResult r = Collisions(pose); r.done) return r;
    if (closed && !was_closed && !held_) TryGrasp(pose);
    if (held_) Carry(pose);
    if (!closed && held_) Release();
    Push(pose);
    if (opening_ <= kShut) {
      return {true, in_drawer_,
              in_drawer_ ? "closed the drawer with the cube inside"
                         : "closed the drawer without the cube"};
    }
    if (steps_ >= max_steps()) return {true, false, "ran out of time"};
    return {};
  }

  std::vector<Waypoint> ExpertWaypoints(int mode) const override {
    const Body& cube = scene_.bodies[kCubeBody];
    const Body& tray = scene_.bodies[kTray];
    const double turn = mode == 0 ? 0.0 : mode == 1 ? M_PI / 2 : M_PI / 4;
    double roll = WrapAngle(cube.yaw + turn - std::atan2(cube.y, cube.x));
    // A quarter turn holds a square cube the same way: use it past the
    // wrist's range.
    while (std::abs(roll) > JointLimits()[kRoll].hi) {
      roll -= std::copysign(M_PI / 2, roll);
    }
    // The cube into the tray, then the drawer pushed shut.
    std::vector<Waypoint> w =
        CarryWaypoints(cube, 0.01, tray, 0.05, roll, kCruise);
    const double shut = kGripperClosed;
    const double handle_x = front_ - opening_ - 0.004;
    w.insert(w.end(), {
        {{tray.x, tray.y, kCruise}, 0, shut, 0},
        {{handle_x - 0.04, tray.y, kCruise}, 0, shut, 0},
        {{handle_x - 0.04, tray.y, 0.025}, 0, shut, 0},
        {{front_ - 0.008, tray.y, 0.025}, 0, shut, 0, kShut / 2},
        {{front_ - 0.03, tray.y, kCruise}, 0, shut, 4},
    });
    return w;
  }

  bool HoldsTarget() const override { return held_; }
  bool TargetPlaced() const override { return in_drawer_ && !held_; }
  bool WouldHold(const ArmPose& pose) const override {
    return !held_ && !in_drawer_ &&
           GraspHolds(kSquare, pose, scene_.bodies[kCubeBody]);
  }
  const Scene& scene() const override { return scene_; }
  const std::string& instruction() const override { return instruction_; }
  int steps() const override { return steps_; }
  int max_steps() const override { return 320; }

 private:
  void PlaceCube(SplitMix64& rng, double cy) {
    Body cube{"cube", Shape::kBox, {210, 40, 40}, 0, 0, kCube, kCube,
              UniformIn(rng, -M_PI / 4, M_PI / 4), kCube};
    do {
      cube.x = UniformIn(rng, 0.16, 0.22);
      cube.y = UniformIn(rng, -0.13, 0.13);
    } while (std::abs(cube.y - cy) < 0.09);
    scene_.bodies.push_back(cube);
  }

  // The tray spans from the cabinet front out by `o`; the handle is on it.
  void SetOpening(double o) {
    const double dx = o - opening_;
    opening_ = o;
    Body& tray = scene_.bodies[kTray];
    tray.size_x = std::max(o, 1e-4);
    tray.x = front_ - o / 2;
    scene_.bodies[kHandle].x = front_ - o - 0.004;
    if (in_drawer_) scene_.bodies[kCubeBody].x -= dx;  // rides along
  }

  StepResult Collisions(const ArmPose& pose) const {
    if (pose.tip.z() < kCabinetHeight &&
        Covers(scene_.bodies[kCabinet], pose.tip.head<2>(), 0.002)) {
      return {true, false, "hit the cabinet"};
    }
    return {};
  }

  void TryGrasp(const ArmPose& pose) { held_ = WouldHold(pose); }

  void Carry(const ArmPose& pose) {
    CarryWith(pose, 0.01, scene_.bodies[kCubeBody]);
  }

  void Release() {
    held_ = false;
    Body& c = scene_.bodies[kCubeBody];
    in_drawer_ = Covers(scene_.bodies[kTray], Centre(c), -kCube / 4);
    c.z = in_drawer_ ? kTrayFloor : 0;
  }

  // A tip low in front of the handle and past it pushes the drawer in.
  void Push(const ArmPose& pose) {
    const Body& h = scene_.bodies[kHandle];
    if (pose.tip.z() > 0.045 || std::abs(pose.tip.y() - h.y) > h.size_y / 2) {
      return;
    }
    const double handle_x = front_ - opening_ - 0.004;
    if (pose.tip.x() + 0.004 <= handle_x) return;
    SetOpening(std::clamp(front_ - pose.tip.x() - 0.008, 0.0, opening_));
  }

  Scene scene_;
  std::string instruction_;
  double front_ = 0.26, opening_ = 0;
  bool held_ = false, in_drawer_ = false;
  int steps_ = 0;
};

}  // namespace

std::unique_ptr<Task> NewDrawerTask() { return std::make_unique<DrawerTask>(); }

}  // namespace actioncache::sim
