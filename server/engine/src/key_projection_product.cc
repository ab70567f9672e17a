// KeyProjection::Project: the product k = R h over the layout that
// key_projection.cc builds (see the header for the layout and the order).
#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>

#include "absl/synchronization/blocking_counter.h"
#include "actioncache/engine/key_projection.h"

namespace actioncache::engine {
namespace {

// G(+1 offsets) - G(-1 offsets) of one segment of m = `groups` groups,
// G as the header specifies. Padded slots read the +0.0 at hb[kBlock]. Eight
// independent add chains, no data-dependent branch but the trip count.
// AVX-512 gathers measured slower than these scalar loads.
inline float SegmentDifference(const float* hb, const uint16_t* s,
                               uint32_t groups) {
  float a0 = 0, a1 = 0, a2 = 0, a3 = 0, b0 = 0, b1 = 0, b2 = 0, b3 = 0;
  for (uint32_t g = 0; g < groups; ++g, s += 8) {
    a0 += hb[s[0]];
    b0 += hb[s[4]];
    a1 += hb[s[1]];
    b1 += hb[s[5]];
    a2 += hb[s[2]];
    b2 += hb[s[6]];
    a3 += hb[s[3]];
    b3 += hb[s[7]];
  }
  a0 += hb[s[0]];
  b0 += hb[s[3]];
  a0 += hb[s[1]];
  b0 += hb[s[4]];
  a0 += hb[s[2]];
  b0 += hb[s[5]];
  return ((a0 + a1) + (a2 + a3)) - ((b0 + b1) + (b2 + b3));
}

// One Project call's row ranges, claimed in turn by the caller and the
// workers: a range nobody has started when the caller is free is run by
// the caller, so a worker whose core is busy delays the call by at most
// the range it has already started. Shared with the queued closures,
// which may run after the call has returned (and then claim nothing).
struct RangeClaims {
  explicit RangeClaims(int parts) : parts(parts), left(parts) {}
  const int parts;
  std::atomic<int> next{0};
  absl::BlockingCounter left;
};

}  // namespace

int KeyProjection::threads_used() const {
  const int row_ranges = (params_.key_dim + 15) / 16;  // see RowSplit
  return nnz() >= kParallelNnz ? std::min(params_.threads, row_ranges) : 1;
}

void KeyProjection::ProjectRange(const float* h, int t, float* key) const {
  const int d = params_.key_dim;
  const int first = range_begin_[t], last = range_begin_[t + 1];
  std::fill(key + first, key + last, 0.0f);
  // The block of h, then +0.0 at [kBlock] for the padded slots.
  std::unique_ptr<float[]> hb(new float[kBlock + 1]);
  hb[kBlock] = 0.0f;
  for (int64_t b = 0; b < blocks_; ++b) {
    const int64_t n = std::min(kBlock, params_.source_dim - b * kBlock);
    std::memcpy(hb.get(), h + b * kBlock, n * sizeof(float));
    const uint16_t* slot = &slots_[chunk_start_[b * ranges() + t]];
    const uint32_t* segment = &segment_[b * d];
    for (int i = first; i < last; ++i) {
      const uint32_t groups = segment[i] >> 16;
      key[segment[i] & 0xffff] += SegmentDifference(hb.get(), slot, groups);
      slot += 8 * groups + 6;
    }
  }
}

void KeyProjection::Project(const float* h, float* key) const {
  const int parts = ranges();
  if (parts == 1 || pool_ == nullptr) {
    for (int t = 0; t < parts; ++t) ProjectRange(h, t, key);
    return;
  }
  auto claims = std::make_shared<RangeClaims>(parts);
  auto run = [this, h, key, claims] {
    for (int t; (t = claims->next.fetch_add(1)) < claims->parts;) {
      ProjectRange(h, t, key);
      claims->left.DecrementCount();
    }
  };
  for (int i = 1; i < parts; ++i) pool_->Schedule(run);
  run();
  claims->left.Wait();
}

void KeyProjection::ProjectBatch(const float* h, int batch,
                                 float* keys) const {
  for (int i = 0; i < batch; ++i) {
    Project(h + static_cast<int64_t>(i) * params_.source_dim,
            keys + static_cast<int64_t>(i) * params_.key_dim);
  }
}

}  // namespace actioncache::engine
