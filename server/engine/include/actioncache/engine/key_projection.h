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
// in blocks of 16,384 (64 KB of h, resident in L2 while it is used), and
// for each block and row the in-block offsets of the +1 and -1 entries
// are stored as uint16, 2 bytes per non-zero. Project() walks the blocks
// in order, so h is read once and the offsets stream sequentially; the
// cost is proportional to nnz = 2kd.
//
// Thread-safety: immutable after Create; Project may run concurrently.
#ifndef ACTIONCACHE_ENGINE_KEY_PROJECTION_H_
#define ACTIONCACHE_ENGINE_KEY_PROJECTION_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"

namespace actioncache::engine {

struct ProjectionParams {
  int64_t source_dim = 0;  // D, floats in the key source
  int key_dim = 500;       // d
  double density = 0.01;   // p
  uint64_t seed = 0;
};

class KeyProjection {
 public:
  // INVALID_ARGUMENT unless D >= 2, 1 <= d <= 65536, p in (0, 1] and
  // floor(p * D / 2) >= 1.
  static absl::StatusOr<std::unique_ptr<KeyProjection>> Create(
      const ProjectionParams& params);

  const ProjectionParams& params() const { return params_; }
  // k: +1 entries (and -1 entries) per row.
  int64_t entries_per_sign() const { return per_sign_; }
  int64_t nnz() const { return 2 * per_sign_ * params_.key_dim; }
  size_t memory_bytes() const;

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

  KeyProjection(const ProjectionParams& params, int64_t per_sign);
  void Build();

  const ProjectionParams params_;
  const int64_t per_sign_;
  const int64_t blocks_;
  // Segment s = block * d + row holds offsets_[start_[s] .. start_[s+1]):
  // first plus_count_[s] offsets of +1 entries, then those of -1 entries.
  std::vector<uint32_t> start_;
  std::vector<uint16_t> plus_count_;
  std::vector<uint16_t> offsets_;
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_KEY_PROJECTION_H_
