// The single-query VNNI kernel and the bound pass (see int8_scan.h for
// the exactness proof; the quantisers are in int8_quantize.cc).
#include "int8_scan.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "int8_scan_sum.h"

namespace actioncache::cache {
namespace {

// Eight rows per pass, eight accumulators updated in place (enough
// independent chains to keep the multiply-adds busy); rows past the end
// repeat the last one and are not stored.
__attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni"))) void Dot512(
    const uint8_t* __restrict keys, size_t rows, int stride,
    const int8_t* __restrict codes, int32_t offset, float* __restrict units) {
  for (size_t r = 0; r < rows; r += 8) {
    const size_t m = std::min<size_t>(8, rows - r);
    PrefetchRowsAhead(keys, r, stride);
    PrefetchRowsAhead(keys, r + 4, stride);
    auto row = [&](size_t i) {
      return keys + (r + std::min(i, m - 1)) * stride;
    };
    const uint8_t *k0 = row(0), *k1 = row(1), *k2 = row(2), *k3 = row(3);
    const uint8_t *k4 = row(4), *k5 = row(5), *k6 = row(6), *k7 = row(7);
    __m512i a0 = _mm512_setzero_si512(), a1 = a0, a2 = a0, a3 = a0;
    __m512i a4 = a0, a5 = a0, a6 = a0, a7 = a0;
    for (int j = 0; j < stride; j += 64) {
      const __m512i q = _mm512_loadu_si512(codes + j);
      DotAccumulate(a0, _mm512_loadu_si512(k0 + j), q);
      DotAccumulate(a1, _mm512_loadu_si512(k1 + j), q);
      DotAccumulate(a2, _mm512_loadu_si512(k2 + j), q);
      DotAccumulate(a3, _mm512_loadu_si512(k3 + j), q);
      DotAccumulate(a4, _mm512_loadu_si512(k4 + j), q);
      DotAccumulate(a5, _mm512_loadu_si512(k5 + j), q);
      DotAccumulate(a6, _mm512_loadu_si512(k6 + j), q);
      DotAccumulate(a7, _mm512_loadu_si512(k7 + j), q);
    }
    StoreFirst(units + r, Int8Units(Sum4(a0, a1, a2, a3), offset),
               std::min<size_t>(m, 4));
    if (m > 4) {
      StoreFirst(units + r + 4, Int8Units(Sum4(a4, a5, a6, a7), offset), m - 4);
    }
  }
}

// One row against one set of codes: the u8 x s8 sum.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) int32_t RowSum512(
    const uint8_t* __restrict key, int stride, const int8_t* __restrict codes) {
  __m512i a = _mm512_setzero_si512();
  for (int j = 0; j < stride; j += 64) {
    a = _mm512_dpbusd_epi32(a, _mm512_loadu_si512(key + j),
                            _mm512_loadu_si512(codes + j));
  }
  return _mm512_reduce_add_epi32(a);
}

__attribute__((target("avx512f"))) inline __mmask16 Tail(size_t left) {
  return left >= 16 ? __mmask16{0xFFFF}
                    : static_cast<__mmask16>((1u << left) - 1);
}

// hi = A + W and max(A - W), 16 rows per step (int8_scan.h).
__attribute__((target("avx512f"))) float Bounds512(
    const float* __restrict units, const float* __restrict scale,
    const float* __restrict err, const float* __restrict norm, size_t rows,
    float t, float nq, float fk, float* __restrict hi) {
  const __m512 vt = _mm512_set1_ps(t), vnq = _mm512_set1_ps(nq),
               vfk = _mm512_set1_ps(fk), slack = _mm512_set1_ps(0x1.0p-18f);
  __m512 lb = _mm512_set1_ps(-8.0f);
  for (size_t r = 0; r < rows; r += 16) {
    const __mmask16 m = Tail(rows - r);
    const __m512 a =
        _mm512_mul_ps(_mm512_mul_ps(_mm512_maskz_loadu_ps(m, scale + r), vt),
                      _mm512_maskz_loadu_ps(m, units + r));
    const __m512 w = _mm512_fmadd_ps(
        vnq, _mm512_maskz_loadu_ps(m, err + r),
        _mm512_fmadd_ps(vfk, _mm512_maskz_loadu_ps(m, norm + r), slack));
    _mm512_mask_storeu_ps(hi + r, m, _mm512_add_ps(a, w));
    lb = _mm512_mask_max_ps(lb, m, lb, _mm512_sub_ps(a, w));
  }
  return _mm512_reduce_max_ps(lb);
}

