#include "actioncache/sim/demos.h"

#include <algorithm>
#include <cmath>

#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/expert.h"
#include "tasks.h"

namespace actioncache::sim {
namespace {

// One planned control step and the index of the waypoint it heads for.
struct PlannedStep {
  Joints q;
  size_t waypoint = 0;
};
using Plan = std::vector<PlannedStep>;

// The expert's plan from `from` through waypoints[first..].
absl::StatusOr<Plan> PlanFrom(const Joints& from,
                              const std::vector<Waypoint>& waypoints,
                              size_t first) {
  Plan plan;
  Joints at = from;
  for (size_t k = first; k < waypoints.size(); ++k) {
    auto segment = PlanThrough(at, {waypoints[k]});
    if (!segment.ok()) return segment.status();
    for (const Joints& q : *segment) plan.push_back({q, k});
    at = segment->back();
  }
  if (plan.empty()) return absl::FailedPreconditionError("empty plan");
  return plan;
}

std::vector<float> Chunk(const Plan& plan, size_t from, int h) {
  std::vector<float> chunk;
  for (int i = 0; i < h; ++i) {
    const Joints& q = plan[std::min(from + i, plan.size() - 1)].q;
    chunk.insert(chunk.end(), q.begin(), q.end());
  }
  return chunk;
}

// Standard normal from two uniforms (Box-Muller).
double Gaussian(SplitMix64& rng) {
  const double u = (static_cast<double>(rng.Next() >> 11) + 1) * 0x1.0p-53;
  const double v = static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
  return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
}

// Executes the plan, now and then pushing the arm off it for a few steps
// (targets offset by a random joint perturbation) or, once, taking it
// along the modes' average for a few steps (a hesitation), and then
// replanning from where the arm ended up; only steps on the plan become
// samples, so the data shows how the expert recovers from states it
// would not visit.
class EpisodeRunner {
 public:
  EpisodeRunner(Task& task, int mode, const DemoOptions& o, SplitMix64& rng)
      : task_(task), waypoints_(task.ExpertWaypoints(mode)),
        average_(task.ExpertWaypoints(-1)), parting_(Parting()), o_(o),
        rng_(rng) {}

  // Returns the episode's samples, or nothing if it failed.
  absl::StatusOr<std::vector<DemoSample>> Run(DemoSet& counts) {
    auto plan = PlanFrom(task_.scene().joints, waypoints_, 0);
    if (!plan.ok()) return plan.status();
    // Drawn only when hesitations are on, so the pushes' draws stay the same.
    bool may_hesitate = o_.hesitate_probability > 0 && Hesitates() &&
                        UniformIn(rng_, 0, 1) < o_.hesitate_probability;
    std::vector<DemoSample> samples;
    int step = 0;
    size_t heading_for = 0;  // waypoint the last executed step headed for
    for (size_t i = 0;; ++i, ++step) {
      const PlannedStep& next = (*plan)[std::min(i, plan->size() - 1)];
      if (off_plan_ == 0 && may_hesitate && next.waypoint >= parting_) {
        may_hesitate = false;
        if (auto s = StartHesitation(next.waypoint); !s.ok()) return s;
        ++counts.hesitations;
      }
      if (off_plan_ == 0) MaybePush(next, heading_for, counts.perturbations);
      heading_for = next.waypoint;
      const bool on_plan = off_plan_ == 0;
      if (on_plan && step % o_.every == 0) {
        samples.push_back({Observe(task_, o_.image_size),
                           Chunk(*plan, i, o_.horizon)});
      }
      const StepResult r = task_.Step(on_plan ? next.q : OffPlanTarget(next));
      if (r.done) {
        if (!r.success) return absl::AbortedError(r.reason);
        return samples;
      }
      if (!on_plan && --off_plan_ == 0) {
        plan = PlanFrom(task_.scene().joints, waypoints_, rejoin_);
        if (!plan.ok()) return plan.status();
        i = static_cast<size_t>(-1);  // restart at the new plan's first step
      }
    }
  }

