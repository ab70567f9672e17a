#include "actioncache/engine/key_projection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::engine {
namespace {

// One row of R as the header specifies: +1 columns, then -1 columns,
// each sorted. `seen` is a D-bit scratch bitmap, all zero on entry and on
// return.
void GenerateRow(const ProjectionParams& p, int64_t per_sign, int row,
                 std::vector<uint64_t>& seen, std::vector<int32_t>& plus,
                 std::vector<int32_t>& minus) {
  SplitMix64 rng(SplitMix64::Mix(p.seed ^ SplitMix64::Mix(row + 1)));
  const int64_t m = 2 * per_sign;
  std::vector<int32_t> cols;
  cols.reserve(m);
  for (int64_t j = p.source_dim - m; j < p.source_dim; ++j) {
    int64_t t = static_cast<int64_t>(rng.Uniform(j + 1));
    if (seen[t >> 6] >> (t & 63) & 1) t = j;
    seen[t >> 6] |= uint64_t{1} << (t & 63);
    cols.push_back(static_cast<int32_t>(t));
  }
  std::sort(cols.begin(), cols.end());
  for (int64_t i = m - 1; i >= 1; --i) {
    std::swap(cols[i], cols[rng.Uniform(i + 1)]);
  }
  for (int32_t c : cols) seen[c >> 6] &= ~(uint64_t{1} << (c & 63));
  plus.assign(cols.begin(), cols.begin() + per_sign);
  minus.assign(cols.begin() + per_sign, cols.end());
  std::sort(plus.begin(), plus.end());
  std::sort(minus.begin(), minus.end());
}

// Rows of R bucketed by block: segment s = block * d + row holds
// off[start[s] .. start[s + 1]), first plus_n[s] +1 offsets, then the -1
// offsets, each increasing.
struct Buckets {
  std::vector<uint32_t> start, plus_n;
  std::vector<uint16_t> off;
};

Buckets BucketByBlock(const std::vector<std::vector<int32_t>>& plus,
                      const std::vector<std::vector<int32_t>>& minus,
                      int64_t blocks, int block_bits) {
  const int d = static_cast<int>(plus.size());
  const size_t segments = static_cast<size_t>(blocks) * d;
  Buckets out;
  out.plus_n.assign(segments, 0);
  std::vector<uint32_t> total(segments, 0);
  for (int r = 0; r < d; ++r) {
    for (int32_t c : plus[r]) ++out.plus_n[(c >> block_bits) * d + r];
    for (int32_t c : plus[r]) ++total[(c >> block_bits) * d + r];
    for (int32_t c : minus[r]) ++total[(c >> block_bits) * d + r];
  }
  out.start.assign(segments + 1, 0);
  for (size_t s = 0; s < segments; ++s) {
    out.start[s + 1] = out.start[s] + total[s];
  }
  out.off.resize(out.start.back());
  std::vector<uint32_t> fill(out.start.begin(), out.start.end() - 1);
  auto place = [&](int r, const std::vector<int32_t>& cols) {
    for (int32_t c : cols) {
      out.off[fill[(c >> block_bits) * d + r]++] =
          static_cast<uint16_t>(c & ((1 << block_bits) - 1));
    }
  };
  for (int r = 0; r < d; ++r) place(r, plus[r]);
  for (int r = 0; r < d; ++r) place(r, minus[r]);
  return out;
}

// Splits [0, d) into `parts` contiguous ranges of whole 64-byte lines of
// key (16 rows), so threads never write the same line; returns the start
// of range `i`.
int RowSplit(int d, int parts, int i) {
  if (i >= parts) return d;
  return std::min(d, static_cast<int>(int64_t{d} * i / parts + 15) & ~15);
}

// Appends one segment as the header lays it out: m = `groups` groups of 4
// +1 and 4 -1 offsets, then 3 +1 and 3 -1 tail offsets, `pad` where none.
void AppendSegment(const uint16_t* plus, uint32_t np, const uint16_t* minus,
                   uint32_t nm, uint32_t groups, uint16_t pad,
                   std::vector<uint16_t>& slots) {
  const uint32_t mp = np & ~uint32_t{3}, mm = nm & ~uint32_t{3};
  for (uint32_t i = 0; i < 4 * groups; i += 4) {
    for (uint32_t j = i; j < i + 4; ++j) slots.push_back(j < mp ? plus[j] : pad);
    for (uint32_t j = i; j < i + 4; ++j) slots.push_back(j < mm ? minus[j] : pad);
  }
  for (uint32_t j = mp; j < mp + 3; ++j) slots.push_back(j < np ? plus[j] : pad);
  for (uint32_t j = mm; j < mm + 3; ++j) slots.push_back(j < nm ? minus[j] : pad);
}

// Lays out block b's segments of rows [first, last) of d, in increasing
// group count m: segment[i] = row | m << 16 for i in [first, last).
void AppendChunk(const Buckets& in, int d, int64_t b, int first, int last,
                 uint16_t pad, uint32_t* segment,
                 std::vector<uint16_t>& slots) {
  auto plus_n = [&](int r) { return in.plus_n[b * d + r]; };
  auto minus_n = [&](int r) {
    return in.start[b * d + r + 1] - in.start[b * d + r] - plus_n(r);
  };
  auto groups = [&](int r) { return std::max(plus_n(r), minus_n(r)) / 4; };
  std::vector<int> rows(last - first);
  std::iota(rows.begin(), rows.end(), first);
  std::stable_sort(rows.begin(), rows.end(),
                   [&](int x, int y) { return groups(x) < groups(y); });
  for (int i = first; i < last; ++i) {
    const int r = rows[i - first];
    const uint16_t* off = &in.off[in.start[b * d + r]];
    segment[i] = static_cast<uint32_t>(r) | groups(r) << 16;
    AppendSegment(off, plus_n(r), off + plus_n(r), minus_n(r), groups(r), pad,
                  slots);
  }
}

}  // namespace

