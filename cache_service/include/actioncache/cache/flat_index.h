// Exact cosine top-1 search over a dense slot array.
//
// Keys are L2-normalised when added, so cosine similarity is a dot product
// and a lookup is one pass over a contiguous C x d float32 matrix: the
// memory-bandwidth floor for exact search. Each slot also holds the
// entry's value (the cached chunk), so a hit copies from the same slot.
// Removal moves the last slot into the hole, keeping the matrix dense; an
// eviction costs one O(d + value) copy and never rebuilds anything.
//
// A lookup first scores every key from a compact copy, then rescores in
// fp32 only the keys whose error bound leaves them a chance of being the
// best, so the result is still the exact fp32 top-1 (entry and similarity).
// The copy is int8 with a per-key scale where the CPU has AVX-512 VNNI
// (proof in src/int8_scan.h), else fp16 where it converts fp16 in hardware
// (src/half_scan.h), else none (plain fp32 scan).
//
// Memory per entry at d = 500: fp32 key 2,000 B + value 4 * value_size B
// + id and slot map (32 B), plus the pre-scan copy: int8 512 + 12 B, or
// fp16 1,024 + 4 B (BytesPerEntry()).
//
// Thread-safety: const methods may run concurrently with each other;
// mutators need exclusive access (the owning namespace's mutex).
#ifndef ACTIONCACHE_CACHE_FLAT_INDEX_H_
#define ACTIONCACHE_CACHE_FLAT_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <new>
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

  // Which approximate copy picks the keys to rescore in fp32.
  enum class PreScan { kAuto, kNone, kHalf, kInt8 };

  // `dim` = d floats per key; `value_size` floats of payload per slot.
  // `prescan` falls back to kHalf, then kNone, where the CPU lacks it;
  // kAuto picks the fastest the CPU has.
  FlatIndex(int dim, int64_t value_size, PreScan prescan = PreScan::kAuto);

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
  // The pre-scan in use (never kAuto).
  PreScan prescan() const { return prescan_; }
  // Bytes held per entry by the index (keys, copies, value, id, slot map).
  size_t BytesPerEntry() const;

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
  // The int8 pre-scan (src/int8_scan_index.cc).
  void AddInt8(const float* key);
  void MoveInt8(size_t from, size_t to);
  void PopInt8();
  // The int8 pre-scan for n queries (n x dim) into out[0..n).
  void TopOneInt8(const float* queries, size_t n,
                  std::vector<std::optional<Match>>& out) const;
  // The exact fp32 best among `rows`, ties to the lowest slot.
  Match RescoreRows(const std::vector<uint32_t>& rows,
                    const float* query) const;
  void PrefetchKey(size_t slot) const;  // the fp32 row, into the caches

  // Cache-line aligned storage: an int8 row is whole 64-byte lines, so no
  // load of the pre-scan straddles two lines.
  template <typename T>
  struct LineAllocator {
    using value_type = T;
    LineAllocator() = default;
    template <typename U>
    LineAllocator(const LineAllocator<U>&) {}  // NOLINT: rebind
    T* allocate(size_t n) {
      return static_cast<T*>(
          ::operator new(n * sizeof(T), std::align_val_t{64}));
    }
    void deallocate(T* p, size_t) {
      ::operator delete(p, std::align_val_t{64});
    }
    bool operator==(const LineAllocator&) const { return true; }
    bool operator!=(const LineAllocator&) const { return false; }
  };

  const int dim_;
  const int64_t value_size_;
  const PreScan prescan_;      // never kAuto
  const bool use_half_;        // prescan_ == kHalf
  const int half_stride_;      // fp16 row length, padded to 16
  const int int8_stride_;      // int8 row length, padded to 64
  std::vector<float> keys_;    // size() x dim_
  std::vector<uint16_t> keys_half_;  // size() x half_stride_, if use_half_
  std::vector<float> half_error_;    // per slot: ||key - fp16(key)||
  // size() x int8_stride_, if kInt8.
  std::vector<uint8_t, LineAllocator<uint8_t>> keys_int8_;
  std::vector<float> int8_scale_;    // per slot (src/int8_scan.h)
  std::vector<float> int8_error_;
  std::vector<float> int8_norm_;
  std::vector<float> values_;  // size() x value_size_
  std::vector<EntryId> ids_;   // slot -> id
  absl::flat_hash_map<EntryId, size_t> slot_of_;
};

// Scales v to unit L2 norm in place. Returns false (leaving v unchanged) if
// its norm is zero or not finite.
bool NormalizeL2(float* v, size_t n);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_FLAT_INDEX_H_
