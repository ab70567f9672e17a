// The expert's corrections: labels that, followed in closed loop the way a
// policy's chunks are (a few actions, then a new label), finish the task,
// from the start and from wherever pushes take the arm, in the mode the
// policy is in.
#include "actioncache/sim/expert_corrector.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/expert.h"

namespace actioncache::sim {
namespace {

constexpr int kHorizon = 10;

Joints At(const std::vector<float>& chunk, int k) {
  Joints q;
  for (int j = 0; j < kNumJoints; ++j) q[j] = chunk[k * kNumJoints + j];
  return q;
}

// Follows the corrector's labels, 5 actions of each; every `push_every`
// calls (0: never) the 5 actions are instead a push of the arm joints.
StepResult FollowLabels(Task& task, int push_every, SplitMix64& rng) {
  ExpertCorrector expert(task);
  StepResult r;
  for (int call = 1; !r.done; ++call) {
    auto label = expert.Label(task.scene().joints, {}, kHorizon);
    if (!label.ok()) return {true, false, std::string(label.status().message())};
    Joints push = task.scene().joints;
    const bool pushed = push_every > 0 && call % push_every == 0;
    for (int j = 0; j < kGripper && pushed; ++j) {
      push[j] += 0.1 * (static_cast<double>(rng.Uniform(2001)) / 1000 - 1);
    }
    for (int k = 0; k < 5 && !r.done; ++k) {
      r = task.Step(pushed ? push : At(*label, k));
      expert.Track();
    }
  }
  return r;
}

class CorrectorTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CorrectorTest, LabelsFollowedInClosedLoopFinishTheTask) {
  std::unique_ptr<Task> task = MakeTask(GetParam());
  SplitMix64 rng(3);
  int plain = 0, pushed = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    task->Reset(seed);
    plain += FollowLabels(*task, 0, rng).success;
    task->Reset(seed);
    pushed += FollowLabels(*task, 8, rng).success;
  }
  EXPECT_GE(plain, 19);
  EXPECT_GE(pushed, 18);
}

INSTANTIATE_TEST_SUITE_P(Tasks, CorrectorTest,
                         ::testing::Values("press_button", "pick_place",
                                           "drawer"));

TEST(CorrectorTest, FollowingTheExpertReachesEveryWaypointInItsMode) {
  std::unique_ptr<Task> task = MakeTask("pick_place");
  for (int mode = 0; mode < 2; ++mode) {
    task->Reset(11);
    ExpertCorrector expert(*task);
    auto plan = Expert(*task, mode).Plan();
    ASSERT_TRUE(plan.ok()) << plan.status();
    int same = 0, labelled = 0;
    for (size_t i = 0; i + kHorizon < plan->size(); ++i) {
      std::vector<float> chunk;
      for (int k = 0; k < kHorizon; ++k) {
        chunk.insert(chunk.end(), (*plan)[i + k].begin(), (*plan)[i + k].end());
      }
      auto label = expert.Label(task->scene().joints, chunk, kHorizon);
      ASSERT_TRUE(label.ok()) << label.status();
      ++labelled;
      // The label is the plan's own next target, bar a few steps at some
      // waypoints where the corrector moves on early: within 2 cm of a
      // travel waypoint, or once a turn or the jaws are done.
      const Joints next = At(*label, 0);
      double off = 0;
      for (int j = 0; j < kNumJoints; ++j) {
        off = std::max(off, std::abs(next[j] - (*plan)[i][j]));
      }
      same += off < 1e-3;
      task->Step((*plan)[i]);
      expert.Track();
    }
    EXPECT_GE(same, labelled * 3 / 4) << "mode " << mode;
    const size_t waypoints = task->ExpertWaypoints(mode).size();
    EXPECT_GE(expert.next_waypoint(mode), waypoints - 1) << "mode " << mode;
    EXPECT_LT(expert.next_waypoint(1 - mode), 2u) << "mode " << mode;
  }
}

