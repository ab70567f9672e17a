// What the int8 kernels share (internal; int8_scan.h): horizontal sums,
// the rows' prefetch, the in-place multiply-add and masked stores.
// Including it also silences, for the rest of the kernel's file, GCC 12's
// -W(maybe-)uninitialized inside its AVX-512 intrinsics headers (a known
// false positive).
#ifndef ACTIONCACHE_CACHE_SRC_INT8_SCAN_SUM_H_
#define ACTIONCACHE_CACHE_SRC_INT8_SCAN_SUM_H_

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include "int8_scan.h"

namespace actioncache::cache {

// {sum(a0), sum(a1), sum(a2), sum(a3)} of four int32 accumulators, in a
// transpose-and-add that costs about a third of four separate reductions.
__attribute__((target("avx512f"))) inline __m128i Sum4(__m512i a0, __m512i a1,
                                                       __m512i a2, __m512i a3) {
  const __m512i t0 = _mm512_add_epi32(_mm512_unpacklo_epi32(a0, a1),
                                      _mm512_unpackhi_epi32(a0, a1));
  const __m512i t1 = _mm512_add_epi32(_mm512_unpacklo_epi32(a2, a3),
                                      _mm512_unpackhi_epi32(a2, a3));
  const __m512i u = _mm512_add_epi32(_mm512_unpacklo_epi64(t0, t1),
                                     _mm512_unpackhi_epi64(t0, t1));
  const __m256i h = _mm256_add_epi32(_mm512_castsi512_si256(u),
                                     _mm512_extracti64x4_epi64(u, 1));
  return _mm_add_epi32(_mm256_castsi256_si128(h),
                       _mm256_extracti128_si256(h, 1));
}

// From the u8 x s8 sums of four rows to float(sum - offset), the exact
// integer sum of signed codes (one rounding above 2^24; int8_scan.h).
__attribute__((target("avx512f"))) inline __m128 Int8Units(__m128i sum,
                                                           int32_t offset) {
  return _mm_cvtepi32_ps(_mm_sub_epi32(sum, _mm_set1_epi32(offset)));
}

// Asks for the 4 rows kPrefetchBytes past row r of `keys` (2 KB at d = 500)
// to be loaded into L1 while rows r.. are scored. A lookup usually runs
// just after the encoder, which has pushed the int8 matrix out of the
// caches; this keeps the scan from waiting on memory (about 40% faster at
// C = 3,000 from cold caches). Prefetches never fault, so running past
// the end is harmless.
inline constexpr size_t kPrefetchBytes = 4096;
inline void PrefetchRowsAhead(const uint8_t* keys, size_t r, int stride) {
  const char* p =
      reinterpret_cast<const char*>(keys + r * stride) + kPrefetchBytes;
  for (size_t b = 0; b < 4 * static_cast<size_t>(stride); b += 64) {
    __builtin_prefetch(p + b);
  }
}

// a += the u8 x s8 dot products of x and q, four bytes per lane, in a's
// own register. GCC 12 compiles _mm512_dpbusd_epi32 into a copy of the
// accumulator and the multiply-add into the copy, a move per call; this
// form updates it where it is (a named variable, not an array element,
// which GCC would keep in memory).
__attribute__((target("avx512f,avx512vnni"))) inline void DotAccumulate(
    __m512i& a, __m512i x, __m512i q) {
  asm("vpdpbusd %[q], %[x], %[a]" : [a] "+v"(a) : [x] "v"(x), [q] "v"(q));
}

// Stores lanes [0, m) of v at p (1 <= m <= 4), nothing past them.
__attribute__((target("avx512f,avx512vl"))) inline void StoreFirst(float* p,
                                                                   __m128 v,
                                                                   size_t m) {
  _mm_mask_storeu_ps(p, static_cast<__mmask8>((1u << m) - 1), v);
}

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_INT8_SCAN_SUM_H_
