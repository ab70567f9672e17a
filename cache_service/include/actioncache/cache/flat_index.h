// Exact cosine top-1 search over a dense slot array.
//
// Keys are L2-normalised when added, so cosine similarity is a dot product
// and a lookup is one pass over a contiguous C x d float32 matrix: the
// memory-bandwidth floor for exact search. Each slot also holds the
// entry's value (the cached chunk), so a hit copies from the same slot.
// Removal moves the last slot into the hole, keeping the matrix dense; an
// eviction costs one O(d + value) copy and never rebuilds anything.
//
// Where the CPU converts fp16 in hardware, a lookup first scores every key
// from an fp16 copy (half the bytes), then rescores in fp32 only the keys
// whose error bound leaves them a chance of being the best; the result is
// still the exact top-1 (proof in src/half_scan.h).
//
// Thread-safety: const methods may run concurrently with each other;
// mutators need exclusive access (the owning namespace's mutex).
#ifndef ACTIONCACHE_CACHE_FLAT_INDEX_H_
#define ACTIONCACHE_CACHE_FLAT_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache {

class FlatIndex {
 public:
  struct Match {
    EntryId id = 0;
    float similarity = -1.0f;
    size_t slot = 0;
  };

  // `dim` = d floats per key; `value_size` floats of payload per slot.
  FlatIndex(int dim, int64_t value_size);

  // REQUIRES: id not present; key has unit norm; value has value_size floats.
  void Add(EntryId id, const float* key, const float* value);
  // Returns false if id is not present.
  bool Remove(EntryId id);
  void Reserve(size_t slots);

  // Nearest entry to a unit-norm query, or nullopt when empty.
  std::optional<Match> TopOne(const float* query) const;
  // TopOne for n queries laid out contiguously (n x dim), with the same
  // answers; reads the key matrix once for all of them, not once per query.
  std::vector<std::optional<Match>> TopOneBatch(const float* queries,
                                                size_t n) const;

  bool Contains(EntryId id) const { return slot_of_.contains(id); }
  // REQUIRES: id present.
  const float* KeyOf(EntryId id) const;
  const float* ValueAt(size_t slot) const;
  EntryId IdAt(size_t slot) const { return ids_[slot]; }
  size_t size() const { return ids_.size(); }
  int dim() const { return dim_; }
  int64_t value_size() const { return value_size_; }

 private:
  std::optional<Match> TopOneExact(const float* query) const;
  std::optional<Match> TopOneHalf(const float* query) const;
  // The exact best among the keys that the fp16 scores approx[0..size())
  // for `query` leave a chance of being the top-1 (src/half_scan.h).
  Match RescoreCandidates(const float* approx, const float* query) const;
  void TopOneBatchExact(const float* queries, size_t n,
                        std::vector<std::optional<Match>>& out) const;
  void TopOneBatchHalf(const float* queries, size_t n,
                       std::vector<std::optional<Match>>& out) const;

  const int dim_;
  const int64_t value_size_;
  const bool use_half_;        // fp16 pre-scan available on this CPU
  const int half_stride_;      // fp16 row length, padded to 16
  std::vector<float> keys_;    // size() x dim_
  std::vector<uint16_t> keys_half_;  // size() x half_stride_, if use_half_
  std::vector<float> half_error_;    // per slot: ||key - fp16(key)||
  std::vector<float> values_;  // size() x value_size_
  std::vector<EntryId> ids_;   // slot -> id
  absl::flat_hash_map<EntryId, size_t> slot_of_;
};

// Scales v to unit L2 norm in place. Returns false (leaving v unchanged) if
// its norm is zero or not finite.
bool NormalizeL2(float* v, size_t n);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_FLAT_INDEX_H_
