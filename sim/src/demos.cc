#include "actioncache/sim/demos.h"

#include <algorithm>

#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/expert.h"

namespace actioncache::sim {
namespace {

std::vector<float> Chunk(const std::vector<Joints>& plan, size_t from, int h) {
  std::vector<float> chunk;
  for (int i = 0; i < h; ++i) {
    const Joints& q = plan[std::min(from + i, plan.size() - 1)];
    chunk.insert(chunk.end(), q.begin(), q.end());
  }
  return chunk;
}

// One expert episode; its samples are kept only if it succeeds.
bool RunEpisode(Task& task, int mode, const DemoOptions& o,
                std::vector<DemoSample>& out) {
  auto plan = PlanThrough(task.scene().joints, task.ExpertWaypoints(mode));
  if (!plan.ok() || plan->empty()) return false;
  std::vector<DemoSample> episode;
  StepResult r;
  for (size_t i = 0; !r.done; ++i) {
    if (i % o.every == 0) {
      episode.push_back({Observe(task, o.image_size),
                         Chunk(*plan, i, o.horizon)});
    }
    r = task.Step((*plan)[std::min(i, plan->size() - 1)]);
  }
  if (!r.success) return false;
  out.insert(out.end(), std::make_move_iterator(episode.begin()),
             std::make_move_iterator(episode.end()));
  return true;
}

}  // namespace

DemoSet CollectDemos(const DemoOptions& o) {
  DemoSet set;
  SplitMix64 modes(o.first_seed ^ 0x5EEDULL);
  for (const std::string& name : o.tasks) {
    std::unique_ptr<Task> task = MakeTask(name);
    if (!task) continue;
    for (int l = 0; l < o.layouts; ++l) {
      task->Reset(o.first_seed + l);
      ++set.episodes;
      set.successes += RunEpisode(*task, static_cast<int>(modes.Uniform(2)),
                                  o, set.samples);
    }
  }
  return set;
}

}  // namespace actioncache::sim
