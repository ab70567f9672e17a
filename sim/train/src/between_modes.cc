#include "actioncache/train/between_modes.h"

#include <Eigen/Core>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/expert.h"
#include "actioncache/sim/observation.h"
#include "actioncache/train/corrections.h"
#include "sampling.h"

namespace actioncache::train {
namespace {

// The average's first waypoint and the unit vector across its path,
// toward mode 0's first waypoint.
struct Midline {
  Eigen::Vector2d average;
  Eigen::Vector2d across;
};

absl::StatusOr<Midline> MidlineOf(const sim::Task& task) {
  const Eigen::Vector2d a = task.ExpertWaypoints(-1)[0].tip.head<2>();
  const Eigen::Vector2d d = task.ExpertWaypoints(0)[0].tip.head<2>() - a;
  const double n = std::hypot(d.x(), d.y());
  if (n < 1e-3) {
    return absl::InvalidArgumentError(absl::StrCat(
        task.name(), ": the modes do not part at the first waypoint"));
  }
  return Midline{a, d / n};
}

// Moves the arm `steps` steps along the average's plan to its first
// waypoint.
absl::Status FollowAverage(sim::Task& task, int steps) {
  auto plan = sim::PlanThrough(task.scene().joints, {task.ExpertWaypoints(-1)[0]});
  if (!plan.ok()) return plan.status();
  for (int i = 0; i < steps; ++i) {
    const sim::StepResult r = task.Step((*plan)[std::min<size_t>(i, plan->size() - 1)]);
    if (r.done) return absl::AbortedError(r.reason);
  }
  return absl::OkStatus();
}

// How far the tip at a chunk's last targets lies toward a mode.
double TowardAMode(const std::vector<float>& chunk, const Midline& line) {
  sim::Joints q;
  const size_t last = chunk.size() - sim::kNumJoints;
  for (int j = 0; j < sim::kNumJoints; ++j) q[j] = chunk[last + j];
  const Eigen::Vector2d tip = sim::ForwardKinematics(q).tip.head<2>();
  return std::abs((tip - line.average).dot(line.across));
}

}  // namespace

absl::StatusOr<BetweenModes> SampleBetweenModes(
    engine::ModelBackend& policy, const BetweenModesOptions& o) {
  auto image_size = SimImageSize(policy.info());
  if (!image_size.ok()) return image_size.status();
  BetweenModes out;
  for (int l = 0; l < o.layouts; ++l) {
    std::unique_ptr<sim::Task> task = sim::MakeTask(o.task);
    if (!task) return absl::InvalidArgumentError(absl::StrCat("no task ", o.task));
    task->Reset(o.first_seed + l);
    auto line = MidlineOf(*task);
    if (!line.ok()) return line.status();
    if (absl::Status s = FollowAverage(*task, o.steps); !s.ok()) return s;
    const engine::Observation obs =
        ToEngineObservation(sim::Observe(*task, *image_size));
    std::vector<uint64_t> seeds;
    for (int s = 0; s < o.samples; ++s) {
      seeds.push_back(SplitMix64::Mix(SplitMix64::Mix(o.noise_seed ^ l) + s));
    }
    // One copy of the state per draw.
    const std::vector<const engine::Observation*> copies(o.samples, &obs);
    auto chunks = DrawChunks(policy, copies, seeds);
    if (!chunks.ok()) return chunks.status();
    for (const std::vector<float>& c : *chunks) {
      ++out.samples;
      out.left += TowardAMode(c, *line) >= o.leave;
    }
  }
  return out;
}

}  // namespace actioncache::train
