// ScoreHalfBatch (half_scan.h): the fp16 pre-scan for a batch of queries.
//
// Scoring n queries one after another reads and converts the fp16 key
// matrix n times, and each multiply-add waits on a load of both operands.
// Here a block of key rows is loaded and converted once and every query of
// a group is multiplied into its own accumulator, so the loads are shared
// and the kernel runs at the multiply-add rate. Each (row, query) pair
// keeps exactly the accumulators and summation order of the single-query
// kernel in half_scan.cc, so its score is bit-identical to ScoreHalf's and
// a batch picks the same candidates as n single lookups.
#include <immintrin.h>

#include <algorithm>

#include "half_scan.h"

// GCC 12's AVX-512 headers trip -Wmaybe-uninitialized inside intrinsics
// (a known false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace actioncache::cache {
namespace {

using BatchFn = void (*)(const uint16_t*, size_t, int, const float*, size_t,
                         float*);

constexpr size_t kRows512 = 4;  // key rows per block (AVX-512)
constexpr int kGroup = 4;       // queries per group

__attribute__((target("avx512f"))) inline __m512 Load16(const uint16_t* p) {
  return _mm512_cvtph_ps(
      _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
}

// Rows [r, r + m) (m <= 4) against Q queries starting at q; 4 x Q
// accumulators live in registers. Rows past m repeat the last row and are
// not stored.
template <int Q>
__attribute__((target("avx512f"))) void Group512(const uint16_t* keys,
                                                 size_t r, size_t m,
                                                 size_t rows, int stride,
                                                 const float* q,
                                                 float* scores) {
  const uint16_t* k[kRows512];
  for (size_t i = 0; i < kRows512; ++i) {
    k[i] = keys + (r + std::min(i, m - 1)) * stride;
  }
  __m512 acc[kRows512][Q];
#pragma GCC unroll 4
  for (size_t i = 0; i < kRows512; ++i) {
#pragma GCC unroll 4
    for (int b = 0; b < Q; ++b) acc[i][b] = _mm512_setzero_ps();
  }
  for (int j = 0; j < stride; j += 16) {
    const __m512 x0 = Load16(k[0] + j), x1 = Load16(k[1] + j),
                 x2 = Load16(k[2] + j), x3 = Load16(k[3] + j);
#pragma GCC unroll 4
    for (int b = 0; b < Q; ++b) {
      const __m512 qq = _mm512_loadu_ps(q + b * stride + j);
      acc[0][b] = _mm512_fmadd_ps(x0, qq, acc[0][b]);
      acc[1][b] = _mm512_fmadd_ps(x1, qq, acc[1][b]);
      acc[2][b] = _mm512_fmadd_ps(x2, qq, acc[2][b]);
      acc[3][b] = _mm512_fmadd_ps(x3, qq, acc[3][b]);
    }
  }
  for (int b = 0; b < Q; ++b) {
    for (size_t i = 0; i < m; ++i) {
      scores[b * rows + r + i] = _mm512_reduce_add_ps(acc[i][b]);
    }
  }
}

__attribute__((target("avx512f"))) void Batch512(const uint16_t* keys,
                                                 size_t rows, int stride,
                                                 const float* queries,
                                                 size_t n, float* scores) {
  for (size_t r = 0; r < rows; r += kRows512) {
    const size_t m = std::min(kRows512, rows - r);
    size_t b = 0;
    for (; b + kGroup <= n; b += kGroup) {
      Group512<kGroup>(keys, r, m, rows, stride, queries + b * stride,
                       scores + b * rows);
    }
    const float* q = queries + b * stride;
    float* s = scores + b * rows;
    switch (n - b) {
      case 3: Group512<3>(keys, r, m, rows, stride, q, s); break;
      case 2: Group512<2>(keys, r, m, rows, stride, q, s); break;
      case 1: Group512<1>(keys, r, m, rows, stride, q, s); break;
      default: break;
    }
  }
}

__attribute__((target("avx2,fma,f16c"))) float Sum8(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

// One row against Q queries, two accumulators per query (as Score256).
template <int Q>
__attribute__((target("avx2,fma,f16c"))) void Group256(const uint16_t* k,
                                                       size_t r, size_t rows,
                                                       int stride,
                                                       const float* q,
                                                       float* scores) {
  __m256 lo[Q], hi[Q];
#pragma GCC unroll 4
  for (int b = 0; b < Q; ++b) lo[b] = hi[b] = _mm256_setzero_ps();
  for (int j = 0; j < stride; j += 16) {
    const __m256 x0 = _mm256_cvtph_ps(
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(k + j)));
    const __m256 x1 = _mm256_cvtph_ps(
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(k + j + 8)));
#pragma GCC unroll 4
    for (int b = 0; b < Q; ++b) {
      lo[b] = _mm256_fmadd_ps(x0, _mm256_loadu_ps(q + b * stride + j), lo[b]);
      hi[b] =
          _mm256_fmadd_ps(x1, _mm256_loadu_ps(q + b * stride + j + 8), hi[b]);
    }
  }
  for (int b = 0; b < Q; ++b) {
    scores[b * rows + r] = Sum8(_mm256_add_ps(lo[b], hi[b]));
  }
}

__attribute__((target("avx2,fma,f16c"))) void Batch256(const uint16_t* keys,
                                                       size_t rows, int stride,
                                                       const float* queries,
                                                       size_t n,
                                                       float* scores) {
  for (size_t r = 0; r < rows; ++r) {
    const uint16_t* k = keys + r * stride;
    size_t b = 0;
    for (; b + kGroup <= n; b += kGroup) {
      Group256<kGroup>(k, r, rows, stride, queries + b * stride,
                       scores + b * rows);
    }
    const float* q = queries + b * stride;
    float* s = scores + b * rows;
    switch (n - b) {
      case 3: Group256<3>(k, r, rows, stride, q, s); break;
      case 2: Group256<2>(k, r, rows, stride, q, s); break;
      case 1: Group256<1>(k, r, rows, stride, q, s); break;
      default: break;
    }
  }
}

BatchFn PickBatchFn() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return Batch512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
      CpuHasF16c()) {
    return Batch256;
  }
  return nullptr;
}

// Resolved once; immutable afterwards, so safe to share between threads.
BatchFn BatchScorer() {
  static const BatchFn fn = PickBatchFn();
  return fn;
}

}  // namespace

void ScoreHalfBatch(const uint16_t* keys, size_t rows, int stride,
                    const float* queries, size_t n, float* scores) {
  BatchScorer()(keys, rows, stride, queries, n, scores);
}

}  // namespace actioncache::cache
