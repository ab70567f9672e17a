// The scan reads the whole C x d key matrix once per query, so it must run
// at memory speed. A plain dot-product loop does not: its single
// accumulator makes every row a chain of dependent FMAs (latency-bound,
// about 2x slower at C = 3,000). These kernels score four rows at a time
// with four independent accumulators, handle the d % width tail with a
// masked load instead of a scalar loop, and, for batches, score each block
// of rows against every query while the rows are still in L1.
//
// The instruction set is picked once at run time: AVX-512 or AVX2+FMA
// where the CPU has them, a portable scalar loop otherwise. All paths
// compute the same dot products up to float rounding order.
#include "scan_kernels.h"

#include <immintrin.h>

// GCC 12's avx512fintrin.h trips -Wmaybe-uninitialized inside the masked
// load intrinsic itself (a known false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>

namespace actioncache::cache {
namespace {

constexpr size_t kRowBlock = 4;

// Scores rows [r0, r0 + m) (m <= 4) against one query into out[0..m).
using BlockFn = void (*)(const float* keys, size_t r0, size_t m, int dim,
                         const float* query, float* out);

__attribute__((target("avx512f"))) inline float Sum512(__m512 v) {
  return _mm512_reduce_add_ps(v);
}

__attribute__((target("avx512f"))) void Block512(const float* keys, size_t r0,
                                                 size_t m, int dim,
                                                 const float* query,
                                                 float* out) {
  __m512 acc[kRowBlock] = {_mm512_setzero_ps(), _mm512_setzero_ps(),
                           _mm512_setzero_ps(), _mm512_setzero_ps()};
  const float* rows[kRowBlock];
  for (size_t i = 0; i < kRowBlock; ++i) {
    rows[i] = keys + (r0 + std::min(i, m - 1)) * dim;
  }
  int j = 0;
  for (; j + 16 <= dim; j += 16) {
    const __m512 q = _mm512_loadu_ps(query + j);
    for (size_t i = 0; i < kRowBlock; ++i) {
      acc[i] = _mm512_fmadd_ps(_mm512_loadu_ps(rows[i] + j), q, acc[i]);
    }
  }
  if (j < dim) {
    const __mmask16 mask = static_cast<__mmask16>((1u << (dim - j)) - 1);
    const __m512 q = _mm512_maskz_loadu_ps(mask, query + j);
    for (size_t i = 0; i < kRowBlock; ++i) {
      acc[i] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mask, rows[i] + j), q,
                               acc[i]);
    }
  }
  for (size_t i = 0; i < m; ++i) out[i] = Sum512(acc[i]);
}

__attribute__((target("avx2,fma"))) inline float Sum256(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

__attribute__((target("avx2,fma"))) void Block256(const float* keys, size_t r0,
                                                  size_t m, int dim,
                                                  const float* query,
                                                  float* out) {
  __m256 acc[kRowBlock] = {_mm256_setzero_ps(), _mm256_setzero_ps(),
                           _mm256_setzero_ps(), _mm256_setzero_ps()};
  const float* rows[kRowBlock];
  for (size_t i = 0; i < kRowBlock; ++i) {
    rows[i] = keys + (r0 + std::min(i, m - 1)) * dim;
  }
  int j = 0;
  for (; j + 8 <= dim; j += 8) {
    const __m256 q = _mm256_loadu_ps(query + j);
    for (size_t i = 0; i < kRowBlock; ++i) {
      acc[i] = _mm256_fmadd_ps(_mm256_loadu_ps(rows[i] + j), q, acc[i]);
    }
  }
  float tail[kRowBlock] = {0, 0, 0, 0};
  for (; j < dim; ++j) {
    for (size_t i = 0; i < kRowBlock; ++i) tail[i] += rows[i][j] * query[j];
  }
  for (size_t i = 0; i < m; ++i) out[i] = Sum256(acc[i]) + tail[i];
}

void BlockScalar(const float* keys, size_t r0, size_t m, int dim,
                 const float* query, float* out) {
  for (size_t i = 0; i < m; ++i) {
    const float* row = keys + (r0 + i) * dim;
    float s[4] = {0, 0, 0, 0};
    int j = 0;
    for (; j + 4 <= dim; j += 4) {
      for (int k = 0; k < 4; ++k) s[k] += row[j + k] * query[j + k];
    }
    for (; j < dim; ++j) s[0] += row[j] * query[j];
    out[i] = (s[0] + s[1]) + (s[2] + s[3]);
  }
}

BlockFn PickBlockFn() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return Block512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    return Block256;
  }
  return BlockScalar;
}

// Resolved once; immutable afterwards, so safe to share between threads.
BlockFn Kernel() {
  static const BlockFn fn = PickBlockFn();
  return fn;
}

void Keep(ScanBest& best, size_t row, float score) {
  if (score > best.score) {
    best.score = score;
    best.row = row;
  }
}

}  // namespace

ScanBest ScanTopOne(const float* keys, size_t rows, int dim,
                    const float* query) {
  const BlockFn block = Kernel();
  ScanBest best;
  float s[kRowBlock];
  for (size_t r = 0; r < rows; r += kRowBlock) {
    const size_t m = std::min(kRowBlock, rows - r);
    block(keys, r, m, dim, query, s);
    for (size_t i = 0; i < m; ++i) Keep(best, r + i, s[i]);
  }
  return best;
}

float ScanDot(const float* a, const float* b, int dim) {
  float s = 0;
  Kernel()(a, 0, 1, dim, b, &s);
  return s;
}

void ScanTopOneBatch(const float* keys, size_t rows, int dim,
                     const float* queries, size_t n, ScanBest* best) {
  const BlockFn block = Kernel();
  std::fill(best, best + n, ScanBest{});
  float s[kRowBlock];
  for (size_t r = 0; r < rows; r += kRowBlock) {
    const size_t m = std::min(kRowBlock, rows - r);
    for (size_t q = 0; q < n; ++q) {
      block(keys, r, m, dim, queries + q * dim, s);
      for (size_t i = 0; i < m; ++i) Keep(best[q], r + i, s[i]);
    }
  }
}

}  // namespace actioncache::cache
