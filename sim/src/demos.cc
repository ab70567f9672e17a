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
// (targets offset by a random joint perturbation) and then replanning
// from where the arm ended up; only unperturbed steps become samples, so
// the data shows how the expert recovers from states it would not visit.
class EpisodeRunner {
 public:
  EpisodeRunner(Task& task, int mode, const DemoOptions& o, SplitMix64& rng)
      : task_(task), waypoints_(task.ExpertWaypoints(mode)), o_(o), rng_(rng) {}

  // Returns the episode's samples, or nothing if it failed.
  absl::StatusOr<std::vector<DemoSample>> Run(int& perturbations) {
    auto plan = PlanFrom(task_.scene().joints, waypoints_, 0);
    if (!plan.ok()) return plan.status();
    std::vector<DemoSample> samples;
    Joints offset{};
    int perturbed = 0, step = 0;
    size_t heading_for = 0;  // waypoint the last executed step headed for
    for (size_t i = 0;; ++i, ++step) {
      const PlannedStep& next = (*plan)[std::min(i, plan->size() - 1)];
      Joints target = next.q;
      // With hold_jaws_in_pushes, pushes start only while the jaws are
      // still (a push while they open or close grasps or drops at random)
      // and hold them as they are.
      const double jaws = task_.scene().joints[kGripper];
      const bool jaws_still = std::abs(target[kGripper] - jaws) < 1e-6;
      if (perturbed == 0 && (jaws_still || !o_.hold_jaws_in_pushes)) {
        const bool arrived =
            next.waypoint > heading_for && !JawsClosed(task_.scene().joints) &&
            jaws_still;
        if (arrived && o_.arrival_push_probability > 0 &&
            UniformIn(rng_, 0, 1) < o_.arrival_push_probability) {
          perturbed = StartPush(o_.arrival_push_scale, offset);
        } else if (UniformIn(rng_, 0, 1) < o_.perturb_probability) {
          perturbed = StartPush(o_.perturb_scale, offset);
        }
        perturbations += perturbed > 0;
      }
      heading_for = next.waypoint;
      if (perturbed > 0) {
        for (int j = 0; j < kGripper; ++j) target[j] += offset[j];
        if (o_.hold_jaws_in_pushes) target[kGripper] = offset[kGripper];
      } else if (step % o_.every == 0) {
        samples.push_back({Observe(task_, o_.image_size),
                           Chunk(*plan, i, o_.horizon)});
      }
      const StepResult r = task_.Step(target);
      if (r.done) {
        if (!r.success) return absl::AbortedError(r.reason);
        return samples;
      }
      if (perturbed > 0 && --perturbed == 0) {
        plan = PlanFrom(task_.scene().joints, waypoints_, next.waypoint);
        if (!plan.ok()) return plan.status();
        i = static_cast<size_t>(-1);  // restart at the new plan's first step
      }
    }
  }

 private:
  // Draws a push of `scale` rad per arm joint (the roll's own scale) into
  // `offset`, whose gripper entry is the opening the jaws hold meanwhile;
  // returns its length in steps.
  int StartPush(double scale, Joints& offset) {
    for (int j = 0; j < kGripper; ++j) {
      offset[j] = (j == kRoll ? o_.perturb_roll_scale : scale) * Gaussian(rng_);
    }
    offset[kGripper] = task_.scene().joints[kGripper];  // held, not offset
    return o_.perturb_steps;
  }

  Task& task_;
  const std::vector<Waypoint> waypoints_;
  const DemoOptions& o_;
  SplitMix64& rng_;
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
      auto samples = runner.Run(set.perturbations);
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
