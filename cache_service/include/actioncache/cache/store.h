// Durable storage of committed entries, episode outcomes, namespace
// configs and policy checkpoints.
//
// The store is what makes an acknowledged Commit survive kill -9: every
// mutating call returns only after its transaction is on stable storage,
// and each call is one transaction, so an episode is present whole or not
// at all. Pending (staged) entries are never stored.
//
// Thread-safety: implementations are safe to call from any thread; calls
// are serialised internally.
#ifndef ACTIONCACHE_CACHE_STORE_H_
#define ACTIONCACHE_CACHE_STORE_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/cache/types.h"

namespace actioncache::cache {

// One committed entry as stored, with its provenance (what ForEachEntry
// returns leaves the provenance strings empty: recovery needs none).
struct StoredEntry {
  EntryId id = 0;
  std::string episode_id;
  int64_t step = 0;
  std::vector<float> key;    // L2-normalised, key_dim floats
  std::vector<float> value;  // ValueSize() floats
  std::string robot_id;
  std::string task;
  std::string key_space_fingerprint;
  absl::Time committed_at;
};

// The outcome of an episode, kept so repeated Commit / Abort calls get the
// first answer, and Commit after Abort is refused, even after a restart.
struct EpisodeRecord {
  std::string episode_id;
  EpisodeState state = EpisodeState::kCommitted;  // never kPending
  std::string request_id;
  std::vector<EntryId> entry_ids;  // committed ids, in step order
  int64_t evicted = 0;             // evictions the commit caused
  int64_t discarded = 0;           // entries an abort or expiry dropped
  absl::Time decided_at;
  // The owner and counts: added to the robot's durable counters by the
  // transaction that records the outcome. Not kept with the outcome, so
  // an outcome recovered after a restart has them empty.
  std::string robot_id;
  std::string task;
  EpisodeCounts counts;
};

// Counters that survive restarts, updated in the same transaction as the
// change they count.
struct DurableCounters {
  int64_t commits = 0;
  int64_t aborts = 0;
  int64_t expired = 0;
  int64_t evictions = 0;
  int64_t committed_entries_total = 0;
  int64_t purged = 0;
  EntryId next_entry_id = 1;  // ids are never reused
};

struct StoredNamespace {
  NamespaceInfo info;
  DurableCounters counters;
};

class Store {
 public:
  virtual ~Store() = default;

  // ALREADY_EXISTS if the name is taken.
  virtual absl::Status CreateNamespace(const NamespaceInfo& info) = 0;
  // Replaces the stored config of an existing namespace (NOT_FOUND if none).
  virtual absl::Status UpdateNamespace(const NamespaceInfo& info) = 0;
  // Deletes the namespace with all its entries, outcomes and checkpoint.
  virtual absl::Status DropNamespace(const std::string& name) = 0;
  virtual absl::StatusOr<std::vector<StoredNamespace>> LoadNamespaces() = 0;

  // One atomic, durable transaction: insert `added`, delete `evicted`,
  // record `outcome` (state kCommitted), add one commit, the added count
  // and the evictions to the counters, and set next_entry_id past the
  // largest added id.
  virtual absl::Status ApplyCommit(const std::string& ns,
                                   const EpisodeRecord& outcome,
                                   const std::vector<StoredEntry>& added,
                                   const std::vector<EntryId>& evicted) = 0;
  // Records an abort or expiry (state kAborted / kExpired) and bumps the
  // matching counter, durably.
  virtual absl::Status RecordOutcome(const std::string& ns,
                                     const EpisodeRecord& outcome) = 0;
  // Deletes entries outside a commit (capacity lowered, recovery), counting
  // them as evictions.
  virtual absl::Status EvictEntries(const std::string& ns,
                                    const std::vector<EntryId>& ids) = 0;

  // One durable transaction: deletes every entry of `ns` matching
  // `filter`, counts them as purged (per namespace and per robot), and
  // returns their ids.
  virtual absl::StatusOr<std::vector<EntryId>> PurgeEntries(
      const std::string& ns, const PurgeFilter& filter) = 0;
  // NOT_FOUND if `ns` has no entry `id`.
  virtual absl::StatusOr<EntryProvenance> LoadProvenance(const std::string& ns,
                                                         EntryId id) = 0;
  // Per-robot counters of `ns`, with each robot's visible entries.
  virtual absl::StatusOr<std::vector<RobotStats>> LoadRobotStats(
      const std::string& ns) = 0;

  // Calls `fn` for every entry of `ns` in increasing id order.
  virtual absl::Status ForEachEntry(
      const std::string& ns,
      const std::function<void(StoredEntry&&)>& fn) = 0;
  // Outcomes decided at or after `since`.
  virtual absl::StatusOr<std::vector<EpisodeRecord>> LoadOutcomes(
      const std::string& ns, absl::Time since) = 0;
  // Forgets outcomes decided before `before`, in every namespace.
  virtual absl::Status PruneOutcomes(absl::Time before) = 0;

  // Opaque policy-metadata checkpoint of a namespace (replaces the last).
  virtual absl::Status SaveCheckpoint(const std::string& ns,
                                      const std::string& blob) = 0;
  // NOT_FOUND if none was saved.
  virtual absl::StatusOr<std::string> LoadCheckpoint(const std::string& ns) = 0;
};

struct SqliteStoreOptions {
  // Database file; created if missing. ":memory:" gives a non-durable store
  // for tests.
  std::string path;
  // synchronous=FULL (survives power loss) when true; NORMAL (survives a
  // process crash only, faster commits) when false.
  bool sync_full = true;
  // How long a statement waits on a locked database before failing.
  absl::Duration busy_timeout = absl::Seconds(5);
};

// The durable writes a StoreObserver is told about.
enum class StoreWrite {
  kCommit,      // ApplyCommit
  kOutcome,     // RecordOutcome (abort, expiry)
  kEvict,       // EvictEntries
  kPurge,       // PurgeEntries
  kCheckpoint,  // SaveCheckpoint
  kNamespace,   // CreateNamespace, UpdateNamespace, DropNamespace
};
// "commit", "outcome", "evict", "purge", "checkpoint", "namespace".
const char* StoreWriteName(StoreWrite write);

// Called after each durable write returns, with how long it took (the
// transaction and its sync) and whether it succeeded. Called on the
// writer's thread, outside the store's lock; must be thread-safe.
using StoreObserver =
    std::function<void(StoreWrite write, absl::Duration took, bool ok)>;

// `store` with every mutating call timed and reported to `observer`;
// reads pass through untimed. Thread-safety: that of `store`.
std::unique_ptr<Store> NewObservedStore(std::unique_ptr<Store> store,
                                        StoreObserver observer);

// SQLite in WAL mode. Fails if the file cannot be opened or its schema is
// from an incompatible version.
absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const SqliteStoreOptions& options);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_STORE_H_
