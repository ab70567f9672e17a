// What a read replica of a namespace (a policy server's near cache) reads
// from the cache and reports back to it.
//
// The change stream: every change to what lookups can see (entries
// committed, evicted or purged, episodes opened or closed, the default
// T_hit and read-only setting) gets the next sequence number of its
// namespace. A replica starts from a snapshot (the state after sequence
// S), then applies the changes after S in order. Sequences count within
// one epoch: a cache that restarts, or a namespace dropped and created
// again, starts a new epoch, and a replica that presents an old epoch, or
// a sequence older than what the cache still keeps, gets a new snapshot.
//
// The report: lookups a replica answered itself, so that the cache can
// do what it does for its own lookups (the replacement policy's recency
// and frequency, hit and miss counters, the episodes' step and hit
// counts, which also keep open episodes from expiring).
#ifndef ACTIONCACHE_CACHE_REPLICA_H_
#define ACTIONCACHE_CACHE_REPLICA_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache {

// The longest a change stream stays silent while it follows: with nothing
// to send, the service sends an empty message this often.
inline constexpr absl::Duration kReplicaHeartbeat = absl::Seconds(1);

// Where a replica stands: the state after `sequence` of `epoch`.
struct ChangeCursor {
  uint64_t epoch = 0;  // 0: none yet (a snapshot follows)
  uint64_t sequence = 0;
};

struct ReplicaEntry {
  EntryId id = 0;
  std::vector<float> key;    // L2-normalised, key_dim floats
  std::vector<float> value;  // ValueSize() floats
};

struct OpenEpisodeRef {
  std::string episode_id;
  std::string robot_id;  // the owner
};

struct NamespaceChange {
  enum class Kind { kCommitted, kRemoved, kEpisodeOpened, kEpisodeClosed, kSettings };
  uint64_t sequence = 0;
  Kind kind = Kind::kCommitted;
  std::vector<ReplicaEntry> entries;  // kCommitted
  std::vector<EntryId> removed;       // kRemoved (evicted or purged)
  OpenEpisodeRef episode;             // kEpisodeOpened, kEpisodeClosed
  float default_t_hit = 0;            // kSettings
  bool read_only = false;             // kSettings
};

// One read of the stream: a snapshot (when the cursor could not be
// continued) and/or the changes after it, up to `cursor`.
struct ChangeBatch {
  ChangeCursor cursor;  // where the replica stands after applying this
  bool snapshot = false;
  // With `snapshot`: the whole visible state at the snapshot's sequence.
  std::vector<ReplicaEntry> entries;
  std::vector<OpenEpisodeRef> open_episodes;
  float default_t_hit = 0;
  bool read_only = false;
  std::vector<NamespaceChange> changes;  // in sequence order
};

// One lookup a replica answered.
struct ReportedLookup {
  bool hit = false;
  EntryId entry_id = 0;     // on a hit
  float similarity = 0;     // on a hit
  bool touch = true;        // false: read-only (no policy update)
  EpisodeStep step;         // empty episode_id: not tagged
};

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_REPLICA_H_
