// What ac_corrections' in-process rollouts share (internal): the image
// size of a policy for the simulated SO-101, and chunks drawn through the
// engine's own flow sampler.
//
// Thread-safety: free functions; the model is used from the calling thread.
#ifndef ACTIONCACHE_TRAIN_SRC_SAMPLING_H_
#define ACTIONCACHE_TRAIN_SRC_SAMPLING_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "actioncache/engine/model.h"

namespace actioncache::train {

// The side of the square camera images a policy for the simulated SO-101
// takes, or an error for a model that is not one.
absl::StatusOr<int> SimImageSize(const engine::ModelInfo& info);

// One full-NFE chunk per observation, from Gaussian noise drawn with the
// matching seed; one encode and one sampler schedule for all.
absl::StatusOr<std::vector<std::vector<float>>> DrawChunks(
    engine::ModelBackend& policy,
    absl::Span<const engine::Observation* const> observations,
    absl::Span<const uint64_t> noise_seeds);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_SAMPLING_H_
