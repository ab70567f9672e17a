// The simulated SO-101: kinematics, the press-button task's rules, and the
// scripted expert's multimodality (either mode succeeds, their average
// fails).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "actioncache/sim/demos.h"
#include "actioncache/sim/expert.h"
#include "actioncache/sim/observation.h"
#include "actioncache/sim/so101.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {
namespace {

StepResult RunPlan(Task& task, const std::vector<Joints>& plan) {
  StepResult r;
  for (size_t i = 0; !r.done; ++i) {
    r = task.Step(plan[std::min(i, plan.size() - 1)]);
  }
  return r;
}

TEST(So101Test, InverseKinematicsReachesTheWorkspace) {
  for (double x = 0.14; x <= 0.34; x += 0.02) {
    for (double y = -0.15; y <= 0.15; y += 0.03) {
      for (double z : {0.0, 0.03, 0.07}) {
        auto q = InverseKinematicsDown({x, y, z}, 0.3, 0.5);
        ASSERT_TRUE(q.has_value()) << x << " " << y << " " << z;
        const ArmPose p = ForwardKinematics(*q);
        EXPECT_NEAR(p.tip.x(), x, 1e-9);
        EXPECT_NEAR(p.tip.y(), y, 1e-9);
        EXPECT_NEAR(p.tip.z(), z, 1e-9);
        EXPECT_GT(p.tool_angle, M_PI - 0.95);  // pointing down-ish
        EXPECT_EQ(Clamp(*q), *q);
      }
    }
  }
  EXPECT_FALSE(InverseKinematicsDown({0.6, 0, 0}, 0, 0).has_value());
}

TEST(So101Test, JointsMoveAtBoundedSpeedWithinLimits) {
  Joints q = HomeJoints();
  Joints far = q;
  far[kPan] = 5.0;  // beyond the limit
  for (int i = 0; i < 100; ++i) {
    const Joints next = MoveToward(q, far);
    EXPECT_LE(std::abs(next[kPan] - q[kPan]), kMaxJointStep + 1e-12);
    q = next;
  }
  EXPECT_DOUBLE_EQ(q[kPan], JointLimits()[kPan].hi);
}

TEST(So101Test, TableStopsTheTip) {
  std::optional<Joints> below = InverseKinematicsDown({0.25, 0.0, -0.04}, 0, 0);
  ASSERT_TRUE(below.has_value());
  Joints q = HomeJoints();
  for (int i = 0; i < 100; ++i) {
    q = MoveToward(q, *below);
    ASSERT_GE(ForwardKinematics(q).tip.z(), 0.0) << "step " << i;
  }
  EXPECT_LT(ForwardKinematics(q).tip.z(), 0.01);  // resting on the surface
}

TEST(PressButtonTest, LayoutIsDeterministicBySeed) {
  auto a = MakeTask("press_button"), b = MakeTask("press_button");
  a->Reset(7);
  b->Reset(7);
  EXPECT_EQ(a->instruction(), b->instruction());
  ASSERT_EQ(a->scene().bodies.size(), 4u);
  EXPECT_EQ(a->scene().bodies[0].x, b->scene().bodies[0].x);
  b->Reset(8);
  EXPECT_NE(a->scene().bodies[0].x, b->scene().bodies[0].x);
}

class ExpertTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExpertTest, EitherModeSucceedsTheirAverageFails) {
  auto task = MakeTask(GetParam());
  ASSERT_TRUE(task);
  int mode_ok[2] = {0, 0}, average_ok = 0;
  constexpr int kSeeds = 60;
  for (int seed = 0; seed < kSeeds; ++seed) {
    for (int mode : {0, 1, -1}) {
      task->Reset(seed);
      auto plan = PlanThrough(task->scene().joints,
                              task->ExpertWaypoints(mode));
      ASSERT_TRUE(plan.ok()) << plan.status() << " seed " << seed;
      const StepResult r = RunPlan(*task, *plan);
      if (mode >= 0) mode_ok[mode] += r.success;
      if (mode < 0) average_ok += r.success;
    }
  }
  EXPECT_GE(mode_ok[0], kSeeds * 95 / 100);
  EXPECT_GE(mode_ok[1], kSeeds * 95 / 100);
  EXPECT_LE(average_ok, kSeeds * 10 / 100);
}

