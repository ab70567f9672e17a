#include "actioncache/sim/expert_corrector.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "actioncache/sim/expert.h"
#include "tasks.h"

namespace actioncache::sim {
namespace {

// Distance from p to the segment a -> b, and where along it p lies
// (0 at a, 1 at b, unclamped).
double ToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b, double& along) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = Dot(ab, ab);
  along = len2 > 0 ? Dot(p - a, ab) / len2 : 0;
  const double t = std::clamp(along, 0.0, 1.0);
  return Distance(p, a + t * ab);
}

}  // namespace

ExpertCorrector::ExpertCorrector(const Task& task, int modes,
                                 ReachTolerance tolerance, ModeChoice choice)
    : task_(task),
      next_(modes, 0),
      tolerance_(tolerance),
      choice_(choice),
      draws_(choice.seed) {
  for (int m = 0; m < modes; ++m) {
    waypoints_.push_back(task.ExpertWaypoints(m));
    const std::vector<Waypoint>& w = waypoints_.back();
    Grasp g{w.size(), w.size()};
    for (size_t k = 1; k < w.size(); ++k) {
      if (w[k].reach <= 0 || w[k].gripper == w[k - 1].gripper) continue;
      const bool shuts = w[k].gripper < w[k - 1].gripper;
      if (shuts && g.grasp == w.size()) g.grasp = k;
      if (!shuts && g.grasp < k && g.release == w.size()) g.release = k;
    }
    grasps_.push_back(g);
  }
  Track();
}

bool ExpertCorrector::Past(const Joints& q, const std::vector<Waypoint>& w,
                           size_t k) const {
  // A waypoint the expert stops at (to grasp, let go, push or turn) asks
  // for its roll and jaws; on the way by, they may still be moving.
  const bool stop = w[k].reach > 0 || w[k].hold > 0;
  if (stop && (std::abs(WrapAngle(q[kRoll] - w[k].roll)) >= tolerance_.roll ||
               std::abs(q[kGripper] - w[k].gripper) >= tolerance_.gripper)) {
    return false;
  }
  const Eigen::Vector3d tip = ForwardKinematics(q).tip;
  const double d = Distance(tip, w[k].tip);
  if (w[k].reach > 0) return d < w[k].reach;
  if (d < tolerance_.travel) return true;
  if (k + 1 == w.size()) return false;
  double along = 0;
  return ToSegment(tip, w[k].tip, w[k + 1].tip, along) < tolerance_.path &&
         along > 0;
}

void ExpertCorrector::Regress(int mode) {
  std::vector<Waypoint>& w = waypoints_[mode];
  const Grasp& g = grasps_[mode];
  size_t& k = next_[mode];
  const Joints& q = task_.scene().joints;
  // The body let go of where the task wants it, however far from the
  // release's spot: on from the release (the task will not let the jaws
  // take it back).
  if (task_.TargetPlaced() && g.release < w.size() && k <= g.release) {
    k = g.release + 1;
    return;
  }
  // Jaws shut on nothing, or the body let go of elsewhere before its
  // release: back to the spot before the grasp, where the jaws open
  // again, replanned for wherever the body now lies.
  if (k > g.grasp && k < g.release && !task_.HoldsTarget()) {
    w = task_.ExpertWaypoints(mode);
    k = g.grasp - 1;
  }
  // Jaws still closing (or opening) on a spot the arm has since left
  // (pushed away) where they would not hold the body: back to the spot
  // before they finish.
  if (k > 0 && k < w.size() && w[k].reach > 0 && w[k - 1].reach > 0 &&
      w[k].gripper != w[k - 1].gripper && !ReadyToGrasp(mode) &&
      Distance(ForwardKinematics(q).tip, w[k - 1].tip) >= w[k - 1].reach) {
    --k;
  }
}

// The modes' grasp rolls lie a quarter or a half turn apart, so the
// jaws' roll tells which mode a grasp is in.
bool ExpertCorrector::AtGraspRoll(int mode) const {
  const std::vector<Waypoint>& w = waypoints_[mode];
  const size_t grasp = grasps_[mode].grasp;
  if (grasp >= w.size()) return false;
  const double roll = task_.scene().joints[kRoll];
  return std::abs(WrapAngle(roll - w[grasp].roll)) < M_PI / 4;
}

// Jaws at this mode's grasp roll that would hold the body if they shut
// now, however far from the expert's spot (the task's grasp reach is
// wider than the spot's).
bool ExpertCorrector::ReadyToGrasp(int mode) const {
  return AtGraspRoll(mode) &&
         task_.WouldHold(ForwardKinematics(task_.scene().joints));
}

// Jaws that hold the body at this mode's grasp roll have grasped it,
// wherever they shut: on from the lift, rather than back to the spot to
// open and grasp again.
void ExpertCorrector::SkipHeldGrasp(int mode) {
  const size_t grasp = grasps_[mode].grasp;
  size_t& k = next_[mode];
  if (task_.HoldsTarget() && AtGraspRoll(mode) && k <= grasp) k = grasp + 1;
}