TEST(CorrectorTest, AnArmThatTurnedAndDescendsEarlyIsToldToGoOnDown) {
  // A policy turns the jaws on the way and comes down 6 mm beside the
  // travel line: the expert's label finishes the descent at the turned
  // roll rather than sending the arm back up to turn again.
  std::unique_ptr<Task> task = MakeTask("pick_place");
  task->Reset(4);
  ExpertCorrector expert(*task);
  const std::vector<Waypoint> w = task->ExpertWaypoints(0);
  const Eigen::Vector3d off{w[1].tip.x() + 0.006, w[1].tip.y(),
                            w[1].tip.z() - 0.02};
  auto path = PlanThrough(task->scene().joints,
                          {{off, w[1].roll, kGripperOpen, 12}});
  ASSERT_TRUE(path.ok()) << path.status();
  for (const Joints& q : *path) {
    task->Step(q);
    expert.Track();
  }
  EXPECT_EQ(expert.next_waypoint(0), 2u);  // heading down to the block
  std::vector<float> chunk(kHorizon * kNumJoints, 0.0f);
  for (int k = 0; k < kHorizon; ++k) {
    std::copy(task->scene().joints.begin(), task->scene().joints.end(),
              chunk.begin() + k * kNumJoints);
  }
  auto label = expert.Label(task->scene().joints, chunk, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  const Joints last = At(*label, kHorizon - 1);
  EXPECT_LT(ForwardKinematics(last).tip.z(), off.z() - 0.01);
  EXPECT_NEAR(last[kRoll], w[1].roll, 1e-6);
  EXPECT_NEAR(At(*label, 0)[kGripper], kGripperOpen, 1e-6);  // then grasps
}

// Brings the arm of pick_place (after Reset(4)) down 1.5 cm along the
// block from the spot of `mode`'s grasp, the jaws open at that mode's roll.
void ComeDownBesideTheSpot(Task& task, ExpertCorrector& expert, int mode) {
  const std::vector<Waypoint> w = task.ExpertWaypoints(mode);
  const double yaw =
      w[1].roll + std::atan2(w[2].tip.y(), w[2].tip.x()) - M_PI / 2;
  const Eigen::Vector3d off{w[2].tip.x() + 0.015 * std::cos(yaw),
                            w[2].tip.y() + 0.015 * std::sin(yaw), w[2].tip.z()};
  auto path = PlanThrough(
      task.scene().joints,
      {{{off.x(), off.y(), w[1].tip.z()}, w[1].roll, kGripperOpen, 0},
       {off, w[1].roll, kGripperOpen, 0}});
  ASSERT_TRUE(path.ok()) << path.status();
  for (const Joints& q : *path) {
    ASSERT_FALSE(task.Step(q).done);
    expert.Track();
  }
}

TEST(CorrectorTest, JawsThatWouldHoldTheBlockOffTheSpotAreToldToShut) {
  // Within the grasp's reach of the block but beyond the expert's spot:
  // the label shuts the jaws rather than moving them to the spot first.
  std::unique_ptr<Task> task = MakeTask("pick_place");
  task->Reset(4);
  ExpertCorrector expert(*task);
  ComeDownBesideTheSpot(*task, expert, 0);
  ASSERT_TRUE(task->WouldHold(ForwardKinematics(task->scene().joints)));
  EXPECT_EQ(expert.next_waypoint(0), 3u);  // the grasp itself
  auto label = expert.Label(task->scene().joints, {}, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  EXPECT_LT(At(*label, kHorizon - 1)[kGripper], 0.3);
}

TEST(CorrectorTest, JawsReadyToGraspInTheOtherModeTakeTheLabelsThere) {
  // The corrector keeps mode 0 from the turn above the block on; the
  // policy turns the other way above the block, then comes down ready to
  // grasp in mode 1.
  std::unique_ptr<Task> task = MakeTask("pick_place");
  task->Reset(4);
  ExpertCorrector expert(*task);
  const double roll0 = task->ExpertWaypoints(0)[2].roll;
  const double roll1 = task->ExpertWaypoints(1)[2].roll;
  ASSERT_GT(std::abs(std::remainder(roll0 - roll1, 2 * M_PI)), 1.0);
  auto plan = Expert(*task, 0).Plan();
  ASSERT_TRUE(plan.ok()) << plan.status();
  size_t turn = 0;  // the first step of mode 0's turn
  while (turn < plan->size() &&
         std::abs((*plan)[turn][kRoll] - (*plan)[0][kRoll]) < 0.05) {
    ++turn;
  }
  ASSERT_GT(turn, 2u);
  ASSERT_LT(turn + kHorizon, plan->size());
  for (size_t i = 0; i + 2 < turn; ++i) {
    task->Step((*plan)[i]);
    expert.Track();
  }
  std::vector<float> turning;
  for (int k = 0; k < kHorizon; ++k) {
    const Joints& q = (*plan)[turn - 2 + k];
    turning.insert(turning.end(), q.begin(), q.end());
  }
  auto kept = expert.Label(task->scene().joints, turning, kHorizon);
  ASSERT_TRUE(kept.ok()) << kept.status();
  ASSERT_NEAR(At(*kept, kHorizon - 1)[kRoll], (*plan)[turn - 2 + kHorizon - 1][kRoll], 1e-6);
  // Turned the other way above the block, not yet ready to grasp.
  const Waypoint turn1 = task->ExpertWaypoints(1)[1];
  auto turned = PlanThrough(task->scene().joints, {turn1});
  ASSERT_TRUE(turned.ok()) << turned.status();
  for (const Joints& q : *turned) {
    ASSERT_FALSE(task->Step(q).done);
    expert.Track();
  }
  ASSERT_FALSE(task->WouldHold(ForwardKinematics(task->scene().joints)));
  auto above = expert.Label(task->scene().joints, turning, kHorizon);
  ASSERT_TRUE(above.ok()) << above.status();
  EXPECT_NEAR(At(*above, kHorizon - 1)[kRoll], roll1, 0.05);
  ComeDownBesideTheSpot(*task, expert, 1);
  auto label = expert.Label(task->scene().joints, turning, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  EXPECT_NEAR(At(*label, kHorizon - 1)[kRoll], roll1, 0.05);
}

TEST(CorrectorTest, JawsThatHoldTheBlockOffTheSpotAreToldToLiftIt) {
  // A policy shuts the jaws 1.5 cm along the block from the expert's spot,
  // beyond the spot's reach but within the grasp's: the block is held, and
  // the label carries it on instead of opening the jaws at the spot again.
  std::unique_ptr<Task> task = MakeTask("pick_place");
  task->Reset(4);
  ExpertCorrector expert(*task);
  const std::vector<Waypoint> w = task->ExpertWaypoints(0);
  const double yaw =
      w[1].roll + std::atan2(w[2].tip.y(), w[2].tip.x()) - M_PI / 2;
  const Eigen::Vector3d off{w[2].tip.x() + 0.015 * std::cos(yaw),
                            w[2].tip.y() + 0.015 * std::sin(yaw), w[2].tip.z()};
  auto path = PlanThrough(
      task->scene().joints,
      {{{off.x(), off.y(), w[1].tip.z()}, w[1].roll, kGripperOpen, 0},
       {off, w[1].roll, kGripperOpen, 0},
       {off, w[1].roll, kGripperClosed, 12}});
  ASSERT_TRUE(path.ok()) << path.status();
  for (const Joints& q : *path) {
    ASSERT_FALSE(task->Step(q).done);
    expert.Track();
  }
  ASSERT_TRUE(task->HoldsTarget());
  EXPECT_EQ(expert.next_waypoint(0), 4u);  // the lift after the grasp
  auto label = expert.Label(task->scene().joints, {}, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  for (int k = 0; k < kHorizon; ++k) {
    EXPECT_NEAR(At(*label, k)[kGripper], kGripperClosed, 1e-6) << "step " << k;
  }
  EXPECT_GT(ForwardKinematics(At(*label, kHorizon - 1)).tip.z(),
            off.z() + 0.02);
}

TEST(CorrectorTest, ACubeLetGoOfInTheTrayOffTheSpotIsLeftThere) {
  // The jaws open 1.5 cm beside the expert's spot over the tray: the cube
  // falls into the tray all the same, and the label goes on to shut the
  // drawer instead of going back for the cube.
  std::unique_ptr<Task> task = MakeTask("drawer");
  task->Reset(5);
  ExpertCorrector expert(*task);
  const size_t release = 7;  // the jaws open over the tray
  for (int step = 0; expert.next_waypoint(0) < release && step < 300; ++step) {
    auto label = expert.Label(task->scene().joints, {}, kHorizon);
    ASSERT_TRUE(label.ok()) << label.status();
    ASSERT_FALSE(task->Step(At(*label, 0)).done);
    expert.Track();
  }
  ASSERT_TRUE(task->HoldsTarget());
  const Joints q = task->scene().joints;
  const Eigen::Vector3d tip = ForwardKinematics(q).tip;
  const Eigen::Vector3d off{tip.x(), tip.y() + 0.015, tip.z()};
  auto path = PlanThrough(q, {{off, q[kRoll], kGripperClosed, 0},
                              {off, q[kRoll], kGripperOpen, 12}});
  ASSERT_TRUE(path.ok()) << path.status();
  for (const Joints& p : *path) {
    ASSERT_FALSE(task->Step(p).done);
    expert.Track();
  }
  ASSERT_TRUE(task->TargetPlaced());
  EXPECT_EQ(expert.next_waypoint(0), release + 1);
  auto label = expert.Label(task->scene().joints, {}, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  EXPECT_GT(ForwardKinematics(At(*label, kHorizon - 1)).tip.z(), off.z());
}

TEST(CorrectorTest, ADroppedBlockIsGraspedAgainWhereItLies) {
  std::unique_ptr<Task> task = MakeTask("pick_place");
  task->Reset(2);
  ExpertCorrector expert(*task);
  // Follow the labels until the block is lifted and on its way.
  for (int step = 0; expert.next_waypoint(0) < 5 && step < 200; ++step) {
    auto label = expert.Label(task->scene().joints, {}, kHorizon);
    ASSERT_TRUE(label.ok()) << label.status();
    ASSERT_FALSE(task->Step(At(*label, 0)).done);
    expert.Track();
  }
  ASSERT_TRUE(task->HoldsTarget());
  // Open the jaws on the way: the block falls where it is.
  Joints open = task->scene().joints;
  open[kGripper] = kGripperOpen;
  for (int i = 0; i < 12; ++i) ASSERT_FALSE(task->Step(open).done);
  ASSERT_FALSE(task->HoldsTarget());
  expert.Track();
  EXPECT_EQ(expert.next_waypoint(0), 2u);  // the spot above the block
  const Eigen::Vector3d tip = ForwardKinematics(task->scene().joints).tip;
  const Body* block = nullptr;
  for (const Body& b : task->scene().bodies) {
    if (task->instruction().find(b.name) != std::string::npos &&
        b.name.find("block") != std::string::npos) {
      block = &b;
    }
  }
  ASSERT_NE(block, nullptr);
  auto label = expert.Label(task->scene().joints, {}, kHorizon);
  ASSERT_TRUE(label.ok()) << label.status();
  const Eigen::Vector3d to = ForwardKinematics(At(*label, kHorizon - 1)).tip;
  auto to_block = [&](const Eigen::Vector3d& p) {
    return std::hypot(p.x() - block->x, p.y() - block->y, p.z() - 0.012);
  };
  EXPECT_LT(to_block(to), to_block(tip) - 0.01);
  EXPECT_GT(At(*label, 0)[kGripper], 1.0);  // jaws open to grasp again
}

TEST(CorrectorTest, KeepsTheModeThePolicyBeganIn) {
  std::unique_ptr<Task> task = MakeTask("press_button");
  task->Reset(7);
  ExpertCorrector expert(*task);
  auto chunk_of = [&](int mode) {
    auto plan = Expert(*task, mode).Plan();
    std::vector<float> chunk;
    for (int k = 0; k < kHorizon; ++k) {
      chunk.insert(chunk.end(), (*plan)[k].begin(), (*plan)[k].end());
    }
    return chunk;
  };
  const std::vector<float> left = chunk_of(0), right = chunk_of(1);
  ASSERT_NE(left, right);  // the sides of the post part at once
  auto first = expert.Label(task->scene().joints, right, kHorizon);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(*first, right);
  // The policy wavers towards the other side: the label stays.
  auto second = expert.Label(task->scene().joints, left, kHorizon);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(*second, right);
}

// press_button 7's expert chunks from the start, one per side of the post.
std::vector<float> StartChunk(const Task& task, int mode) {
  auto plan = Expert(task, mode).Plan();
  std::vector<float> chunk;
  for (int k = 0; k < kHorizon; ++k) {
    chunk.insert(chunk.end(), (*plan)[k].begin(), (*plan)[k].end());
  }
  return chunk;
}

TEST(CorrectorTest, DrawsAModeWhereThePolicyHasNotTakenOneAndKeepsATakenOne) {
  std::unique_ptr<Task> task = MakeTask("press_button");
  task->Reset(7);
  const std::vector<float> left = StartChunk(*task, 0), right = StartChunk(*task, 1);
  ASSERT_NE(left, right);
  // A chunk 40% of the way from left to right has not taken a side
  // (decided = 0.5: within a third of the way of one).
  std::vector<float> between(left.size());
  for (size_t i = 0; i < left.size(); ++i) {
    between[i] = 0.6f * left[i] + 0.4f * right[i];
  }
  ModeChoice choice;
  choice.draw_undecided = true;
  int drew_left = 0, drew_right = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    choice.seed = seed;
    ExpertCorrector expert(*task, 2, ReachTolerance{}, choice);
    for (int call = 0; call < 3; ++call) {  // nothing is kept meanwhile
      auto label = expert.Label(task->scene().joints, between, kHorizon);
      ASSERT_TRUE(label.ok()) << label.status();
      ASSERT_TRUE(*label == left || *label == right);
      (*label == left ? drew_left : drew_right) += 1;
    }
  }
  EXPECT_GT(drew_left, 30);
  EXPECT_GT(drew_right, 30);
  // A chunk near one side has taken it, and keeps it.
  std::vector<float> near_right(left.size());
  for (size_t i = 0; i < left.size(); ++i) {
    near_right[i] = 0.1f * left[i] + 0.9f * right[i];
  }
  ExpertCorrector expert(*task, 2, ReachTolerance{}, choice);
  EXPECT_EQ(*expert.Label(task->scene().joints, near_right, kHorizon), right);
  for (int call = 0; call < 3; ++call) {
    EXPECT_EQ(*expert.Label(task->scene().joints, between, kHorizon), right);
  }
  // By default the nearest is taken at once, even from between.
  ExpertCorrector nearest(*task);
  EXPECT_EQ(*nearest.Label(task->scene().joints, between, kHorizon), left);
  EXPECT_EQ(*nearest.Label(task->scene().joints, right, kHorizon), left);
}

TEST(CorrectorTest, RefusesAChunkOfTheWrongSize) {
  std::unique_ptr<Task> task = MakeTask("press_button");
  task->Reset(0);
  ExpertCorrector expert(*task);
  EXPECT_FALSE(expert.Label(task->scene().joints, std::vector<float>(7), 10).ok());
}

}  // namespace
}  // namespace actioncache::sim
