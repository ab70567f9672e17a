// "put the <colour> block on the <colour> pad": three long blocks at
// random places and angles, two pads. The jaws hold a block only when
// they close across its narrow side. The expert grasps with the grasp
// yaw at the block's angle + 90 degrees (mode 0) or - 90 degrees (mode 1),
// the same grasp for a symmetric gripper but two wrist rolls half a turn
// apart; their average closes the jaws along the block and slips. It
// travels with the wrist at its neutral roll and turns the jaws once above
// the block.
#include <cmath>

#include "absl/strings/str_cat.h"
#include "tasks.h"

namespace actioncache::sim {
namespace {

constexpr double kBlockLong = 0.045, kBlockNarrow = 0.018, kBlockHeight = 0.025;
constexpr double kPadSize = 0.05;
constexpr double kAlignTolerance = 0.35;  // rad, jaws vs narrow axis
// Jaws across a block's narrow axis hold it.
constexpr GraspRule kAcross{0.02, M_PI / 2, 2, kAlignTolerance};
constexpr double kCruise = 0.07;

const Rgb kBlockColors[3] = {{200, 30, 30}, {30, 170, 40}, {40, 60, 210}};
const char* kBlockNames[3] = {"red", "green", "blue"};
const Rgb kPadColors[2] = {{220, 200, 40}, {150, 60, 170}};
const char* kPadNames[2] = {"yellow", "purple"};

class PickPlaceTask final : public Task {
 public:
  std::string name() const override { return "pick_place"; }

  void Reset(uint64_t seed) override {
    SplitMix64 rng(seed);
    scene_ = Scene{};
    scene_.joints = HomeJoints();
    steps_ = 0;
    held_ = -1;
    target_block_ = static_cast<int>(rng.Uniform(3));
    target_pad_ = static_cast<int>(rng.Uniform(2));
    Place(rng);
    instruction_ = absl::StrCat("put the ", kBlockNames[target_block_],
                                " block on the ", kPadNames[target_pad_],
                                " pad");
  }

  StepResult Step(const Joints& targets) override {
    ++steps_;
    const bool was_closed = JawsClosed(scene_.joints);
    scene_.joints = MoveToward(scene_.joints, targets);
    const ArmPose pose = ForwardKinematics(scene_.joints);
    const bool closed = JawsClosed(scene_.joints);
    if (closed && !was_closed && held_ < 0) TryGrasp(pose);
    if (held_ >= 0) Carry(pose);
    if (!closed && held_ >= 0) {
      if (StepResult r = Release(); r.done) return r;
    }
    if (steps_ >= max_steps()) return {true, false, "ran out of time"};
    return {};
  }

  std::vector<Waypoint> ExpertWaypoints(int mode) const override {
    const Body& block = scene_.bodies[2 + target_block_];
    const Body& pad = scene_.bodies[target_pad_];
    const double turn = mode == 0 ? M_PI / 2 : mode == 1 ? -M_PI / 2 : 0.0;
    const double yaw = block.yaw + turn;
    double roll = WrapAngle(yaw - std::atan2(block.y, block.x));
    // Past the wrist's range the other half-turn is the only way (the two
    // modes coincide for such a layout).
    if (std::abs(roll) > JointLimits()[kRoll].hi) {
      roll = WrapAngle(roll + M_PI);
    }
    return CarryWaypoints(block, 0.012, pad, 0.035, roll, kCruise);
  }

  bool HoldsTarget() const override { return held_ == 2 + target_block_; }
  bool WouldHold(const ArmPose& pose) const override {
    return held_ < 0 &&
           GraspHolds(kAcross, pose, scene_.bodies[2 + target_block_]);
  }
  const Scene& scene() const override { return scene_; }
  const std::string& instruction() const override { return instruction_; }
  int steps() const override { return steps_; }
  int max_steps() const override { return 220; }

 private:
  // Pads first (drawn under the blocks), then blocks, all apart.
  void Place(SplitMix64& rng) {
    for (;;) {
      scene_.bodies.clear();
      for (int i = 0; i < 2; ++i) {
        scene_.bodies.push_back(Body{absl::StrCat(kPadNames[i], " pad"),
                                     Shape::kBox, kPadColors[i],
                                     UniformIn(rng, 0.17, 0.31),
                                     UniformIn(rng, -0.13, 0.13), kPadSize,
                                     kPadSize, 0, 0.002});
      }
      for (int i = 0; i < 3; ++i) {
        scene_.bodies.push_back(Body{
            absl::StrCat(kBlockNames[i], " block"), Shape::kBox,
            kBlockColors[i], UniformIn(rng, 0.17, 0.31),
            UniformIn(rng, -0.13, 0.13), kBlockLong, kBlockNarrow,
            UniformIn(rng, -M_PI / 2, M_PI / 2), kBlockHeight});
      }
      if (Apart()) return;
    }
  }

  bool Apart() const {
    for (size_t i = 0; i < scene_.bodies.size(); ++i) {
      for (size_t j = i + 1; j < scene_.bodies.size(); ++j) {
        const Body &a = scene_.bodies[i], &b = scene_.bodies[j];
        if (std::hypot(a.x - b.x, a.y - b.y) < 0.065) return false;
      }
    }
    return true;
  }

  // The jaws close around a block whose centre is under the tip and whose
  // narrow axis (block yaw + 90 degrees, either way) they are aligned with.
  void TryGrasp(const ArmPose& pose) {
    for (int i = 0; i < 3; ++i) {
      if (GraspHolds(kAcross, pose, scene_.bodies[2 + i])) held_ = 2 + i;
    }
  }

  void Carry(const ArmPose& pose) {
    CarryWith(pose, 0.012, scene_.bodies[held_]);
  }

  StepResult Release() {
    Body& b = scene_.bodies[held_];
    b.z = 0;
    held_ = -1;
    for (int p = 0; p < 2; ++p) {
      if (!Covers(scene_.bodies[p], Centre(b), 0.0)) continue;
      const bool right = &b == &scene_.bodies[2 + target_block_] &&
                         p == target_pad_;
      return {true, right, absl::StrCat("put the ", b.name, " on the ",
                                        scene_.bodies[p].name)};
    }
    return {};
  }

  Scene scene_;
  std::string instruction_;
  int target_block_ = 0, target_pad_ = 0;
  int held_ = -1;  // index into bodies, -1 when nothing is held
  int steps_ = 0;
};

}  // namespace

std::unique_ptr<Task> NewPickPlaceTask() {
  return std::make_unique<PickPlaceTask>();
}

}  // namespace actioncache::sim
