// Sparse ternary random projection of the model's key source: k = R h
// (Li, Hastie, Church 2006), the ActionCache key.
//
// R is d x D with entries in {-1, 0, +1}. Every row has exactly
// k = floor(p * D / 2) entries +1 and k entries -1, at distinct columns
// chosen uniformly at random. R is a pure function of (seed, D, d, p),
// bit-identical on every machine and build, specified as follows:
//
//   for row r in [0, d):
//     rng = SplitMix64(Mix(seed ^ Mix(r + 1)))        (Mix: SplitMix64's
//                                                      output function)
//     S   = Floyd's sample of 2k distinct columns of [0, D):
//             for j in [D - 2k, D): t = rng.Uniform(j + 1);
//                                   insert (t in S ? j : t)
//     c   = S in increasing order, then shuffled by Fisher-Yates:
//             for i from 2k - 1 down to 1: swap(c[i], c[rng.Uniform(i + 1)])
//     row r has +1 at c[0..k) and -1 at c[k..2k)
//
// Uniform is SplitMix64::Uniform (Lemire's multiply-shift with rejection).
// Golden vectors in key_projection_test pin this.
//
// Storage is compact and the product never forms R: columns are grouped
// in blocks of 16,384 (64 KB of h, resident in L2 while it is used). For
// each block and row (a segment) the in-block offsets of the +1 and -1
// entries are stored as uint16, about 2.2 bytes per non-zero with the
// padding below. Project() walks the blocks in order, so h is read once
// (per thread) and the offsets stream sequentially; the cost is
// proportional to nnz = 2kd.
//
// Summation order (part of the contract: keys are compared bit for bit
// across replicas): for each block in increasing order, for each row,
//   key[r] += G(+1 offsets of the block) - G(-1 offsets of the block),
// where G sums h at the offsets, in increasing column order, into four
// accumulators (entry i into accumulator i % 4 while 4 entries remain,
// the rest into the first one) and returns (a0 + a1) + (a2 + a3).
//
// The loop that computes this has no data-dependent branch but its trip
// count: a segment is stored as m groups of (4 offsets of +1 entries, 4
// of -1 entries), m = max(+1 entries / 4, -1 entries / 4) rounded down,
// then 3 + 3 tail offsets; slots without an entry hold kBlock and read a
// +0.0 placed after a copy of the block of h (adding +0.0 changes no
// bits: an accumulator that starts at +0.0 is never -0.0). Within a
// block, rows are visited in increasing m, so the trip count repeats.
// Rows are independent, so ProjectionParams::threads splits them into one
// contiguous range per thread; the caller and the workers claim ranges in
// turn (the caller runs any range no worker has started), and the output
// is the same for every thread count.
//
// Thread-safety: immutable after Create; Project and ProjectBatch may run
// concurrently from any number of threads (the worker pool, if any, is
// internally synchronized).
#ifndef ACTIONCACHE_ENGINE_KEY_PROJECTION_H_
#define ACTIONCACHE_ENGINE_KEY_PROJECTION_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/common/thread_pool.h"

namespace actioncache::engine {

struct ProjectionParams {
  int64_t source_dim = 0;  // D, floats in the key source
  int key_dim = 500;       // d
  double density = 0.01;   // p
  uint64_t seed = 0;
  // Threads a Project call uses (the caller's plus threads - 1 workers
  // owned by the KeyProjection). Only projections with at least
  // KeyProjection::kParallelNnz non-zeros use them; smaller ones always
  // run on the caller's thread. Not part of R or of the key space.
  int threads = 1;
};

// R and its product. Thread-safety: immutable after Create; Project and
// ProjectBatch may run concurrently (the worker pool is synchronized).
class KeyProjection {
 public:
  // Smaller projections (under about 0.3 ms on one core) run on the
  // caller's thread only: a worker's wake-up would be a large share.
  static constexpr int64_t kParallelNnz = int64_t{1} << 20;

  // INVALID_ARGUMENT unless D >= 2, 1 <= d <= 65536, p in (0, 1],
  // floor(p * D / 2) >= 1 and 1 <= threads <= 256; INTERNAL if the
  // layout would exceed 2^32 slots.
  static absl::StatusOr<std::unique_ptr<KeyProjection>> Create(
      const ProjectionParams& params);

  const ProjectionParams& params() const { return params_; }
  // k: +1 entries (and -1 entries) per row.
  int64_t entries_per_sign() const { return per_sign_; }
  int64_t nnz() const { return 2 * per_sign_ * params_.key_dim; }
  size_t memory_bytes() const;
  // Threads one Project call uses: params().threads, at most one per 16
  // rows, and 1 below kParallelNnz.
  int threads_used() const;

  // key[0..d) = R h, with h of D floats.
  void Project(const float* h, float* key) const;
  // `batch` rows of h (batch x D) into keys (batch x d).
  void ProjectBatch(const float* h, int batch, float* keys) const;

  // Row r's columns with +1 and with -1, each in increasing order, as the
  // specification above defines them (for tests and for device backends
  // that build their own layout).
  void RowColumns(int r, std::vector<int32_t>* plus,
                  std::vector<int32_t>* minus) const;

 private:
  static constexpr int kBlockBits = 14;
  static constexpr int64_t kBlock = int64_t{1} << kBlockBits;
  // Offset of a slot without an entry: the +0.0 after the block's copy.
  static constexpr uint16_t kPad = kBlock;

  KeyProjection(const ProjectionParams& params, int64_t per_sign);
  // Lays R out for threads_used() row ranges; INTERNAL past 2^32 slots.
  absl::Status Build();
  int ranges() const { return static_cast<int>(range_begin_.size()) - 1; }
  // key[r] for the rows of range t, every block in order.
  void ProjectRange(const float* h, int t, float* key) const;

  const ProjectionParams params_;
  const int64_t per_sign_;
  const int64_t blocks_;
  // Range t holds rows [range_begin_[t], range_begin_[t + 1]).
  std::vector<int> range_begin_;
  // Segment (block b, i-th row visited) is segment_[b * d + i] =
  // row | m << 16; range t visits i in [range_begin_[t],
  // range_begin_[t + 1]). Slots of chunk (block b, range t) start at
  // slots_[chunk_start_[b * ranges() + t]]; a segment has 8 m + 6 slots.
  std::vector<uint32_t> segment_;
  std::vector<uint32_t> chunk_start_;
  std::vector<uint16_t> slots_;
  // threads_used() - 1 workers, null when Project runs on the caller only.
  std::unique_ptr<ThreadPool> pool_;
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_KEY_PROJECTION_H_
