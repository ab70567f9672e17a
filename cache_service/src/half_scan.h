// Half-precision pre-scan behind FlatIndex (internal).
//
// A lookup is bound by the bytes it reads. Scoring every key from an
// IEEE fp16 copy halves them; the exact fp32 scores of the few keys that
// could still be the best are then computed from the fp32 matrix, so the
// answer is the exact top-1. For a unit query q and key k with fp16 copy
// k', |q.k - q.k'| <= ||k - k'|| = e_k (Cauchy-Schwarz), and the fp32
// accumulation of q.k' adds at most gamma = d * 2^-23. So with
//   LB = max_k (s'_k - e_k) - gamma,
// every key with s'_k + e_k + gamma < LB is provably worse than some other
// key, and only the rest are rescored exactly.
#ifndef ACTIONCACHE_CACHE_SRC_HALF_SCAN_H_
#define ACTIONCACHE_CACHE_SRC_HALF_SCAN_H_

#include <cpuid.h>

#include <cstddef>
#include <cstdint>

namespace actioncache::cache {

// Whether the CPU converts fp16 (CPUID leaf 1, ECX bit 29); Clang 14's
// __builtin_cpu_supports knows no "f16c".
inline bool CpuHasF16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  return __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C) != 0;
}

// True when the CPU converts fp16 in hardware (AVX-512F, or AVX2 + F16C).
bool HalfScanSupported();

// Rows of fp16 keys are padded with zeros to a multiple of 16 floats.
inline int HalfStride(int dim) { return (dim + 15) / 16 * 16; }

// Converts n floats to fp16 (round to nearest even) into out[0..n) and
// returns ||in - half(in)||, the key's error bound e_k.
// REQUIRES: HalfScanSupported().
float ToHalf(const float* in, size_t n, uint16_t* out);

// scores[r] = q . keys[r] for rows [0, rows), with keys fp16 at `stride`
// and q fp32 padded with zeros to `stride`. REQUIRES: HalfScanSupported().
void ScoreHalf(const uint16_t* keys, size_t rows, int stride, const float* q,
               float* scores);

// ScoreHalf for n queries (n x stride, each padded with zeros) into
// scores[i * rows + r]. Each block of key rows is converted once and
// scored against every query while it is in registers, so a batch costs
// about one pass over the keys plus the multiply-adds; each score is
// bit-identical to ScoreHalf's. REQUIRES: HalfScanSupported().
void ScoreHalfBatch(const uint16_t* keys, size_t rows, int stride,
                    const float* queries, size_t n, float* scores);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_HALF_SCAN_H_