// A policy that has turned its jaws to another mode's grasp roll than the
// mode kept (that mode is past its turn: at the spot before its grasp or
// beyond), or grasps there, is in that mode now: the labels follow it
// there rather than turn the jaws half a turn back.
void ExpertCorrector::FollowGraspMode() {
  if (mode_ < 0 || AtGraspRoll(mode_)) return;
  for (size_t m = 0; m < waypoints_.size(); ++m) {
    const int mode = static_cast<int>(m);
    const size_t grasp = grasps_[m].grasp;
    if (AtGraspRoll(mode) && next_[m] + 1 >= grasp) mode_ = mode;
  }
}

void ExpertCorrector::Track() {
  const Joints& q = task_.scene().joints;
  for (size_t m = 0; m < waypoints_.size(); ++m) {
    Regress(static_cast<int>(m));
    SkipHeldGrasp(static_cast<int>(m));
    const std::vector<Waypoint>& w = waypoints_[m];
    const size_t grasp = grasps_[m].grasp;
    size_t& k = next_[m];
    for (;;) {
      // The furthest waypoint the arm is past, up to the next that must be
      // met itself.
      size_t past = w.size();
      for (size_t j = k; j < w.size(); ++j) {
        // A grasp is past only once the jaws hold the body; the spot
        // before it, also once they are ready to grasp.
        if (Past(q, w, j) && (j != grasp || task_.HoldsTarget())) past = j;
        if (j + 1 == grasp && ReadyToGrasp(static_cast<int>(m))) past = j;
        if (w[j].reach > 0) break;
      }
      if (past == w.size()) break;
      k = past + 1;
    }
  }
  FollowGraspMode();
}

absl::StatusOr<std::vector<float>> ExpertCorrector::Targets(
    const Joints& q, int mode, int horizon) const {
  const std::vector<Waypoint>& w = waypoints_[mode];
  // Past the last waypoint the expert stays at it.
  size_t k = std::min(next_[mode], w.size() - 1);
  std::vector<Joints> plan;
  Joints at = q;
  for (; k < w.size() && static_cast<int>(plan.size()) < horizon; ++k) {
    auto segment = PlanThrough(at, {w[k]});
    if (!segment.ok()) return segment.status();
    plan.insert(plan.end(), segment->begin(), segment->end());
    at = plan.back();
  }
  std::vector<float> chunk;
  for (int i = 0; i < horizon; ++i) {
    const Joints& t = plan[std::min<size_t>(i, plan.size() - 1)];
    chunk.insert(chunk.end(), t.begin(), t.end());
  }
  return chunk;
}

absl::StatusOr<std::vector<float>> ExpertCorrector::Label(
    const Joints& q, absl::Span<const float> policy_chunk, int horizon) {
  const size_t size = static_cast<size_t>(horizon) * kNumJoints;
  if (!policy_chunk.empty() && policy_chunk.size() != size) {
    return absl::InvalidArgumentError("policy chunk is not horizon x joints");
  }
  if (mode_ >= 0) return Targets(q, mode_, horizon);
  std::vector<std::vector<float>> chunks;
  for (size_t m = 0; m < waypoints_.size(); ++m) {
    auto chunk = Targets(q, static_cast<int>(m), horizon);
    if (!chunk.ok()) return chunk.status();
    chunks.push_back(*std::move(chunk));
  }
  // Modes part once their targets differ by more than a small step.
  constexpr double kPart = 0.05;  // rad, any joint
  bool parted = false;
  std::vector<double> d(chunks.size(), 0.0);  // squared, to policy_chunk
  for (size_t m = 0; m < chunks.size(); ++m) {
    for (size_t i = 0; i < size; ++i) {
      parted |= std::abs(chunks[m][i] - chunks[0][i]) > kPart;
      if (!policy_chunk.empty()) {
        d[m] += (chunks[m][i] - policy_chunk[i]) * (chunks[m][i] - policy_chunk[i]);
      }
    }
  }
  const int nearest =
      static_cast<int>(std::min_element(d.begin(), d.end()) - d.begin());
  if (!parted) return chunks[nearest];
  if (choice_.draw_undecided && !Decided(d, nearest)) {
    return chunks[draws_.Uniform(chunks.size())];
  }
  mode_ = nearest;
  return chunks[nearest];
}

bool ExpertCorrector::Decided(const std::vector<double>& d, int nearest) const {
  double next = std::numeric_limits<double>::infinity();
  for (size_t m = 0; m < d.size(); ++m) {
    if (static_cast<int>(m) != nearest) next = std::min(next, d[m]);
  }
  return d[nearest] <= choice_.decided * choice_.decided * next;
}

}  // namespace actioncache::sim
