#include "actioncache/engine/key_projection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"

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

// Sum of h at the given in-block offsets, four independent accumulators.
// (AVX-512 gathers measured 25% slower than this on the reference CPU.)
inline float Gather(const float* h, const uint16_t* off, uint32_t n) {
  float a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  uint32_t i = 0;
  for (; i + 4 <= n; i += 4) {
    a0 += h[off[i]];
    a1 += h[off[i + 1]];
    a2 += h[off[i + 2]];
    a3 += h[off[i + 3]];
  }
  for (; i < n; ++i) a0 += h[off[i]];
  return (a0 + a1) + (a2 + a3);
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
  std::unique_ptr<KeyProjection> r(new KeyProjection(p, per_sign));
  r->Build();
  return r;
}

KeyProjection::KeyProjection(const ProjectionParams& params, int64_t per_sign)
    : params_(params),
      per_sign_(per_sign),
      blocks_((params.source_dim + kBlock - 1) / kBlock) {}

void KeyProjection::Build() {
  const int d = params_.key_dim;
  const size_t segments = static_cast<size_t>(blocks_) * d;
  std::vector<std::vector<int32_t>> plus(d), minus(d);
  std::vector<uint64_t> seen((params_.source_dim + 63) / 64, 0);
  for (int r = 0; r < d; ++r) {
    GenerateRow(params_, per_sign_, r, seen, plus[r], minus[r]);
  }
  // Count entries per (block, row) segment, then place them.
  std::vector<uint32_t> plus_n(segments, 0), total(segments, 0);
  for (int r = 0; r < d; ++r) {
    for (int32_t c : plus[r]) ++plus_n[(c >> kBlockBits) * d + r];
    for (int32_t c : plus[r]) ++total[(c >> kBlockBits) * d + r];
    for (int32_t c : minus[r]) ++total[(c >> kBlockBits) * d + r];
  }
  start_.assign(segments + 1, 0);
  for (size_t s = 0; s < segments; ++s) start_[s + 1] = start_[s] + total[s];
  plus_count_.assign(plus_n.begin(), plus_n.end());
  offsets_.resize(start_.back());
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  auto place = [&](int r, const std::vector<int32_t>& cols) {
    for (int32_t c : cols) {
      offsets_[fill[(c >> kBlockBits) * d + r]++] =
          static_cast<uint16_t>(c & (kBlock - 1));
    }
  };
  for (int r = 0; r < d; ++r) place(r, plus[r]);
  for (int r = 0; r < d; ++r) place(r, minus[r]);
}

size_t KeyProjection::memory_bytes() const {
  return start_.size() * sizeof(uint32_t) +
         plus_count_.size() * sizeof(uint16_t) +
         offsets_.size() * sizeof(uint16_t);
}

void KeyProjection::Project(const float* h, float* key) const {
  const int d = params_.key_dim;
  std::fill(key, key + d, 0.0f);
  for (int64_t b = 0; b < blocks_; ++b) {
    const float* hb = h + b * kBlock;
    const uint32_t* start = &start_[b * d];
    const uint16_t* plus_n = &plus_count_[b * d];
    for (int r = 0; r < d; ++r) {
      const uint16_t* off = &offsets_[start[r]];
      const uint32_t n = start[r + 1] - start[r];
      key[r] += Gather(hb, off, plus_n[r]) -
                Gather(hb, off + plus_n[r], n - plus_n[r]);
    }
  }
}

void KeyProjection::ProjectBatch(const float* h, int batch,
                                 float* keys) const {
  for (int i = 0; i < batch; ++i) {
    Project(h + static_cast<int64_t>(i) * params_.source_dim,
            keys + static_cast<int64_t>(i) * params_.key_dim);
  }
}

void KeyProjection::RowColumns(int r, std::vector<int32_t>* plus,
                               std::vector<int32_t>* minus) const {
  plus->clear();
  minus->clear();
  const int d = params_.key_dim;
  for (int64_t b = 0; b < blocks_; ++b) {
    const size_t s = b * d + r;
    for (uint32_t i = start_[s]; i < start_[s + 1]; ++i) {
      const int32_t col = static_cast<int32_t>(b * kBlock + offsets_[i]);
      (i - start_[s] < plus_count_[s] ? plus : minus)->push_back(col);
    }
  }
}

}  // namespace actioncache::engine
