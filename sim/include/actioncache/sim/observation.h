// What a simulated robot sends the policy each control step, named as
// the policy's observation spec names them:
//   "overhead" uint8 [S, S, 3], "wrist" uint8 [S, S, 3],
//   "state" float32 [6] (joint positions, radians), plus the instruction.
#ifndef ACTIONCACHE_SIM_OBSERVATION_H_
#define ACTIONCACHE_SIM_OBSERVATION_H_

#include <array>
#include <string>

#include "actioncache/sim/render.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {

struct SimObservation {
  Image overhead;
  Image wrist;
  std::array<float, kNumJoints> state{};
  std::string instruction;
};

SimObservation Observe(const Task& task, int image_size = 64);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_OBSERVATION_H_
