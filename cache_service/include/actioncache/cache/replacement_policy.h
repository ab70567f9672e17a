// Replacement policies: which committed entry leaves when a namespace is
// full.
//
// A policy tracks entry ids only; the index owns keys and values. Every
// policy keeps the same per-entry metadata (PolicyRecord) so a checkpoint
// of any policy is the same list of records, and restoring it rebuilds the
// exact eviction order. Time is a logical tick that advances on every
// Insert and Touch, so ordering never depends on the wall clock.
//
//   policy   victim
//   LRU      smallest last_access
//   LFU      smallest (frequency, last_access)
//   FIFO     smallest insertion
//   Random   uniform among tracked ids (seeded)
//
// Every policy records a hit (Touch) the same way, ++frequency and
// last_access = tick, so checkpoints mean the same thing everywhere; FIFO
// and Random simply do not rank by those fields.
//
// Costs: LRU, LFU and FIFO are O(log C) per operation (one ordered set);
// Random is O(1) (a dense id array with swap-remove).
//
// Thread-safety: not thread-safe; the owner serialises calls.
#ifndef ACTIONCACHE_CACHE_REPLACEMENT_POLICY_H_
#define ACTIONCACHE_CACHE_REPLACEMENT_POLICY_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "actioncache/cache/types.h"

namespace actioncache::cache {

// What a policy knows of one entry; what checkpoints save.
struct PolicyRecord {
  EntryId id = 0;
  uint64_t frequency = 0;    // accesses: 1 at insertion, +1 per hit
  uint64_t last_access = 0;  // tick of the insertion or the latest hit
  uint64_t insertion = 0;    // tick of the insertion
  bool operator==(const PolicyRecord& o) const {
    return id == o.id && frequency == o.frequency &&
           last_access == o.last_access && insertion == o.insertion;
  }
};

class ReplacementPolicy {
 public:
  virtual ~ReplacementPolicy() = default;

  virtual PolicyKind kind() const = 0;

  // Starts tracking a new entry. REQUIRES: id is not tracked.
  virtual void Insert(EntryId id) = 0;
  // Records a lookup hit. Ignored for ids that are not tracked (an entry
  // evicted while the lookup ran).
  virtual void Touch(EntryId id) = 0;
  // Stops tracking id; no-op if it is not tracked.
  virtual void Erase(EntryId id) = 0;
  // Removes and returns the entry that should leave next; nullopt if none.
  virtual std::optional<PolicyRecord> Evict() = 0;
  // Tracks an entry with saved metadata (checkpoint restore, or undoing an
  // Evict whose transaction failed). REQUIRES: record.id is not tracked.
  virtual void Restore(const PolicyRecord& record) = 0;

  // Metadata of every tracked entry, in no particular order.
  virtual std::vector<PolicyRecord> Snapshot() const = 0;
  virtual bool Contains(EntryId id) const = 0;
  virtual size_t size() const = 0;
};

// `seed` drives the Random policy's SplitMix64 generator; others ignore it.
std::unique_ptr<ReplacementPolicy> NewReplacementPolicy(PolicyKind kind,
                                                        uint64_t seed);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_REPLACEMENT_POLICY_H_
