#include "actioncache/engine/flow_sampler.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::engine {
namespace {

absl::Status ValidateRequests(int num_steps, int chunk,
                              const std::vector<SampleRequest>& requests) {
  if (num_steps < 1 || chunk < 1) {
    return absl::InvalidArgumentError("num_steps and chunk must be >= 1");
  }
  for (const SampleRequest& r : requests) {
    if (r.start_step < 0 || r.start_step > num_steps) {
      return absl::InvalidArgumentError(
          absl::StrCat("start step ", r.start_step, " outside [0, ",
                       num_steps, "]"));
    }
    if (static_cast<int>(r.x.size()) != chunk) {
      return absl::InvalidArgumentError(
          absl::StrCat("chunk has ", r.x.size(), " floats, expected ", chunk));
    }
    for (int k : r.capture_steps) {
      if (k < r.start_step || k > num_steps) {
        return absl::InvalidArgumentError(
            absl::StrCat("capture step ", k, " outside [", r.start_step, ", ",
                         num_steps, "]"));
      }
    }
  }
  return absl::OkStatus();
}

// Copies x_k into every capture slot of request i that asks for step k.
void Capture(const SampleRequest& r, int k, const std::vector<float>& x,
             SampleResult& out) {
  for (size_t c = 0; c < r.capture_steps.size(); ++c) {
    if (r.capture_steps[c] == k) out.captured[c] = x;
  }
}

}  // namespace

absl::StatusOr<TimeConvention> ParseTimeConvention(absl::string_view name) {
  if (name == "noise_at_0") return TimeConvention::kNoiseAt0;
  if (name == "noise_at_1") return TimeConvention::kNoiseAt1;
  return absl::InvalidArgumentError(absl::StrCat(
      "time_convention '", name, "' is neither noise_at_0 nor noise_at_1"));
}

absl::string_view TimeConventionName(TimeConvention c) {
  return c == TimeConvention::kNoiseAt0 ? "noise_at_0" : "noise_at_1";
}

float GridTime(TimeConvention c, int num_steps, int k) {
  const float t = static_cast<float>(k) / static_cast<float>(num_steps);
  return c == TimeConvention::kNoiseAt0 ? t : 1.0f - t;
}

absl::StatusOr<std::vector<SampleResult>> SampleBatch(
    VelocityFn& velocity, TimeConvention convention, int num_steps, int chunk,
    std::vector<SampleRequest> requests) {
  RETURN_IF_ERROR(ValidateRequests(num_steps, chunk, requests));
  const size_t n = requests.size();
  std::vector<SampleResult> out(n);
  int first = num_steps;
  for (size_t i = 0; i < n; ++i) {
    out[i].captured.resize(requests[i].capture_steps.size());
    Capture(requests[i], requests[i].start_step, requests[i].x, out[i]);
    first = std::min(first, requests[i].start_step);
  }
  std::vector<int> rows;
  std::vector<float> x, tau, v;
  for (int k = first; k < num_steps; ++k) {
    rows.clear();
    x.clear();
    for (size_t i = 0; i < n; ++i) {
      if (requests[i].start_step > k) continue;
      rows.push_back(static_cast<int>(i));
      x.insert(x.end(), requests[i].x.begin(), requests[i].x.end());
    }
    const float t = GridTime(convention, num_steps, k);
    const float dt = GridTime(convention, num_steps, k + 1) - t;
    tau.assign(rows.size(), t);
    v.resize(x.size());
    RETURN_IF_ERROR(velocity.Velocity(rows, x, tau, absl::MakeSpan(v)));
    for (size_t j = 0; j < rows.size(); ++j) {
      SampleRequest& r = requests[rows[j]];
      const float* vj = &v[j * chunk];
      for (int e = 0; e < chunk; ++e) r.x[e] += dt * vj[e];
      ++out[rows[j]].nfe;
      Capture(r, k + 1, r.x, out[rows[j]]);
    }
  }
  for (size_t i = 0; i < n; ++i) out[i].actions = std::move(requests[i].x);
  return out;
}

std::vector<float> GaussianNoise(uint64_t seed, size_t n) {
  SplitMix64 rng(seed);
  std::vector<float> z(n);
  for (size_t i = 0; i < n; i += 2) {
    const double u1 = static_cast<double>((rng.Next() >> 11) + 1) * 0x1.0p-53;
    const double u2 = static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    z[i] = static_cast<float>(r * std::cos(2 * M_PI * u2));
    if (i + 1 < n) z[i + 1] = static_cast<float>(r * std::sin(2 * M_PI * u2));
  }
  return z;
}

}  // namespace actioncache::engine
