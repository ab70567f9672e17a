// Expert labels for states a policy visits (DAgger): the expert watches a
// policy run, keeps track for each of its modes of which waypoints the arm
// has reached in order, and labels a state with the joint targets it would
// command from there, in the mode nearest to what the policy is doing.
// Trained on, these labels teach the recoveries from the policy's own
// mistakes (a grasp beside the block, a descent before the post is
// passed) that demonstrations, even pushed ones, rarely show.
//
//   ExpertCorrector expert(task);        // after task.Reset(seed)
//   expert.Track(task.scene().joints);   // after every step
//   auto label = expert.Label(task.scene().joints, policy_chunk, H);
//
// Thread-safety: an ExpertCorrector is used from one thread.
#ifndef ACTIONCACHE_SIM_EXPERT_CORRECTOR_H_
#define ACTIONCACHE_SIM_EXPERT_CORRECTOR_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {

// When the arm counts as past a waypoint. A waypoint the expert stops at
// (one with a reach or a hold) asks for its roll and jaws. A waypoint with
// a reach (Waypoint::reach) must be reached within it; any other within
// `travel`, or passed:
// the arm is already on the straight travel to the next waypoint, within
// `path` of it. Waypoints without a reach may be skipped when the arm is
// past a later one (up to the next with a reach): a policy that cuts a
// corner, or turns the wrist on the way, is not sent back.
struct ReachTolerance {
  double travel = 0.02;   // m, to a waypoint without a reach
  double path = 0.02;     // m, off the travel to the next waypoint
  double roll = 0.15;     // rad
  double gripper = 0.1;   // rad of the jaws' joint
};

// How Label picks a mode where the modes part. By default the mode nearest
// the policy's chunk, kept from then on. With `draw_undecided`, a chunk
// that has not taken a mode (its distance to the nearest mode's targets
// above `decided` times its distance to the next) gets a mode drawn at
// random, as the demonstrations draw one per episode, and nothing is kept
// until a chunk has taken one: the labels stay as multimodal as the
// demonstrations where the policy has not chosen.
struct ModeChoice {
  bool draw_undecided = false;
  double decided = 0.5;
  uint64_t seed = 0;  // of the draws
};

class ExpertCorrector {
 public:
  // Takes the task's waypoints for modes 0 .. modes - 1 now, as the expert
  // plans once per episode; starts tracking from the arm's pose.
  // `task` must outlive the corrector.
  explicit ExpertCorrector(const Task& task, int modes = 2,
                           ReachTolerance tolerance = {},
                           ModeChoice choice = {});

  // Advances every mode past the waypoints the arm is past now, in order
  // (see ReachTolerance). The spot before a grasp is also past once jaws
  // shutting there would hold the named body (Task::WouldHold) at the
  // mode's grasp roll; a grasp counts only once the jaws hold it, and then
  // wherever they shut; a release counts once the body lies where the
  // task wants it, wherever it was let go of. A mode goes back to the spot
  // before a grasp when the jaws have shut on nothing (or let go
  // elsewhere before the release), and to a spot the arm has left while
  // its jaws were still to close or open where they would not hold. Jaws
  // turned to another mode's grasp roll than the mode kept, once that
  // mode is past its turn, switch the labels to that mode.
  void Track();

  // The expert's next `horizon` targets from `q` (horizon x kNumJoints,
  // flattened). While the modes' targets agree any will do; the first
  // time they part (which side of the post, which way to turn the
  // wrist), the mode whose targets are nearest `policy_chunk` (same size;
  // empty: the first) is chosen and kept for the episode, as the expert
  // keeps one mode per demonstration: a policy wavering between modes
  // is taught to finish the one it began, not to switch back and forth
  // (see ModeChoice for chunks that have not begun one).
  // Out of reach: OUT_OF_RANGE.
  absl::StatusOr<std::vector<float>> Label(
      const Joints& q, absl::Span<const float> policy_chunk, int horizon);

  // Index of the first waypoint `mode` has not reached (its count when
  // it has reached all).
  size_t next_waypoint(int mode) const { return next_[mode]; }

 private:
  // Whether the arm at `q` is past w[k].
  bool Past(const Joints& q, const std::vector<Waypoint>& w, size_t k) const;
  // Whether a chunk at squared distances `d` from the modes' targets has
  // taken the mode `nearest` (ModeChoice::decided).
  bool Decided(const std::vector<double>& d, int nearest) const;
  absl::StatusOr<std::vector<float>> Targets(const Joints& q, int mode,
                                             int horizon) const;

  // Where each mode's grasp (jaws shutting on a spot) and release are,
  // or the waypoint count if it has none.
  struct Grasp {
    size_t grasp, release;
  };
  void Regress(int mode);
  bool AtGraspRoll(int mode) const;
  bool ReadyToGrasp(int mode) const;
  void SkipHeldGrasp(int mode);
  void FollowGraspMode();

  const Task& task_;
  std::vector<std::vector<Waypoint>> waypoints_;
  std::vector<Grasp> grasps_;
  std::vector<size_t> next_;
  int mode_ = -1;  // the mode kept, once chosen
  ReachTolerance tolerance_;
  ModeChoice choice_;
  SplitMix64 draws_;
};

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_EXPERT_CORRECTOR_H_