 private:
  // With hold_jaws_in_pushes, pushes start only while the jaws are still
  // (a push while they open or close grasps or drops at random) and hold
  // them as they are.
  void MaybePush(const PlannedStep& next, size_t heading_for, int& pushes) {
    const double jaws = task_.scene().joints[kGripper];
    const bool jaws_still = std::abs(next.q[kGripper] - jaws) < 1e-6;
    if (!jaws_still && o_.hold_jaws_in_pushes) return;
    const bool arrived = next.waypoint > heading_for &&
                         !JawsClosed(task_.scene().joints) && jaws_still;
    if (arrived && o_.arrival_push_probability > 0 &&
        UniformIn(rng_, 0, 1) < o_.arrival_push_probability) {
      StartPush(o_.arrival_push_scale);
    } else if (UniformIn(rng_, 0, 1) < o_.perturb_probability) {
      StartPush(o_.perturb_scale);
    }
    pushes += off_plan_ > 0;
  }

  // Draws a push of `scale` rad per arm joint (the roll's own scale) into
  // offset_, whose gripper entry is the opening the jaws hold meanwhile.
  void StartPush(double scale) {
    for (int j = 0; j < kGripper; ++j) {
      offset_[j] = (j == kRoll ? o_.perturb_roll_scale : scale) * Gaussian(rng_);
    }
    offset_[kGripper] = task_.scene().joints[kGripper];  // held, not offset
    off_plan_ = o_.perturb_steps;
    detour_.clear();
  }

  bool Hesitates() const {
    const auto& only = o_.hesitate_tasks;
    return only.empty() ||
           std::find(only.begin(), only.end(), task_.name()) != only.end();
  }

  // The first waypoint where the mode's plan and the average's differ.
  size_t Parting() const {
    size_t k = 0;
    while (k < waypoints_.size() && k < average_.size() &&
           SameWaypoint(waypoints_[k], average_[k])) {
      ++k;
    }
    return k;
  }

  static bool SameWaypoint(const Waypoint& a, const Waypoint& b) {
    return a.tip == b.tip && a.roll == b.roll && a.gripper == b.gripper;
  }

  absl::Status StartHesitation(size_t waypoint) {
    auto detour = PlanFrom(task_.scene().joints, average_, waypoint);
    if (!detour.ok()) return detour.status();
    detour_ = *std::move(detour);
    off_plan_ = 1 + static_cast<int>(rng_.Uniform(std::max(1, o_.hesitate_steps)));
    off_plan_ = std::min<int>(off_plan_, detour_.size());
    detour_steps_ = off_plan_;
    return absl::OkStatus();
  }

  // This step's target off the plan: along the detour, or the plan's
  // target pushed by offset_.
  Joints OffPlanTarget(const PlannedStep& next) {
    if (!detour_.empty()) {
      const PlannedStep& d = detour_[detour_steps_ - off_plan_];
      rejoin_ = d.waypoint;
      return d.q;
    }
    rejoin_ = next.waypoint;
    Joints target = next.q;
    for (int j = 0; j < kGripper; ++j) target[j] += offset_[j];
    if (o_.hold_jaws_in_pushes) target[kGripper] = offset_[kGripper];
    return target;
  }

  Task& task_;
  const std::vector<Waypoint> waypoints_, average_;
  const size_t parting_;  // Parting()
  const DemoOptions& o_;
  SplitMix64& rng_;
  int off_plan_ = 0;   // steps left off the plan
  size_t rejoin_ = 0;  // waypoint to replan from when back on it
  Joints offset_{};    // the push's offset (gripper: the jaws' hold)
  Plan detour_;        // the hesitation's plan (empty for a push)
  int detour_steps_ = 0;  // how many of its steps the hesitation takes
};

}  // namespace

DemoSet CollectDemos(const DemoOptions& o) {
  DemoSet set;
  SplitMix64 modes(o.first_seed ^ 0x5EEDULL);
  SplitMix64 noise(o.first_seed ^ 0xDA27ULL);
  for (const std::string& name : o.tasks) {
    std::unique_ptr<Task> task = MakeTask(name);
    if (!task) continue;
    for (int l = 0; l < o.layouts; ++l) {
      task->Reset(o.first_seed + l);
      ++set.episodes;
      EpisodeRunner runner(*task, static_cast<int>(modes.Uniform(2)), o, noise);
      auto samples = runner.Run(set);
      if (!samples.ok()) continue;
      ++set.successes;
      set.samples.insert(set.samples.end(),
                         std::make_move_iterator(samples->begin()),
                         std::make_move_iterator(samples->end()));
    }
  }
  return set;
}

}  // namespace actioncache::sim
