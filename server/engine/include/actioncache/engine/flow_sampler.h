// Euler sampler for flow-matching action heads, with ActionCache's capture
// and warm start, batched across requests (DESIGN section 5).
//
// Grid: N steps on t_k, k = 0..N, with t_k = k / N for "noise_at_0"
// (GR00T style, noise at t = 0) and t_k = 1 - k / N for "noise_at_1"
// (openpi style). x_0 is noise; one Euler step is
//   x_{k+1} = x_k + (t_{k+1} - t_k) * V(x_k, t_k, c).
// A miss runs k = 0..N-1 and may capture x_{N - N_hit}, the chunk the
// cache stores. A hit starts from a cached chunk as x_{N - N_hit} and runs
// the last N_hit steps; N_hit = 0 returns the cached chunk unchanged.
//
// SampleBatch runs many requests on one schedule of velocity calls, one
// call per iteration: iteration j advances every row that still has steps
// left, each at its own grid time (row i is at step start_i + j; tau is
// per row). Misses (start 0) take N iterations; a hit (start N - N_hit)
// takes N_hit, sharing the first iterations with the misses, and leaves
// the batch as soon as it is done: on_done reports it at once, so a hit
// is answered after N_hit velocity calls, not N.
//
// Thread-safety: functions are reentrant; a VelocityFn is called from the
// calling thread only.
#ifndef ACTIONCACHE_ENGINE_FLOW_SAMPLER_H_
#define ACTIONCACHE_ENGINE_FLOW_SAMPLER_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace actioncache::engine {

enum class TimeConvention { kNoiseAt0, kNoiseAt1 };

absl::StatusOr<TimeConvention> ParseTimeConvention(absl::string_view name);
absl::string_view TimeConventionName(TimeConvention c);

// t_k of the N-step grid.
float GridTime(TimeConvention c, int num_steps, int k);

// The action head's velocity over some rows of a batch.
class VelocityFn {
 public:
  virtual ~VelocityFn() = default;
  // For each i, v[i] = V(x[i], tau[i], condition of batch row rows[i]);
  // x and v hold rows.size() chunks, tau rows.size() times.
  virtual absl::Status Velocity(absl::Span<const int> rows,
                                absl::Span<const float> x,
                                absl::Span<const float> tau,
                                absl::Span<float> v) = 0;
};

struct SampleRequest {
  // 0 for a miss (x is noise); N - N_hit for a hit (x is the cached chunk).
  int start_step = 0;
  std::vector<float> x;            // chunk floats (H * A)
  // Steps k in [start_step, N] whose state x_k to return, e.g. N - N_hit.
  std::vector<int> capture_steps;
};

struct SampleResult {
  std::vector<float> actions;                // x_N
  std::vector<std::vector<float>> captured;  // per capture step, in order
  int nfe = 0;                               // velocity evaluations run
};

// Called once per request as soon as its last step is done (before later
// iterations run), with the request's index.
using RowDone = std::function<void(size_t index, const SampleResult& result)>;

// INVALID_ARGUMENT for bad steps or sizes; velocity errors pass through
// (rows already reported through on_done stay reported).
absl::StatusOr<std::vector<SampleResult>> SampleBatch(
    VelocityFn& velocity, TimeConvention convention, int num_steps,
    int chunk_size, std::vector<SampleRequest> requests,
    const RowDone& on_done = nullptr);

// A^0 ~ N(0, I), n floats from `seed`: SplitMix64(seed), Box-Muller on
// pairs of 53-bit uniforms u1 in (0, 1], u2 in [0, 1):
//   r = sqrt(-2 ln u1), z0 = r cos(2 pi u2), z1 = r sin(2 pi u2).
std::vector<float> GaussianNoise(uint64_t seed, size_t n);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_FLOW_SAMPLER_H_
