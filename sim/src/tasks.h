// Task constructors behind MakeTask and helpers they share (internal).
#ifndef ACTIONCACHE_SIM_SRC_TASKS_H_
#define ACTIONCACHE_SIM_SRC_TASKS_H_

#include <memory>

#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/task.h"

namespace actioncache::sim {

std::unique_ptr<Task> NewPressButtonTask();
std::unique_ptr<Task> NewPickPlaceTask();
std::unique_ptr<Task> NewDrawerTask();

// Angle wrapped to (-pi, pi].
double WrapAngle(double a);

// Uniform double in [lo, hi).
inline double UniformIn(SplitMix64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
}

// Whether the table point (x, y) lies on `body`, grown by `margin`.
bool Covers(const Body& body, double x, double y, double margin);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_SRC_TASKS_H_