INSTANTIATE_TEST_SUITE_P(AllTasks, ExpertTest,
                         ::testing::ValuesIn(TaskNames()));

// The grasping experts travel with the wrist at its neutral roll and turn
// the jaws only once above the object, before descending to it.
class TurnAboveTest : public ::testing::TestWithParam<std::string> {};

TEST_P(TurnAboveTest, RollStaysNeutralUntilAboveTheObject) {
  auto task = MakeTask(GetParam());
  ASSERT_TRUE(task);
  int turns = 0;
  for (int seed = 0; seed < 10; ++seed) {
    for (int mode : {0, 1}) {
      task->Reset(seed);
      const std::vector<Waypoint> w = task->ExpertWaypoints(mode);
      const Eigen::Vector3d above = w[0].tip;
      auto plan = PlanThrough(task->scene().joints, w);
      ASSERT_TRUE(plan.ok()) << plan.status();
      Joints q = task->scene().joints;
      bool turned = false;
      for (size_t i = 0; i < plan->size() && !turned; ++i) {
        const Joints next = MoveToward(q, (*plan)[i]);
        const ArmPose p = ForwardKinematics(next);
        const double off =
            std::hypot(p.tip.x() - above.x(), p.tip.y() - above.y());
        if (next[kRoll] != HomeJoints()[kRoll]) {
          EXPECT_LT(off, 1e-3) << "turning before reaching the object";
          EXPECT_NEAR(p.tip.z(), above.z(), 1e-3) << "turning while descending";
          turned = true;
        }
        q = next;
      }
      turns += turned;
      EXPECT_EQ(w[2].roll, w[1].roll);  // descends with the turned jaws
    }
  }
  EXPECT_GE(turns, 18);  // nearly every layout needs a turn
}

INSTANTIATE_TEST_SUITE_P(GraspingTasks, TurnAboveTest,
                         ::testing::Values("pick_place", "drawer"));

TEST(PickPlaceTest, JawsAlongTheBlockDoNotHoldIt) {
  auto task = MakeTask("pick_place");
  task->Reset(11);
  // The average of the two modes closes the jaws along the block: the
  // block stays on the table.
  auto plan = PlanThrough(task->scene().joints, task->ExpertWaypoints(-1));
  ASSERT_TRUE(plan.ok());
  std::vector<Body> before = task->scene().bodies;
  StepResult r;
  for (size_t i = 0; i < plan->size() && !r.done; ++i) r = task->Step((*plan)[i]);
  EXPECT_FALSE(r.success);
  int moved = 0;
  for (size_t i = 0; i < before.size(); ++i) {
    moved += before[i].x != task->scene().bodies[i].x;
  }
  EXPECT_EQ(moved, 0);
}

TEST(PressButtonTest, PressingAnotherButtonFails) {
  auto task = MakeTask("press_button");
  task->Reset(3);
  const std::string target = task->instruction();
  // Find a button that is not the target and press it from above.
  for (int i = 0; i < 3; ++i) {
    // A copy: Reset rebuilds the scene's bodies.
    const Body b = task->scene().bodies[i];
    if (target.find(b.name) != std::string::npos) continue;
    task->Reset(3);
    auto plan = PlanThrough(task->scene().joints,
                            {{{b.x, b.y, 0.2}, 0, kGripperClosed},
                             {{b.x, b.y, 0.004}, 0, kGripperClosed}});
    ASSERT_TRUE(plan.ok());
    const StepResult r = RunPlan(*task, *plan);
    EXPECT_TRUE(r.done);
    EXPECT_FALSE(r.success) << r.reason;
    return;
  }
}

TEST(PressButtonTest, DoingNothingRunsOutOfTime) {
  auto task = MakeTask("press_button");
  task->Reset(1);
  StepResult r;
  while (!r.done) r = task->Step(HomeJoints());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(task->steps(), task->max_steps());
}

TEST(ObservationTest, CarriesCamerasJointsAndInstruction) {
  auto task = MakeTask("pick_place");
  task->Reset(4);
  const SimObservation o = Observe(*task);
  EXPECT_EQ(o.overhead.rgb.size(), 64u * 64 * 3);
  EXPECT_EQ(o.wrist.rgb.size(), 64u * 64 * 3);
  EXPECT_FLOAT_EQ(o.state[kElbow], static_cast<float>(HomeJoints()[kElbow]));
  EXPECT_EQ(o.instruction, task->instruction());
  // Another layout looks different from overhead.
  task->Reset(5);
  EXPECT_NE(Observe(*task).overhead.rgb, o.overhead.rgb);
}

