// Key projection k = R h on one CPU core: D = 16,384 and D = 1,982,464
// (pi0.5's key source), d = 500, p = 0.01. Reports build time, memory and
// p50 / p99 per projection.
//
//   build/bench/projection_bench [--iterations=200]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/time/clock.h"
#include "actioncache/engine/key_projection.h"

ABSL_FLAG(int32_t, iterations, 200, "timed projections per size");

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const int iterations = absl::GetFlag(FLAGS_iterations);
  std::printf("| D | d | p | nnz | memory (MB) | build (ms) | p50 (ms) | "
              "p99 (ms) |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int64_t D : {int64_t{16384}, int64_t{1982464}}) {
    const absl::Time t0 = absl::Now();
    auto proj = actioncache::engine::KeyProjection::Create({D, 500, 0.01, 0});
    const double build_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
    if (!proj.ok()) return 1;
    std::vector<float> h(D), k(500);
    for (int64_t j = 0; j < D; ++j) h[j] = std::sin(0.001f * j);
    std::vector<double> ms;
    volatile float sink = 0;
    for (int i = 0; i < iterations + 5; ++i) {
      h[i % D] += 1e-3f;  // a different input every time
      const absl::Time start = absl::Now();
      (*proj)->Project(h.data(), k.data());
      if (i >= 5) ms.push_back(absl::ToDoubleMilliseconds(absl::Now() - start));
      sink = sink + k[0];
    }
    std::sort(ms.begin(), ms.end());
    std::printf("| %lld | 500 | 0.01 | %lld | %.1f | %.0f | %.3f | %.3f |\n",
                static_cast<long long>(D),
                static_cast<long long>((*proj)->nnz()),
                (*proj)->memory_bytes() / 1e6, build_ms, ms[ms.size() / 2],
                ms[ms.size() * 99 / 100]);
  }
  return 0;
}
