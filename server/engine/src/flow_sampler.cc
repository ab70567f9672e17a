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
    std::vector<SampleRequest> requests, const RowDone& on_done) {
  RETURN_IF_ERROR(ValidateRequests(num_steps, chunk, requests));
  const size_t n = requests.size();
  std::vector<SampleResult> out(n);
  int iterations = 0;
  auto finish = [&](size_t i) {
    out[i].actions = requests[i].x;
    if (on_done) on_done(i, out[i]);
  };
  for (size_t i = 0; i < n; ++i) {
    out[i].captured.resize(requests[i].capture_steps.size());
    Capture(requests[i], requests[i].start_step, requests[i].x, out[i]);
    iterations = std::max(iterations, num_steps - requests[i].start_step);
    if (requests[i].start_step == num_steps) finish(i);
  }
  std::vector<int> rows;
  std::vector<float> x, tau, dt, v;
  for (int j = 0; j < iterations; ++j) {
    rows.clear();
    x.clear();
    tau.clear();
    dt.clear();
    for (size_t i = 0; i < n; ++i) {
      const int k = requests[i].start_step + j;
      if (k >= num_steps) continue;
      rows.push_back(static_cast<int>(i));
      x.insert(x.end(), requests[i].x.begin(), requests[i].x.end());
      tau.push_back(GridTime(convention, num_steps, k));
      dt.push_back(GridTime(convention, num_steps, k + 1) - tau.back());
    }
    v.resize(x.size());
    RETURN_IF_ERROR(velocity.Velocity(rows, x, tau, absl::MakeSpan(v)));
    for (size_t r = 0; r < rows.size(); ++r) {
      SampleRequest& req = requests[rows[r]];
      const float* vr = &v[r * chunk];
      for (int e = 0; e < chunk; ++e) req.x[e] += dt[r] * vr[e];
      ++out[rows[r]].nfe;
      const int k = req.start_step + j + 1;
      Capture(req, k, req.x, out[rows[r]]);
      if (k == num_steps) finish(rows[r]);
    }
  }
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
