// Offline replay of a recorded cache query trace against a cache of
// capacity C with a given replacement policy and T_hit, for comparing
// policies on the same traffic (the paper's capacity-100 study).
//
// A trace is the sequence the cache saw: lookups (query keys) and commits
// (the keys an episode added). The replayer keeps an exact cosine top-1
// index like the cache service: a lookup hits if its nearest entry is at
// least T_hit similar, and a hit counts as a use for the policy; commits
// insert, then evict down to C.
//
// Belady is offered as a reference, not an optimum: with similarity hits,
// which entry a future lookup would hit depends on what else is cached.
// Here an entry's next use is the first later lookup within T_hit of it
// whatever else is cached, and the entry whose next use is farthest leaves
// first (MIN on that approximation).
//
// Thread-safety: pure functions.
#ifndef ACTIONCACHE_EVAL_TRACE_REPLAY_H_
#define ACTIONCACHE_EVAL_TRACE_REPLAY_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "actioncache/cache/types.h"

namespace actioncache::eval {

struct TraceEvent {
  enum Kind { kLookup, kCommit };
  Kind kind = kLookup;
  // kLookup: one query key; kCommit: the committed keys, d floats each.
  std::vector<std::vector<float>> keys;
};

struct ReplayOptions {
  int64_t capacity = 100;
  float t_hit = 0.85f;
  // nullopt: Belady (approximate MIN, see above).
  std::optional<cache::PolicyKind> policy = cache::PolicyKind::kLru;
  uint64_t seed = 0;  // Random's generator
  // A near cache's batched hit reports: a hit reaches the replacement
  // policy only this many trace events later (0: at once, as when the
  // cache service answers every lookup itself).
  int64_t touch_delay = 0;
};

struct ReplayResult {
  int64_t lookups = 0, hits = 0, inserts = 0, evictions = 0;
  double hit_similarity_sum = 0;
  std::vector<cache::EntryId> victims;  // in eviction order
  std::vector<cache::EntryId> final_entries;  // left at the end, sorted
  double hit_rate() const { return lookups ? double(hits) / lookups : 0; }
  double mean_hit_similarity() const {
    return hits ? hit_similarity_sum / hits : 0;
  }
};

ReplayResult Replay(const std::vector<TraceEvent>& trace, int key_dim,
                    const ReplayOptions& options);

// How two replays of one trace agree: the share of evictions that chose
// the same entry at the same position, and the share of the entries left
// at the end that both kept.
struct ReplayAgreement {
  double same_victims = 0;
  double same_final_entries = 0;
};
ReplayAgreement Compare(const ReplayResult& a, const ReplayResult& b);

}  // namespace actioncache::eval

#endif  // ACTIONCACHE_EVAL_TRACE_REPLAY_H_