absl::StatusOr<std::unique_ptr<KeyProjection>> KeyProjection::Create(
    const ProjectionParams& p) {
  if (p.source_dim < 2 || p.source_dim > std::numeric_limits<int32_t>::max()) {
    return absl::InvalidArgumentError("source dim D must be in 2..2^31-1");
  }
  if (p.key_dim < 1 || p.key_dim > 65536) {
    return absl::InvalidArgumentError("key dim d must be in 1..65536");
  }
  if (!(p.density > 0 && p.density <= 1)) {
    return absl::InvalidArgumentError("density p must be in (0, 1]");
  }
  const int64_t per_sign =
      static_cast<int64_t>(std::floor(p.density * p.source_dim / 2));
  if (per_sign < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "floor(p * D / 2) = 0 for p = ", p.density, ", D = ", p.source_dim));
  }
  if (2 * per_sign * p.key_dim > std::numeric_limits<uint32_t>::max()) {
    return absl::InvalidArgumentError("projection has more than 2^32 entries");
  }
  if (p.threads < 1 || p.threads > 256) {
    return absl::InvalidArgumentError("projection threads must be in 1..256");
  }
  std::unique_ptr<KeyProjection> r(new KeyProjection(p, per_sign));
  RETURN_IF_ERROR(r->Build());
  if (r->threads_used() > 1) {
    r->pool_ = std::make_unique<ThreadPool>(r->threads_used() - 1);
  }
  return r;
}

KeyProjection::KeyProjection(const ProjectionParams& params, int64_t per_sign)
    : params_(params),
      per_sign_(per_sign),
      blocks_((params.source_dim + kBlock - 1) / kBlock) {}

absl::Status KeyProjection::Build() {
  const int d = params_.key_dim;
  Buckets buckets;
  {
    std::vector<std::vector<int32_t>> plus(d), minus(d);
    std::vector<uint64_t> seen((params_.source_dim + 63) / 64, 0);
    for (int r = 0; r < d; ++r) {
      GenerateRow(params_, per_sign_, r, seen, plus[r], minus[r]);
    }
    buckets = BucketByBlock(plus, minus, blocks_, kBlockBits);
  }
  const int parts = threads_used();
  for (int t = 0; t <= parts; ++t) range_begin_.push_back(RowSplit(d, parts, t));
  segment_.resize(static_cast<size_t>(blocks_) * d);
  for (int64_t b = 0; b < blocks_; ++b) {
    for (int t = 0; t < parts; ++t) {
      chunk_start_.push_back(static_cast<uint32_t>(slots_.size()));
      AppendChunk(buckets, d, b, range_begin_[t], range_begin_[t + 1], kPad,
                  &segment_[b * d], slots_);
    }
  }
  if (slots_.size() > std::numeric_limits<uint32_t>::max()) {
    return absl::InternalError("projection layout exceeds 2^32 slots");
  }
  return absl::OkStatus();
}

size_t KeyProjection::memory_bytes() const {
  return segment_.size() * sizeof(uint32_t) +
         chunk_start_.size() * sizeof(uint32_t) +
         slots_.size() * sizeof(uint16_t);
}

void KeyProjection::RowColumns(int r, std::vector<int32_t>* plus,
                               std::vector<int32_t>* minus) const {
  plus->clear();
  minus->clear();
  const int d = params_.key_dim;
  const int t = static_cast<int>(
      std::upper_bound(range_begin_.begin(), range_begin_.end(), r) -
      range_begin_.begin() - 1);
  std::vector<int32_t> tail_plus, tail_minus;
  for (int64_t b = 0; b < blocks_; ++b) {
    const uint16_t* slot = &slots_[chunk_start_[b * ranges() + t]];
    int i = range_begin_[t];
    for (; static_cast<int>(segment_[b * d + i] & 0xffff) != r; ++i) {
      slot += 8 * (segment_[b * d + i] >> 16) + 6;
    }
    const uint32_t groups = segment_[b * d + i] >> 16;
    auto take = [&](const uint16_t* from, int n, std::vector<int32_t>* to) {
      for (int j = 0; j < n; ++j) {
        if (from[j] != kPad) to->push_back(static_cast<int32_t>(b * kBlock + from[j]));
      }
    };
    for (uint32_t g = 0; g < groups; ++g, slot += 8) {
      take(slot, 4, plus);
      take(slot + 4, 4, minus);
    }
    take(slot, 3, plus);
    take(slot + 3, 3, minus);
  }
}

}  // namespace actioncache::engine
