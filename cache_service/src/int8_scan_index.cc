// FlatIndex's int8 pre-scan (flat_index.h; kernels and exactness proof in
// int8_scan.h): per-key int8 codes with a scale, an error bound per key,
// and an fp32 rescore of every key the bounds cannot rule out.
#include <algorithm>
#include <vector>

#include "actioncache/cache/flat_index.h"
#include "int8_scan.h"
#include "scan_kernels.h"

namespace actioncache::cache {

void FlatIndex::AddInt8(const float* key) {
  const size_t base = keys_int8_.size();
  keys_int8_.resize(base + int8_stride_);
  const Int8KeyInfo info =
      QuantizeKey(key, dim_, int8_stride_, &keys_int8_[base]);
  int8_scale_.push_back(info.scale);
  int8_error_.push_back(info.err);
  int8_norm_.push_back(info.norm);
}

void FlatIndex::MoveInt8(size_t from, size_t to) {
  std::copy_n(&keys_int8_[from * int8_stride_], int8_stride_,
              &keys_int8_[to * int8_stride_]);
  int8_scale_[to] = int8_scale_[from];
  int8_error_[to] = int8_error_[from];
  int8_norm_[to] = int8_norm_[from];
}

void FlatIndex::PopInt8() {
  keys_int8_.resize(keys_int8_.size() - int8_stride_);
  int8_scale_.pop_back();
  int8_error_.pop_back();
  int8_norm_.pop_back();
}

namespace {

// The proof's rounding slack assumes norms near 1 (the index's contract);
// anything else, non-finite included, takes the plain fp32 scan.
bool BoundHolds(const Int8Query& q) { return q.norm > 0 && q.norm <= 2.0f; }

}  // namespace

void FlatIndex::PrefetchKey(size_t slot) const {
  const char* p = reinterpret_cast<const char*>(&keys_[slot * dim_]);
  for (size_t b = 0; b < sizeof(float) * dim_; b += 64) {
    __builtin_prefetch(p + b);
  }
}

// Rows are scanned in chunks that keep the approximate scores in L1; each
// query keeps only the rows its bounds cannot yet rule out (int8_scan.h).
void FlatIndex::TopOneInt8(const float* queries, size_t n,
                           std::vector<std::optional<Match>>& out) const {
  constexpr size_t kChunk = 1024;
  const size_t rows = ids_.size();
  std::vector<int8_t> codes(2 * n * int8_stride_);
  std::vector<Int8Query> q(n);
  for (size_t i = 0; i < n; ++i) {
    q[i] = QuantizeQuery(queries + i * dim_, dim_, int8_stride_,
                         &codes[2 * i * int8_stride_]);
    if (!BoundHolds(q[i])) {
      if (n == 1) out[0] = TopOneExact(queries);
      if (n > 1) TopOneBatchExact(queries, n, out);
      return;
    }
  }
  const Int8Keys keys{keys_int8_.data(), int8_stride_, int8_scale_.data(),
                      int8_error_.data(), int8_norm_.data()};
  std::vector<float> units(n * kChunk), scratch(kChunk);
  std::vector<Int8Survivors> survivors(n);
  for (size_t r0 = 0; r0 < rows; r0 += kChunk) {
    const size_t m = std::min(kChunk, rows - r0);
    const uint8_t* block = keys_int8_.data() + r0 * int8_stride_;
    if (n == 1) {
      DotInt8(block, m, int8_stride_, codes.data(), q[0], units.data());
    } else {
      DotInt8Batch(block, m, int8_stride_, codes.data(), q.data(), n,
                   units.data());
    }
    for (size_t i = 0; i < n; ++i) {
      Int8Fold(&units[i * m], r0, m, keys, dim_, q[i], scratch.data(),
               &survivors[i]);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    Int8Refine(keys, dim_, &codes[2 * i * int8_stride_], q[i], &survivors[i]);
    out[i] = RescoreRows(survivors[i].rows, queries + i * dim_);
  }
}

FlatIndex::Match FlatIndex::RescoreRows(const std::vector<uint32_t>& rows,
                                        const float* query) const {
  // The fp32 rows are mostly out of cache: request the next few
  // candidates' rows while scoring this one, so their misses overlap.
  constexpr size_t kAhead = 4;
  const size_t n = rows.size();
  for (size_t i = 0; i < std::min(n, kAhead); ++i) PrefetchKey(rows[i]);
  Match best;
  best.similarity = -3.0f;
  for (size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) PrefetchKey(rows[i + kAhead]);
    const size_t r = rows[i];
    const float s = ScanDot(&keys_[r * dim_], query, dim_);
    // Ties go to the lowest slot, as in the fp32 scan, in any row order.
    if (s > best.similarity || (s == best.similarity && r < best.slot)) {
      best = Match{ids_[r], s, r};
    }
  }
  return best;
}

}  // namespace actioncache::cache