TEST(DemosTest, PushedExpertRecoversAndKeepsOnlyItsOwnSteps) {
  DemoOptions plain, pushed;
  plain.layouts = pushed.layouts = 6;
  plain.perturb_probability = 0;
  pushed.perturb_probability = 0.05;
  const DemoSet a = CollectDemos(plain), b = CollectDemos(pushed);
  EXPECT_EQ(a.perturbations, 0);
  EXPECT_EQ(a.successes, a.episodes);
  EXPECT_GT(b.perturbations, 10);
  EXPECT_GE(b.successes, b.episodes * 2 / 3);  // recovery usually works
  // Pushed steps are left out, recoveries kept: the data differs.
  ASSERT_FALSE(b.samples.empty());
  EXPECT_NE(a.samples.size(), b.samples.size());
}

TEST(DemosTest, PushesNeverGraspOrDropAtRandom) {
  // Pushes that start only while the jaws are still and hold them leave
  // the grasps to the replanned expert, even frequent large ones.
  DemoOptions o;
  o.tasks = {"pick_place"};
  o.layouts = 20;
  o.perturb_probability = 0.1;
  o.perturb_roll_scale = 0.5;
  o.hold_jaws_in_pushes = true;
  const DemoSet d = CollectDemos(o);
  EXPECT_GT(d.perturbations, 100);
  EXPECT_GE(d.successes, d.episodes - 1);
}

TEST(DemosTest, ArrivalPushesComeOnlyWhileReachingWithOpenJaws) {
  DemoOptions o;
  o.layouts = 10;
  o.perturb_probability = 0;
  o.arrival_push_probability = 1;
  o.tasks = {"press_button"};  // the jaws stay shut on the way to a button
  EXPECT_EQ(CollectDemos(o).perturbations, 0);
  o.hold_jaws_in_pushes = true;
  o.tasks = {"pick_place"};  // above the block, and turned there
  const DemoSet d = CollectDemos(o);
  EXPECT_GE(d.perturbations, d.episodes);
  EXPECT_LE(d.perturbations, 2 * d.episodes);
  EXPECT_GE(d.successes, d.episodes - 1);
}

// How many samples show the arm at its home posture (each episode's first
// step, unless something moved the arm before it was kept).
int SamplesAtHome(const DemoSet& d) {
  int n = 0;
  for (const DemoSample& s : d.samples) {
    bool home = true;
    for (int j = 0; j < kNumJoints; ++j) {
      home = home && std::abs(s.observation.state[j] - HomeJoints()[j]) < 1e-6;
    }
    n += home;
  }
  return n;
}

TEST(DemosTest, HesitationsStartWhereTheModesPartAndAreNotKept) {
  DemoOptions o;
  o.layouts = 10;
  o.perturb_probability = 0;
  o.tasks = {"press_button"};  // the modes part at the first waypoint
  const DemoSet plain = CollectDemos(o);
  o.hesitate_probability = 1;
  const DemoSet hesitant = CollectDemos(o);
  EXPECT_EQ(plain.hesitations, 0);
  EXPECT_EQ(SamplesAtHome(plain), plain.successes);
  EXPECT_EQ(hesitant.hesitations, hesitant.episodes);
  EXPECT_GE(hesitant.successes, hesitant.episodes * 7 / 10);
  // The hesitation comes first and is left out; the recovery is kept.
  EXPECT_EQ(SamplesAtHome(hesitant), 0);
  ASSERT_FALSE(hesitant.samples.empty());
  // pick_place's modes part above the block, after the reach from home.
  o.tasks = {"pick_place"};
  const DemoSet pick = CollectDemos(o);
  EXPECT_EQ(pick.hesitations, pick.episodes);
  EXPECT_EQ(SamplesAtHome(pick), pick.successes);
  EXPECT_GE(pick.successes, pick.episodes * 7 / 10);
  // Only the tasks named hesitate.
  o.tasks = {"press_button", "pick_place"};
  o.hesitate_tasks = {"pick_place"};
  EXPECT_EQ(CollectDemos(o).hesitations, o.layouts);
}

}  // namespace
}  // namespace actioncache::sim
