// DotInt8Batch (int8_scan.h): the int8 pre-scan for a batch of queries.
//
// Scoring n queries one after another reads the key matrix n times. Here
// a block of four key rows is loaded once and multiplied into the
// accumulators of four queries' coarse codes (16 in registers); a group
// of fewer than four repeats its last query and stores only its own. The
// sums are exact integers in any order, so each value equals DotInt8's
// and a batch picks the same candidates as n single lookups.
#include <immintrin.h>

#include <algorithm>

#include "int8_scan.h"
#include "int8_scan_sum.h"

namespace actioncache::cache {
namespace {

constexpr size_t kRows = 4;   // key rows per block
constexpr size_t kGroup = 4;  // queries per group

// One query's codes q against four key rows x0..x3, into a0..a3.
__attribute__((target("avx512f,avx512vnni"))) inline void Row4(
    __m512i& a0, __m512i& a1, __m512i& a2, __m512i& a3, __m512i x0, __m512i x1,
    __m512i x2, __m512i x3, __m512i q) {
  DotAccumulate(a0, x0, q);
  DotAccumulate(a1, x1, q);
  DotAccumulate(a2, x2, q);
  DotAccumulate(a3, x3, q);
}

// Queries [b, b + count) of the batch (count <= 4), with codes at
// codes + 2 b stride, against rows [r, r + m) (m <= 4), into
// units[(b + i) * rows + r ..]. The 16 accumulators are named so that
// each stays in a register, updated in place (DotAccumulate).
__attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni"))) void Group(
    const uint8_t* __restrict keys, size_t r, size_t m, size_t rows, int stride,
    const int8_t* __restrict codes, const Int8Query* q, size_t b, size_t count,
    float* __restrict units) {
  auto row = [&](size_t i) { return keys + (r + std::min(i, m - 1)) * stride; };
  auto code = [&](size_t i) {
    return codes + 2 * (b + std::min(i, count - 1)) * stride;
  };
  const uint8_t *k0 = row(0), *k1 = row(1), *k2 = row(2), *k3 = row(3);
  const int8_t *c0 = code(0), *c1 = code(1), *c2 = code(2), *c3 = code(3);
  __m512i a00 = _mm512_setzero_si512(), a01 = a00, a02 = a00, a03 = a00;
  __m512i a10 = a00, a11 = a00, a12 = a00, a13 = a00;
  __m512i a20 = a00, a21 = a00, a22 = a00, a23 = a00;
  __m512i a30 = a00, a31 = a00, a32 = a00, a33 = a00;
  for (int j = 0; j < stride; j += 64) {
    const __m512i x0 = _mm512_loadu_si512(k0 + j);
    const __m512i x1 = _mm512_loadu_si512(k1 + j);
    const __m512i x2 = _mm512_loadu_si512(k2 + j);
    const __m512i x3 = _mm512_loadu_si512(k3 + j);
    Row4(a00, a01, a02, a03, x0, x1, x2, x3, _mm512_loadu_si512(c0 + j));
    Row4(a10, a11, a12, a13, x0, x1, x2, x3, _mm512_loadu_si512(c1 + j));
    Row4(a20, a21, a22, a23, x0, x1, x2, x3, _mm512_loadu_si512(c2 + j));
    Row4(a30, a31, a32, a33, x0, x1, x2, x3, _mm512_loadu_si512(c3 + j));
  }
  const __m128i sums[kGroup] = {
      Sum4(a00, a01, a02, a03), Sum4(a10, a11, a12, a13),
      Sum4(a20, a21, a22, a23), Sum4(a30, a31, a32, a33)};
  for (size_t i = 0; i < count; ++i) {
    StoreFirst(units + (b + i) * rows + r,
               Int8Units(sums[i], q[b + i].offset_d), m);
  }
}

}  // namespace

void DotInt8Batch(const uint8_t* keys, size_t rows, int stride,
                  const int8_t* codes, const Int8Query* q, size_t n,
                  float* units) {
  for (size_t r = 0; r < rows; r += kRows) {
    const size_t m = std::min(kRows, rows - r);
    PrefetchRowsAhead(keys, r, stride);
    for (size_t b = 0; b < n; b += kGroup) {
      Group(keys, r, m, rows, stride, codes, q, b, std::min(kGroup, n - b),
            units);
    }
  }
}

}  // namespace actioncache::cache
