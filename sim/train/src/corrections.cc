#include "actioncache/train/corrections.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>

#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/expert_corrector.h"
#include "sampling.h"

namespace actioncache::train {
namespace {

constexpr int kJoints = sim::kNumJoints;

// One episode: which task and layout, in the order of the collection.
struct Job {
  std::string task;
  uint64_t seed = 0;
  uint64_t index = 0;
};

struct Robot {
  Job job;
  std::unique_ptr<sim::Task> task;
  std::unique_ptr<sim::ExpertCorrector> expert;
  int calls = 0;
  sim::StepResult result;
  bool grasps = false;  // whether the task is one of picking something up
  enum class Grasp { kNone, kHeld, kNear, kOff } first_grasp = Grasp::kNone;
};

// Whether the expert's plan shuts the jaws on something: a waypoint with
// them shut after one with them open (press_button keeps them shut).
bool Grasps(const sim::Task& task) {
  const std::vector<sim::Waypoint> w = task.ExpertWaypoints(0);
  for (size_t k = 1; k < w.size(); ++k) {
    if (!sim::JawsClosed(w[k - 1].gripper) && sim::JawsClosed(w[k].gripper)) {
      return true;
    }
  }
  return false;
}

// Records how the jaws first shut, after a step that shut them.
void GradeFirstGrasp(Robot& r, bool were_shut) {
  const sim::Joints& q = r.task->scene().joints;
  if (!r.grasps || r.first_grasp != Robot::Grasp::kNone || were_shut ||
      !sim::JawsClosed(q)) {
    return;
  }
  if (r.task->HoldsTarget()) {
    r.first_grasp = Robot::Grasp::kHeld;
    return;
  }
  const std::vector<sim::Waypoint> w = r.task->ExpertWaypoints(0);
  const Eigen::Vector3d tip = sim::ForwardKinematics(q).tip;
  const bool near =
      !w.empty() && std::hypot(tip.x() - w[0].tip.x(), tip.y() - w[0].tip.y()) <
                        FirstGrasps::kNear;
  r.first_grasp = near ? Robot::Grasp::kNear : Robot::Grasp::kOff;
}

void Tally(const Robot& r, FirstGrasps& g) {
  switch (r.first_grasp) {
    case Robot::Grasp::kHeld: ++g.held; break;
    case Robot::Grasp::kNear: ++g.near; break;
    case Robot::Grasp::kOff: ++g.off; break;
    case Robot::Grasp::kNone: ++g.never; break;
  }
}

std::vector<Job> Jobs(const CorrectionOptions& o) {
  std::vector<Job> jobs;
  for (int l = 0; l < o.layouts; ++l) {
    for (const std::string& t : o.tasks) {
      jobs.push_back({t, o.first_seed + l, jobs.size()});
    }
  }
  return jobs;
}

absl::StatusOr<Robot> Start(const Job& job, const CorrectionOptions& o) {
  Robot r{job, sim::MakeTask(job.task), nullptr, 0, {}};
  if (!r.task) return absl::InvalidArgumentError(absl::StrCat("no task ", job.task));
  r.task->Reset(job.seed);
  r.grasps = Grasps(*r.task);
  sim::ModeChoice choice;
  choice.draw_undecided = o.draw_undecided_modes;
  choice.seed = SplitMix64::Mix(o.noise_seed ^ SplitMix64::Mix(job.index));
  r.expert = std::make_unique<sim::ExpertCorrector>(*r.task, 2,
                                                    sim::ReachTolerance{}, choice);
  return r;
}

// One chunk per robot: a single encode and sampler schedule for all.
absl::StatusOr<std::vector<std::vector<float>>> Act(
    engine::ModelBackend& policy, std::vector<Robot>& robots,
    const std::vector<sim::SimObservation>& seen, uint64_t noise_seed) {
  std::vector<engine::Observation> obs;
  for (const sim::SimObservation& s : seen) obs.push_back(ToEngineObservation(s));
  std::vector<const engine::Observation*> batch;
  for (const engine::Observation& o : obs) batch.push_back(&o);
  std::vector<uint64_t> seeds;
  for (Robot& r : robots) {
    seeds.push_back(SplitMix64::Mix(SplitMix64::Mix(noise_seed ^ r.job.index) +
                                    r.calls++));
  }
  return DrawChunks(policy, batch, seeds);
}

// What is left of `chunk` after `done` actions, padded with its last.
std::vector<float> Remaining(const std::vector<float>& chunk, int done) {
  std::vector<float> rest(chunk.begin() + done * kJoints, chunk.end());
  while (rest.size() < chunk.size()) {
    rest.insert(rest.end(), chunk.end() - kJoints, chunk.end());
  }
  return rest;
}

// Whether the state the robot is in goes unlabelled.
bool Skipped(const Robot& r, const CorrectionOptions& o) {
  return o.skip_missed_grasps && r.grasps &&
         sim::JawsClosed(r.task->scene().joints) && !r.task->HoldsTarget() &&
         !r.task->TargetPlaced();
}

// Executes the first execute_steps actions of `chunk`, the expert
// labelling one visited state in `every` (`first` is the state the chunk
// was made for).
void Execute(Robot& r, const std::vector<float>& chunk,
                     sim::SimObservation first, int horizon, int image_size,
                     const CorrectionOptions& o, CorrectionSet& out) {
  for (int k = 0; k < o.execute_steps && k < horizon && !r.result.done; ++k) {
    const sim::Joints q = r.task->scene().joints;
    if (r.task->steps() % o.every == 0 && !Skipped(r, o)) {
      // A state the expert cannot plan from (out of reach) is not labelled.
      auto label = r.expert->Label(q, Remaining(chunk, k), horizon);
      if (label.ok()) {
        out.samples.push_back(
            {k == 0 ? std::move(first) : sim::Observe(*r.task, image_size),
             *std::move(label)});
      }
    }
    sim::Joints target;
    std::copy_n(chunk.begin() + k * kJoints, kJoints, target.begin());
    const bool were_shut = sim::JawsClosed(r.task->scene().joints);
    r.result = r.task->Step(target);
    GradeFirstGrasp(r, were_shut);
    r.expert->Track();
  }
}

}  // namespace

engine::Observation ToEngineObservation(const sim::SimObservation& o) {
  engine::Observation e;
  for (const auto& [name, image] :
       {std::pair<const char*, const sim::Image*>{"overhead", &o.overhead},
        {"wrist", &o.wrist}}) {
    e.tensors[name] = engine::HostTensor{
        engine::DType::kUInt8,
        {image->height, image->width, 3},
        std::string(image->rgb.begin(), image->rgb.end())};
  }
  e.tensors["state"] = engine::HostTensor{
      engine::DType::kFloat32, {kJoints},
      std::string(reinterpret_cast<const char*>(o.state.data()),
                  o.state.size() * sizeof(float))};
  e.instruction = o.instruction;
  return e;
}

absl::StatusOr<CorrectionSet> CollectCorrections(
    engine::ModelBackend& policy, const CorrectionOptions& o) {
  const engine::ModelInfo& info = policy.info();
  auto image_size = SimImageSize(info);
  if (!image_size.ok()) return image_size.status();
  const std::vector<Job> jobs = Jobs(o);
  CorrectionSet out;
  std::vector<Robot> robots;
  size_t next = 0;
  for (;;) {
    while (robots.size() < static_cast<size_t>(std::max(1, o.batch)) &&
           next < jobs.size()) {
      auto r = Start(jobs[next++], o);
      if (!r.ok()) return r.status();
      robots.push_back(*std::move(r));
    }
    if (robots.empty()) return out;
    std::vector<sim::SimObservation> seen;
    for (Robot& r : robots) seen.push_back(sim::Observe(*r.task, *image_size));
    auto chunks = Act(policy, robots, seen, o.noise_seed);
    if (!chunks.ok()) return chunks.status();
    for (size_t i = 0; i < robots.size(); ++i) {
      Execute(robots[i], (*chunks)[i], std::move(seen[i]), info.action_horizon,
              *image_size, o, out);
    }
    for (const Robot& r : robots) {
      if (!r.result.done) continue;
      ++out.episodes;
      out.successes += r.result.success;
      out.successes_by_task[r.job.task] += r.result.success;
      if (r.grasps) Tally(r, out.first_grasps_by_task[r.job.task]);
    }
    robots.erase(std::remove_if(robots.begin(), robots.end(),
                                [](const Robot& r) { return r.result.done; }),
                 robots.end());
  }
}

}  // namespace actioncache::train
