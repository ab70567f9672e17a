// Key projection k = R h at D = 16,384 and D = 1,982,464 (pi0.5's key
// source), d = 500, p = 0.01, with 1 and 2 threads, against the machine's
// memory bandwidth (a streaming read of a buffer far larger than the
// caches, by 1 and 2 threads).
//
// "bytes" is what one projection must read: the stored offsets and their
// index (memory_bytes) plus h. "GB/s" is bytes / p50. Where Eigen is
// installed, the same R as an Eigen::SparseMatrix (row-major, float
// values, int32 indices) times h is timed beside it, one thread, with the
// largest difference from KeyProjection's key (Eigen sums in its own
// order; KeyProjection's order is part of the key's definition).
//
//   build/bench/projection_bench [--iterations=200] [--stream_mb=512]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#ifdef AC_BENCH_EIGEN
#include <Eigen/SparseCore>
#endif

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/time/clock.h"
#include "actioncache/engine/key_projection.h"

ABSL_FLAG(int32_t, iterations, 200, "timed projections per configuration");
ABSL_FLAG(int32_t, stream_mb, 512, "buffer of the bandwidth measurement");

namespace {

using actioncache::engine::KeyProjection;

// Sum of `n` words: a plain streaming read the compiler vectorizes.
uint64_t SumWords(const uint64_t* w, size_t n) {
  uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (size_t i = 0; i + 4 <= n; i += 4) {
    s0 += w[i];
    s1 += w[i + 1];
    s2 += w[i + 2];
    s3 += w[i + 3];
  }
  return s0 + s1 + s2 + s3;
}

// Best GB/s over 10 reads of `buffer`, split evenly between `threads`.
double StreamGBs(const std::vector<uint64_t>& buffer, int threads) {
  const size_t part = buffer.size() / threads;
  double best = 0;
  for (int rep = 0; rep < 10; ++rep) {
    std::vector<uint64_t> sums(threads);
    const absl::Time start = absl::Now();
    std::vector<std::thread> workers;
    for (int t = 1; t < threads; ++t) {
      workers.emplace_back(
          [&, t] { sums[t] = SumWords(buffer.data() + t * part, part); });
    }
    sums[0] = SumWords(buffer.data(), part);
    for (std::thread& w : workers) w.join();
    const double s = absl::ToDoubleSeconds(absl::Now() - start);
    volatile uint64_t sink = sums[0];
    (void)sink;
    best = std::max(best, part * threads * sizeof(uint64_t) / s / 1e9);
  }
  return best;
}

// One table row: p50 / p99 of `iterations` projections of a changing h.
// `stream_gbs`: the streaming read with the same number of threads.
void BenchProjection(int64_t D, int threads, int iterations,
                     double stream_gbs) {
  const absl::Time t0 = absl::Now();
  auto proj = KeyProjection::Create({D, 500, 0.01, 0, threads});
  const double build_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
  if (!proj.ok()) {
    std::printf("| %lld | %d | %s |\n", static_cast<long long>(D), threads,
                proj.status().ToString().c_str());
    return;
  }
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
  const double p50 = ms[ms.size() / 2];
  const double bytes = (*proj)->memory_bytes() + D * sizeof(float);
  const double gbs = bytes / (p50 * 1e-3) / 1e9;
  std::printf(
      "| %lld | %d (%d used) | %lld | %.1f | %.0f | %.3f | %.3f | "
      "%.1f | %.0f%% |\n",
      static_cast<long long>(D), threads, (*proj)->threads_used(),
      static_cast<long long>((*proj)->nnz()), bytes / 1e6, build_ms, p50,
      ms[ms.size() * 99 / 100], gbs, 100 * gbs / stream_gbs);
}

#ifdef AC_BENCH_EIGEN
// The peer row: R built from RowColumns as an Eigen sparse matrix, R h.
void BenchEigenPeer(int64_t D, int iterations) {
  auto proj = KeyProjection::Create({D, 500, 0.01, 0, 1});
  if (!proj.ok()) return;
  const absl::Time t0 = absl::Now();
  std::vector<Eigen::Triplet<float>> entries;
  entries.reserve((*proj)->nnz());
  std::vector<int32_t> plus, minus;
  for (int r = 0; r < 500; ++r) {
    (*proj)->RowColumns(r, &plus, &minus);
    for (int32_t c : plus) entries.emplace_back(r, c, 1.0f);
    for (int32_t c : minus) entries.emplace_back(r, c, -1.0f);
  }
  Eigen::SparseMatrix<float, Eigen::RowMajor, int32_t> R(500, D);
  R.setFromTriplets(entries.begin(), entries.end());
  const double build_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
  Eigen::VectorXf h(D), k(500), ours(500);
  for (int64_t j = 0; j < D; ++j) h[j] = std::sin(0.001f * j);
  std::vector<double> ms;
  for (int i = 0; i < iterations + 5; ++i) {
    h[i % D] += 1e-3f;
    const absl::Time start = absl::Now();
    k.noalias() = R * h;
    if (i >= 5) ms.push_back(absl::ToDoubleMilliseconds(absl::Now() - start));
  }
  (*proj)->Project(h.data(), ours.data());
  std::sort(ms.begin(), ms.end());
  const double bytes =
      R.nonZeros() * (sizeof(float) + sizeof(int32_t)) + D * sizeof(float);
  std::printf(
      "| %lld | Eigen SparseMatrix x h, 1 | %lld | %.1f | %.0f | "
      "%.3f | %.3f | %.1f | largest difference from KeyProjection "
      "%.2g |\n",
      static_cast<long long>(D), static_cast<long long>(R.nonZeros()),
      bytes / 1e6, build_ms, ms[ms.size() / 2], ms[ms.size() * 99 / 100],
      bytes / (ms[ms.size() / 2] * 1e-3) / 1e9,
      (k - ours).cwiseAbs().maxCoeff());
}
#endif

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const int iterations = absl::GetFlag(FLAGS_iterations);
  std::vector<uint64_t> buffer(
      static_cast<size_t>(absl::GetFlag(FLAGS_stream_mb)) << 17, 1);
  const double stream[2] = {StreamGBs(buffer, 1), StreamGBs(buffer, 2)};
  buffer = {};
  std::printf(
      "streaming read, %d MB: 1 thread %.1f GB/s, 2 threads %.1f "
      "GB/s\n\n",
      absl::GetFlag(FLAGS_stream_mb), stream[0], stream[1]);
  std::printf(
      "| D | threads | nnz | bytes (MB) | build (ms) | p50 (ms) | "
      "p99 (ms) | GB/s at p50 | share of streaming read |\n"
      "|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int64_t D : {int64_t{16384}, int64_t{1982464}}) {
    for (int threads : {1, 2}) {
      BenchProjection(D, threads, iterations, stream[threads - 1]);
    }
#ifdef AC_BENCH_EIGEN
    BenchEigenPeer(D, iterations);
#endif
  }
  return 0;
}
