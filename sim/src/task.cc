#include "actioncache/sim/task.h"

#include <algorithm>

#include "tasks.h"

namespace actioncache::sim {

Joints MoveToward(const Joints& current, const Joints& targets) {
  const Joints goal = Clamp(targets);
  Joints next = current;
  for (int j = 0; j < kNumJoints; ++j) {
    next[j] += std::clamp(goal[j] - current[j], -kMaxJointStep, kMaxJointStep);
  }
  return next;
}

std::unique_ptr<Task> MakeTask(const std::string& name) {
  if (name == "press_button") return NewPressButtonTask();
  if (name == "pick_place") return NewPickPlaceTask();
  if (name == "drawer") return NewDrawerTask();
  return nullptr;
}

std::vector<std::string> TaskNames() {
  return {"press_button", "pick_place", "drawer"};
}

}  // namespace actioncache::sim
