// Whether a policy leaves the states between the expert's two modes: the
// arm first follows the modes' average for a few steps (on press_button,
// straight at the post), then the policy draws chunks there through the
// engine's flow sampler. A policy that has only seen either mode tends to
// keep to the middle once there, where the average fails; one that
// commits draws chunks that end toward either mode.
//
// Thread-safety: free functions; the model is used from the calling thread.
#ifndef ACTIONCACHE_TRAIN_BETWEEN_MODES_H_
#define ACTIONCACHE_TRAIN_BETWEEN_MODES_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"

namespace actioncache::train {

struct BetweenModesOptions {
  // A task whose modes part at the first waypoint, apart in space.
  std::string task = "press_button";
  uint64_t first_seed = 200000;
  int layouts = 30;
  int steps = 5;        // along the modes' average before the draws
  int samples = 16;     // chunks drawn at that state per layout
  double leave = 0.015; // m toward a mode at the chunk's end: it left
  uint64_t noise_seed = 0;
};

struct BetweenModes {
  int samples = 0;  // chunks drawn
  int left = 0;     // of them, ending at least `leave` toward a mode
};

absl::StatusOr<BetweenModes> SampleBetweenModes(
    engine::ModelBackend& policy, const BetweenModesOptions& options);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_BETWEEN_MODES_H_
