// The int8 codes and bounds of keys and queries (int8_scan.h): for each, a
// reference loop and an AVX-512 one that gives the same codes eight
// elements at a time.
#include <immintrin.h>

#include <algorithm>
#include <cmath>

#include "int8_round.h"
#include "int8_scan.h"
#include "int8_scan_sum.h"

namespace actioncache::cache {
namespace {

using int8::Code;
using int8::kInflate;
using int8::MaxAbs;
using int8::UpperFloat;

// The bounds from the three sums of squares, and the code offsets.
Int8Query Finish(Int8Query q, double err2, double coarse2, double norm2,
                 int32_t sum_d, int32_t sum_g) {
  q.offset_d = 128 * sum_d;
  q.offset_g = 128 * sum_g;
  q.err = UpperFloat(std::sqrt(err2) * kInflate);
  q.err_coarse = UpperFloat(std::sqrt(coarse2) * kInflate);
  q.norm = UpperFloat(std::sqrt(norm2) * kInflate);
  return q;
}

__attribute__((target("avx512f"))) float MaxAbs512(const float* v, int n) {
  __m512 top = _mm512_setzero_ps();
  for (int j = 0; j < n; j += 16) {
    const __mmask16 m = n - j >= 16
                            ? __mmask16{0xFFFF}
                            : static_cast<__mmask16>((1u << (n - j)) - 1);
    top = _mm512_max_ps(top, _mm512_abs_ps(_mm512_maskz_loadu_ps(m, v + j)));
  }
  return _mm512_reduce_max_ps(top);
}

// round(x) to nearest even, clamped to [-127, 127], as Code() does.
__attribute__((target("avx512f"))) inline __m512d Code512(__m512d x) {
  const __m512d r =
      _mm512_roundscale_pd(x, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  return _mm512_min_pd(_mm512_max_pd(r, _mm512_set1_pd(-127.0)),
                       _mm512_set1_pd(127.0));
}

__attribute__((target("avx512f"))) inline int32_t Total(__m256i v) {
  return _mm512_reduce_add_epi32(
      _mm512_inserti64x4(_mm512_setzero_si512(), v, 0));
}

// `unit` = t = MaxAbs(query) / (127 * 256). REQUIRES: t > 0, finite.
__attribute__((target("avx512f,avx512bw,avx512vl,fma"))) Int8Query
QuantizeQuery512(const float* query, int dim, int stride, float unit,
                 int8_t* codes) {
  Int8Query q;
  q.unit = unit;
  const __m512d t = _mm512_set1_pd(q.unit);
  const __m512d t256 = _mm512_set1_pd(256.0 * q.unit);
  const __m512d k256 = _mm512_set1_pd(256.0);
  __m512d err2 = _mm512_setzero_pd(), coarse2 = err2, norm2 = err2;
  __m256i sum_d = _mm256_setzero_si256(), sum_g = sum_d;
  std::fill(codes, codes + 2 * stride, int8_t{0});
  for (int j = 0; j < dim; j += 8) {
    const __mmask8 m = dim - j >= 8
                           ? __mmask8{0xFF}
                           : static_cast<__mmask8>((1u << (dim - j)) - 1);
    const __m512d x = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(m, query + j));
    const __m512d d = Code512(_mm512_div_pd(x, t256));
    const __m512d coarse = _mm512_fnmadd_pd(t256, d, x);
    const __m512d g = Code512(_mm512_div_pd(coarse, t));
    const __m512d diff = _mm512_fnmadd_pd(t, _mm512_fmadd_pd(k256, d, g), x);
    err2 = _mm512_fmadd_pd(diff, diff, err2);
    coarse2 = _mm512_fmadd_pd(coarse, coarse, coarse2);
    norm2 = _mm512_fmadd_pd(x, x, norm2);
    const __m256i di = _mm512_cvtpd_epi32(d), gi = _mm512_cvtpd_epi32(g);
    sum_d = _mm256_add_epi32(sum_d, di);
    sum_g = _mm256_add_epi32(sum_g, gi);
    _mm256_mask_cvtepi32_storeu_epi8(codes + j, m, di);
    _mm256_mask_cvtepi32_storeu_epi8(codes + stride + j, m, gi);
  }
  return Finish(q, _mm512_reduce_add_pd(err2), _mm512_reduce_add_pd(coarse2),
                _mm512_reduce_add_pd(norm2), Total(sum_d), Total(sum_g));
}

// `s` = MaxAbs(key) / 127. REQUIRES: s > 0, finite.
__attribute__((target("avx512f,avx512bw,avx512vl,fma"))) Int8KeyInfo
QuantizeKey512(const float* key, int dim, int stride, float s, uint8_t* out) {
  const __m512d vs = _mm512_set1_pd(s);
  const __m256i bias = _mm256_set1_epi32(128);
  __m512d err2 = _mm512_setzero_pd(), norm2 = err2;
  for (int j = 0; j < dim; j += 8) {
    const __mmask8 m = dim - j >= 8
                           ? __mmask8{0xFF}
                           : static_cast<__mmask8>((1u << (dim - j)) - 1);
    const __m512d x = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(m, key + j));
    const __m512d c = Code512(_mm512_div_pd(x, vs));
    const __m512d diff = _mm512_fnmadd_pd(vs, c, x);
    err2 = _mm512_fmadd_pd(diff, diff, err2);
    norm2 = _mm512_fmadd_pd(x, x, norm2);
    _mm256_mask_cvtepi32_storeu_epi8(
        out + j, m, _mm256_add_epi32(_mm512_cvtpd_epi32(c), bias));
  }
  std::fill(out + dim, out + stride, uint8_t{128});
  const double err = std::sqrt(_mm512_reduce_add_pd(err2));
  return Int8KeyInfo{s, UpperFloat(err),
                     UpperFloat(std::sqrt(_mm512_reduce_add_pd(norm2)) + err)};
}

}  // namespace

