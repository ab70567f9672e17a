#include "half_scan.h"

#include <immintrin.h>

#include <cmath>

// GCC 12's AVX-512 headers trip -Wmaybe-uninitialized inside intrinsics
// (a known false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace actioncache::cache {
namespace {

using ScoreFn = void (*)(const uint16_t*, size_t, int, const float*, float*);

__attribute__((target("avx512f"))) inline __m512 Load16(const uint16_t* p) {
  return _mm512_cvtph_ps(
      _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
}

// Four rows per pass, four independent accumulators (see scan_kernels.cc).
__attribute__((target("avx512f"))) void Score512(const uint16_t* keys,
                                                 size_t rows, int stride,
                                                 const float* q,
                                                 float* scores) {
  size_t r = 0;
  for (; r + 4 <= rows; r += 4) {
    const uint16_t* k = keys + r * stride;
    __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    for (int j = 0; j < stride; j += 16) {
      const __m512 qq = _mm512_loadu_ps(q + j);
      a0 = _mm512_fmadd_ps(Load16(k + j), qq, a0);
      a1 = _mm512_fmadd_ps(Load16(k + stride + j), qq, a1);
      a2 = _mm512_fmadd_ps(Load16(k + 2 * stride + j), qq, a2);
      a3 = _mm512_fmadd_ps(Load16(k + 3 * stride + j), qq, a3);
    }
    scores[r] = _mm512_reduce_add_ps(a0);
    scores[r + 1] = _mm512_reduce_add_ps(a1);
    scores[r + 2] = _mm512_reduce_add_ps(a2);
    scores[r + 3] = _mm512_reduce_add_ps(a3);
  }
  for (; r < rows; ++r) {
    __m512 a = _mm512_setzero_ps();
    for (int j = 0; j < stride; j += 16) {
      a = _mm512_fmadd_ps(Load16(keys + r * stride + j),
                          _mm512_loadu_ps(q + j), a);
    }
    scores[r] = _mm512_reduce_add_ps(a);
  }
}

__attribute__((target("avx2,fma,f16c"))) float Sum8(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

__attribute__((target("avx2,fma,f16c"))) void Score256(const uint16_t* keys,
                                                       size_t rows, int stride,
                                                       const float* q,
                                                       float* scores) {
  for (size_t r = 0; r < rows; ++r) {
    const uint16_t* k = keys + r * stride;
    __m256 a0 = _mm256_setzero_ps(), a1 = a0;
    for (int j = 0; j < stride; j += 16) {
      a0 = _mm256_fmadd_ps(
          _mm256_cvtph_ps(_mm_loadu_si128(
              reinterpret_cast<const __m128i*>(k + j))),
          _mm256_loadu_ps(q + j), a0);
      a1 = _mm256_fmadd_ps(
          _mm256_cvtph_ps(_mm_loadu_si128(
              reinterpret_cast<const __m128i*>(k + j + 8))),
          _mm256_loadu_ps(q + j + 8), a1);
    }
    scores[r] = Sum8(_mm256_add_ps(a0, a1));
  }
}

__attribute__((target("f16c"))) float ToHalfF16c(const float* in, size_t n,
                                                 uint16_t* out) {
  double err = 0;
  for (size_t i = 0; i < n; ++i) {
    const __m128i h = _mm_cvtps_ph(_mm_set_ss(in[i]), _MM_FROUND_TO_NEAREST_INT);
    out[i] = static_cast<uint16_t>(_mm_extract_epi16(h, 0));
    const float back = _mm_cvtss_f32(_mm_cvtph_ps(h));
    err += (static_cast<double>(in[i]) - back) * (in[i] - back);
  }
  // Round the bound up so it stays a bound after conversion to float.
  return std::nextafter(static_cast<float>(std::sqrt(err)), 1.0f);
}

ScoreFn PickScoreFn() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return Score512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
      CpuHasF16c()) {
    return Score256;
  }
  return nullptr;
}

// Resolved once; immutable afterwards, so safe to share between threads.
ScoreFn Scorer() {
  static const ScoreFn fn = PickScoreFn();
  return fn;
}

}  // namespace

bool HalfScanSupported() { return Scorer() != nullptr; }

float ToHalf(const float* in, size_t n, uint16_t* out) {
  return ToHalfF16c(in, n, out);
}

void ScoreHalf(const uint16_t* keys, size_t rows, int stride, const float* q,
               float* scores) {
  Scorer()(keys, rows, stride, q, scores);
}

}  // namespace actioncache::cache
