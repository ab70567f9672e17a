// "press the <colour> button": three buttons on the table and a tall post
// between the gripper's start and the target button. The expert passes
// the post on its left (mode 0) or right (mode 1); the average of the two
// runs into the post, so a policy that averages the modes fails.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "tasks.h"

namespace actioncache::sim {
namespace {

constexpr double kButtonRadius = 0.015, kButtonHeight = 0.008;
constexpr double kPressDepth = 0.012;     // tip below this height presses
constexpr double kPostHeight = 0.10, kPostWidth = 0.07, kPostDepth = 0.016;
constexpr double kPass = 0.09;            // sideways clearance of the post
constexpr double kCruise = 0.06;          // height while travelling

const Rgb kColors[3] = {{200, 30, 30}, {30, 170, 40}, {40, 60, 210}};
const char* kColorNames[3] = {"red", "green", "blue"};

class PressButtonTask final : public Task {
 public:
  std::string name() const override { return "press_button"; }

  void Reset(uint64_t seed) override {
    SplitMix64 rng(seed);
    scene_ = Scene{};
    scene_.joints = HomeJoints();
    steps_ = 0;
    target_ = static_cast<int>(rng.Uniform(3));
    PlaceButtons(rng);
    PlacePost();
    instruction_ = absl::StrCat("press the ", kColorNames[target_], " button");
  }

  StepResult Step(const Joints& targets) override {
    ++steps_;
    scene_.joints = MoveToward(scene_.joints, targets);
    const ArmPose pose = ForwardKinematics(scene_.joints);
    if (StepResult r = Contacts(pose); r.done) return r;
    if (steps_ >= max_steps()) return {true, false, "ran out of time"};
    return {};
  }

  std::vector<Waypoint> ExpertWaypoints(int mode) const override {
    const Body& post = scene_.bodies[3];
    const Body& button = scene_.bodies[target_];
    // Unit vector across the post (perpendicular to start -> button).
    const double side = mode == 0 ? 1.0 : mode == 1 ? -1.0 : 0.0;
    const Eigen::Vector2d across(-std::sin(post.yaw), std::cos(post.yaw));
    const Eigen::Vector2d by = Centre(post) + side * kPass * across;
    Waypoint pass{{by.x(), by.y(), kCruise}, 0, kGripperClosed};
    Waypoint above{{button.x, button.y, kCruise - 0.02}, 0, kGripperClosed};
    Waypoint press{{button.x, button.y, 0.004}, 0, kGripperClosed, 0,
                   kSpotReach};
    return {pass, above, press, press};
  }

  const Scene& scene() const override { return scene_; }
  const std::string& instruction() const override { return instruction_; }
  int steps() const override { return steps_; }
  int max_steps() const override { return 150; }

 private:
  void PlaceButtons(SplitMix64& rng) {
    const Eigen::Vector3d start = ForwardKinematics(HomeJoints()).tip;
    for (;;) {
      scene_.bodies.clear();
      for (int i = 0; i < 3; ++i) {
        Body b{absl::StrCat(kColorNames[i], " button"), Shape::kDisc,
               kColors[i], UniformIn(rng, 0.16, 0.32),
               UniformIn(rng, -0.14, 0.14), 2 * kButtonRadius,
               2 * kButtonRadius, 0, kButtonHeight};
        scene_.bodies.push_back(b);
      }
      if (Spread(start)) return;
    }
  }

  // Buttons apart from each other, and the target far enough from the
  // start that a post fits between them.
  bool Spread(const Eigen::Vector3d& start) const {
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 3; ++j) {
        const Body &a = scene_.bodies[i], &b = scene_.bodies[j];
        if (std::hypot(a.x - b.x, a.y - b.y) < 0.07) return false;
      }
    }
    const Body& t = scene_.bodies[target_];
    return std::hypot(t.x - start.x(), t.y - start.y()) > 0.12;
  }

  void PlacePost() {
    const Eigen::Vector2d start = ForwardKinematics(HomeJoints()).tip.head<2>();
    const Eigen::Vector2d to = Centre(scene_.bodies[target_]) - start;
    // 40% of the way: room beyond it for the tilted tool above the button.
    const Eigen::Vector2d at = start + 0.4 * to;
    const double yaw = std::atan2(to.y(), to.x());
    Body post{"post",     Shape::kBox, {90, 90, 90}, at.x(),     at.y(),
              kPostDepth, kPostWidth,  yaw,          kPostHeight};
    scene_.bodies.push_back(post);
  }

  StepResult Contacts(const ArmPose& pose) const {
    const Body& post = scene_.bodies[3];
    const Eigen::Vector3d mid = (pose.tip + pose.wrist) / 2;
    for (const Eigen::Vector3d& p : {pose.tip, mid, pose.wrist}) {
      if (p.z() < post.height && Covers(post, p.head<2>(), 0.008)) {
        return {true, false, "hit the post"};
      }
    }
    if (pose.tip.z() > kPressDepth) return {};
    for (int i = 0; i < 3; ++i) {
      if (!Covers(scene_.bodies[i], pose.tip.head<2>(), 0.004)) continue;
      const bool right = i == target_;
      return {true, right,
              absl::StrCat("pressed the ", kColorNames[i], " button")};
    }
    return {};
  }

  Scene scene_;
  std::string instruction_;
  int target_ = 0;
  int steps_ = 0;
};

}  // namespace

bool Covers(const Body& body, const Eigen::Vector2d& p, double margin) {
  const Eigen::Vector2d d = p - Centre(body);
  // std::hypot: Eigen's norm() rounds differently.
  if (body.shape == Shape::kDisc) {
    return std::hypot(d.x(), d.y()) <= body.size_x / 2 + margin;
  }
  // p in the body's own frame.
  const Eigen::Vector2d local =
      Eigen::Rotation2Dd(body.yaw).toRotationMatrix().transpose() * d;
  return std::abs(local.x()) <= body.size_x / 2 + margin &&
         std::abs(local.y()) <= body.size_y / 2 + margin;
}

double WrapAngle(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a <= -M_PI) a += 2 * M_PI;
  return a;
}

bool GraspHolds(const GraspRule& rule, const ArmPose& pose, const Body& b) {
  const Eigen::Vector2d to = Centre(b) - pose.tip.head<2>();
  if (std::hypot(to.x(), to.y()) > rule.reach ||
      pose.tip.z() > b.z + b.height) {
    return false;
  }
  const double n = rule.symmetry;
  const double off = WrapAngle(n * (pose.yaw - b.yaw - rule.axis)) / n;
  return std::abs(off) < rule.tolerance;
}

void CarryWith(const ArmPose& pose, double below, Body& body) {
  body.x = pose.tip.x();
  body.y = pose.tip.y();
  body.z = std::max(0.0, pose.tip.z() - below);
}

std::unique_ptr<Task> NewPressButtonTask() {
  return std::make_unique<PressButtonTask>();
}

}  // namespace actioncache::sim