Int8KeyInfo QuantizeKeyScalar(const float* key, int dim, int stride,
                              uint8_t* out) {
  const float s = MaxAbs(key, dim) / 127.0f;
  double err2 = 0, norm2 = 0;
  for (int j = 0; j < dim; ++j) {
    const double x = key[j];
    const int c = s > 0 ? Code(x / static_cast<double>(s)) : 0;
    out[j] = static_cast<uint8_t>(c + 128);
    const double diff = std::fma(-static_cast<double>(s), c, x);
    err2 += diff * diff;
    norm2 += x * x;
  }
  std::fill(out + dim, out + stride, uint8_t{128});
  const double err = std::sqrt(err2);
  return Int8KeyInfo{s, UpperFloat(err), UpperFloat(std::sqrt(norm2) + err)};
}

Int8KeyInfo QuantizeKey(const float* key, int dim, int stride, uint8_t* out) {
  if (!Int8ScanSupported()) return QuantizeKeyScalar(key, dim, stride, out);
  const float top = MaxAbs512(key, dim);
  const float s = top / 127.0f;
  if (!(s > 0) || !std::isfinite(top)) {
    return QuantizeKeyScalar(key, dim, stride, out);
  }
  return QuantizeKey512(key, dim, stride, s, out);
}

Int8Query QuantizeQueryScalar(const float* query, int dim, int stride,
                              int8_t* codes) {
  Int8Query q;
  q.unit = MaxAbs(query, dim) / (127.0f * 256.0f);
  const double t = q.unit;
  double err2 = 0, coarse2 = 0, norm2 = 0;
  int32_t sum_d = 0, sum_g = 0;
  std::fill(codes, codes + 2 * stride, int8_t{0});
  for (int j = 0; j < dim; ++j) {
    const double x = query[j];
    const int d = t > 0 ? Code(x / (256 * t)) : 0;
    const double coarse = std::fma(-256 * t, d, x);
    const int g = t > 0 ? Code(coarse / t) : 0;
    const double diff = std::fma(-t, 256 * d + g, x);
    codes[j] = static_cast<int8_t>(d);
    codes[stride + j] = static_cast<int8_t>(g);
    sum_d += d;
    sum_g += g;
    err2 += diff * diff;
    coarse2 += coarse * coarse;
    norm2 += x * x;
  }
  return Finish(q, err2, coarse2, norm2, sum_d, sum_g);
}

Int8Query QuantizeQuery(const float* query, int dim, int stride,
                        int8_t* codes) {
  if (!Int8ScanSupported()) {
    return QuantizeQueryScalar(query, dim, stride, codes);
  }
  const float top = MaxAbs512(query, dim);
  const float unit = top / (127.0f * 256.0f);
  if (!(unit > 0) || !std::isfinite(top)) {
    return QuantizeQueryScalar(query, dim, stride, codes);
  }
  return QuantizeQuery512(query, dim, stride, unit, codes);
}

}  // namespace actioncache::cache
