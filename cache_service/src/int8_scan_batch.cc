// DotInt8Batch (int8_scan.h): the int8 pre-scan for a batch of queries.
//
// Scoring n queries one after another reads the key matrix n times. Here
// a block of four key rows is loaded once and multiplied into the
// accumulators of up to four queries' coarse codes (16 in registers).
// The sums are exact integers in any order, so each value equals
// DotInt8's and a batch picks the same candidates as n single lookups.
#include <immintrin.h>

#include <algorithm>

#include "int8_scan.h"
#include "int8_scan_sum.h"

namespace actioncache::cache {
namespace {

constexpr size_t kRows = 4;  // key rows per block
constexpr int kGroup = 4;    // queries per group

// Rows [r, r + m) (m <= 4) against Q queries whose codes start at `codes`
// (2 x stride each), into units[b * rows + r + i].
template <int Q>
__attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni"))) void Group(
    const uint8_t* __restrict keys, size_t r, size_t m, size_t rows, int stride,
    const int8_t* __restrict codes, const Int8Query* q,
    float* __restrict units) {
  const uint8_t* k[kRows];
  for (size_t i = 0; i < kRows; ++i) {
    k[i] = keys + (r + std::min(i, m - 1)) * stride;
  }
  __m512i a[Q][kRows];
#pragma GCC unroll 4
  for (int b = 0; b < Q; ++b) {
#pragma GCC unroll 4
    for (size_t i = 0; i < kRows; ++i) a[b][i] = _mm512_setzero_si512();
  }
  for (int j = 0; j < stride; j += 64) {
    __m512i x[kRows];
#pragma GCC unroll 4
    for (size_t i = 0; i < kRows; ++i) x[i] = _mm512_loadu_si512(k[i] + j);
#pragma GCC unroll 4
    for (int b = 0; b < Q; ++b) {
      const __m512i qd = _mm512_loadu_si512(codes + 2 * b * stride + j);
#pragma GCC unroll 4
      for (size_t i = 0; i < kRows; ++i) {
        a[b][i] = _mm512_dpbusd_epi32(a[b][i], x[i], qd);
      }
    }
  }
  for (int b = 0; b < Q; ++b) {
    StoreFirst(
        units + b * rows + r,
        Int8Units(Sum4(a[b][0], a[b][1], a[b][2], a[b][3]), q[b].offset_d), m);
  }
}

}  // namespace

void DotInt8Batch(const uint8_t* keys, size_t rows, int stride,
                  const int8_t* codes, const Int8Query* q, size_t n,
                  float* units) {
  for (size_t r = 0; r < rows; r += kRows) {
    const size_t m = std::min(kRows, rows - r);
    PrefetchRowsAhead(keys, r, stride);
    size_t b = 0;
    for (; b + kGroup <= n; b += kGroup) {
      Group<kGroup>(keys, r, m, rows, stride, codes + 2 * b * stride, q + b,
                    units + b * rows);
    }
    const int8_t* c = codes + 2 * b * stride;
    float* u = units + b * rows;
    switch (n - b) {
      case 3:
        Group<3>(keys, r, m, rows, stride, c, q + b, u);
        break;
      case 2:
        Group<2>(keys, r, m, rows, stride, c, q + b, u);
        break;
      case 1:
        Group<1>(keys, r, m, rows, stride, c, q + b, u);
        break;
      default:
        break;
    }
  }
}

}  // namespace actioncache::cache
