#include "actioncache/sim/observation.h"

namespace actioncache::sim {

SimObservation Observe(const Task& task, int image_size) {
  SimObservation o;
  o.overhead = RenderOverhead(task.scene(), image_size);
  o.wrist = RenderWrist(task.scene(), image_size);
  for (int j = 0; j < kNumJoints; ++j) {
    o.state[j] = static_cast<float>(task.scene().joints[j]);
  }
  o.instruction = task.instruction();
  return o;
}

}  // namespace actioncache::sim