// Appends the rows of [0, m) with hi >= lb to `s` (row numbers + r0).
__attribute__((target("avx512f"))) void Keep512(const float* __restrict hi,
                                                const float* __restrict units,
                                                size_t r0, size_t m, float lb,
                                                Int8Survivors* s) {
  const __m512 vlb = _mm512_set1_ps(lb);
  for (size_t r = 0; r < m; r += 16) {
    const __mmask16 mask = Tail(m - r);
    unsigned keep = _mm512_mask_cmp_ps_mask(
        mask, _mm512_maskz_loadu_ps(mask, hi + r), vlb, _CMP_GE_OQ);
    for (; keep != 0; keep &= keep - 1) {
      const size_t i = r + static_cast<size_t>(__builtin_ctz(keep));
      s->rows.push_back(static_cast<uint32_t>(r0 + i));
      s->units.push_back(units[i]);
      s->hi.push_back(hi[i]);
    }
  }
}

// Keeps the survivors with hi >= s->lb, in order.
void Prune(Int8Survivors* s) {
  size_t n = 0;
  for (size_t i = 0; i < s->rows.size(); ++i) {
    if (!(s->hi[i] >= s->lb)) continue;
    s->rows[n] = s->rows[i];
    s->units[n] = s->units[i];
    s->hi[n] = s->hi[i];
    ++n;
  }
  s->rows.resize(n);
  s->units.resize(n);
  s->hi.resize(n);
}

// f + d 2^-23 n_q; the 2^-20 inflation of f and n_q covers its rounding.
float QueryTerm(float f, int dim, const Int8Query& q) {
  return f + static_cast<float>(dim) * 0x1.0p-23f * q.norm;
}

bool Supported() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") &&
         __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512vnni");
}

}  // namespace

// Resolved once; immutable afterwards, so safe to share between threads.
bool Int8ScanSupported() {
  static const bool supported = Supported();
  return supported;
}

void DotInt8(const uint8_t* keys, size_t rows, int stride, const int8_t* codes,
             const Int8Query& q, float* units) {
  Dot512(keys, rows, stride, codes, q.offset_d, units);
}

void Int8Fold(const float* units, size_t r0, size_t m, const Int8Keys& keys,
              int dim, const Int8Query& q, float* scratch, Int8Survivors* s) {
  const float lb = Bounds512(units, keys.scale + r0, keys.err + r0,
                             keys.norm + r0, m, 256.0f * q.unit, q.norm,
                             QueryTerm(q.err_coarse, dim, q), scratch);
  s->lb = std::max(s->lb, lb);
  Keep512(scratch, units, r0, m, s->lb, s);
}

void Int8Refine(const Int8Keys& keys, int dim, const int8_t* codes,
                const Int8Query& q, Int8Survivors* s) {
  Prune(s);
  const float fk = QueryTerm(q.err, dim, q);
  for (size_t i = 0; i < s->rows.size(); ++i) {
    const size_t r = s->rows[i];
    const int32_t fine = RowSum512(keys.codes + r * keys.stride, keys.stride,
                                   codes + keys.stride) -
                         q.offset_g;
    const float units = 256.0f * s->units[i] + static_cast<float>(fine);
    const float a = keys.scale[r] * q.unit * units;
    const float w = q.norm * keys.err[r] + fk * keys.norm[r] + 0x1.0p-18f;
    s->hi[i] = a + w;
    s->lb = std::max(s->lb, a - w);
  }
  Prune(s);
}

}  // namespace actioncache::cache
