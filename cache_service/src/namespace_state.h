// One namespace's live state: the index of committed entries, the
// replacement policy, open episodes (owner, pending buffer, step and hit
// counts) and remembered episode outcomes.
//
// Thread-safety: all methods are safe to call concurrently. Locks, always
// taken in this order (never the reverse):
//   decide_mu_  serialises decisions that change committed state or close
//               episodes (Commit, Abort, expiry, capacity changes); held
//               across the store transaction so decisions apply in order.
//   pending_mu_ pending buffers and outcomes; never held across I/O.
//   index_mu_   the index; readers (lookups) share it, writers apply a
//               decision after it is durable.
//   policy_mu_  policy metadata, lookup counters and tunable settings;
//               held only for in-memory updates.
#ifndef ACTIONCACHE_CACHE_SRC_NAMESPACE_STATE_H_
#define ACTIONCACHE_CACHE_SRC_NAMESPACE_STATE_H_

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/synchronization/mutex.h"
#include "absl/types/span.h"
#include "actioncache/cache/cache.h"
#include "actioncache/cache/flat_index.h"
#include "actioncache/cache/replacement_policy.h"
#include "actioncache/cache/store.h"
#include "actioncache/common/clock.h"
#include "change_log.h"

namespace actioncache::cache {

// Pending entries across all namespaces, shared by the cache's namespaces.
struct PendingBudget {
  explicit PendingBudget(int64_t limit) : limit(limit) {}
  const int64_t limit;
  std::atomic<int64_t> used{0};
};

// Service-wide settings a namespace falls back to.
struct NamespaceEnv {
  Store* store = nullptr;           // not owned
  const Clock* clock = nullptr;     // not owned
  PendingBudget* budget = nullptr;  // not owned
  absl::Duration default_pending_ttl;
  int default_max_episode_entries = 0;
};

class NamespaceState {
 public:
  // Rebuilds a namespace from the store: entries, policy checkpoint,
  // outcomes decided since `outcomes_since`; evicts down to capacity.
  static absl::StatusOr<std::unique_ptr<NamespaceState>> Recover(
      const StoredNamespace& stored, const NamespaceEnv& env,
      absl::Time outcomes_since);
  // A new, empty namespace (already created in the store).
  static std::unique_ptr<NamespaceState> CreateEmpty(const NamespaceInfo& info,
                                                     const NamespaceEnv& env);
  ~NamespaceState();

  NamespaceInfo Info() const;
  int key_dim() const { return binding_.key_dim; }
  absl::StatusOr<NamespaceInfo> Update(const NamespaceUpdate& update);
  // Frees pending entries from the shared budget (the namespace is gone).
  int64_t ReleaseForDrop();

  absl::StatusOr<std::vector<LookupResult>> Lookup(
      absl::string_view fingerprint, absl::Span<const float> keys,
      const LookupOptions& options);
  // Episodes (namespace_episodes.cc).
  absl::StatusOr<EpisodeInfo> Open(const EpisodeStart& start);
  absl::StatusOr<int64_t> Stage(absl::string_view fingerprint,
                                const EpisodeRef& episode,
                                std::vector<StagedEntry> entries);
  absl::StatusOr<CommitResult> Commit(const CommitRequest& request);
  absl::StatusOr<AbortResult> Abort(const EpisodeRef& episode,
                                    absl::string_view request_id);
  absl::StatusOr<EpisodeInfo> GetEpisode(absl::string_view episode_id);
  NamespaceStats Stats();

  // Provenance and purges (namespace_provenance.cc).
  absl::StatusOr<EntryProvenance> GetEntry(EntryId id);
  absl::StatusOr<std::vector<RobotStats>> RobotStatsList();
  absl::StatusOr<std::vector<EntryId>> Purge(const PurgeFilter& filter);

  // Read replicas (namespace_replica.cc; see replica.h).
  absl::StatusOr<ChangeBatch> ReadChanges(absl::string_view fingerprint,
                                          const ChangeCursor& after,
                                          int max_changes, absl::Duration wait);
  absl::Status ApplyReport(absl::string_view fingerprint,
                           const std::vector<ReportedLookup>& lookups);

  absl::StatusOr<int64_t> ExpirePending();
  void ForgetOutcomesBefore(absl::Time cutoff);
  // Encoded policy metadata and lookup counters (see checkpoint_codec.h).
  std::string CheckpointBlob();

 private:
  // An open episode: registered by Open, closed by a decision.
  struct Pending {
    std::string robot_id;  // the owner
    std::string task;
    std::map<int64_t, StagedEntry> by_step;  // keys already normalised
    absl::flat_hash_map<int64_t, bool> looked_up;  // step -> hit
    absl::Time last_touch;
    bool deciding = false;  // a Commit/Abort/expiry is writing its outcome
    EpisodeCounts Counts() const;
    EpisodeInfo Info(absl::string_view episode_id) const;
  };
  struct Settings {
    float default_t_hit;
    bool read_only;
    int64_t capacity;
  };
  struct LookupCounters {
    int64_t hits = 0;
    int64_t misses = 0;
    double hit_similarity_sum = 0;
  };

  NamespaceState(const NamespaceInfo& info, const NamespaceEnv& env,
                 const DurableCounters& counters);

  absl::Status CheckFingerprint(absl::string_view fingerprint) const;
  absl::Status ValidateEntry(const StagedEntry& e) const;
  absl::Status AddToPending(const EpisodeRef& episode,
                            std::vector<StagedEntry>& entries,
                            int64_t* pending_after);
  void RecordLookups(const std::vector<LookupResult>& results, bool touch);
  // Counts tagged lookups in their episodes' steps and hits.
  // Sets each result's episode_open.
  void RecordSteps(const std::vector<EpisodeStep>& steps,
                   std::vector<LookupResult>& results);
  // Waits up to `wait` until every expected step of the episode is pending
  // (or the episode is gone or decided).
  void AwaitSteps(const CommitRequest& request);
  // The open episode `episode` names, checked against its owner.
  absl::StatusOr<Pending*> FindOwned(const EpisodeRef& episode)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(pending_mu_);
  absl::Duration PendingTtl() const;
  int64_t MaxEpisodeEntries() const;

  // Commit / Abort / expiry helpers (namespace_decide.cc).
  // What a decision finds for an episode: its earlier outcome, or its
  // pending entries (moved out and marked `deciding`).
  struct Taken {
    std::optional<EpisodeRecord> prior;
    std::vector<StagedEntry> entries;  // those the decision applies to
    int64_t pending = 0;               // all pending entries it releases
    std::string robot_id, task;
    EpisodeCounts counts;
  };
  // `expected` (Commit with expected steps): only those entries, ABORTED
  // if any is not pending.
  absl::StatusOr<Taken> TakePending(
      const EpisodeRef& episode,
      const std::optional<std::vector<int64_t>>& expected)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  // Undoes TakePending after a failed write: the episode stays pending.
  void ReturnPending(absl::string_view episode_id)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  std::vector<PolicyRecord> ChooseVictims(size_t incoming)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  void ApplyCommitted(const std::vector<StoredEntry>& added,
                      const std::vector<PolicyRecord>& victims)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  void FinishEpisode(const EpisodeRecord& record, int64_t released)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  absl::Status EvictToCapacity(int64_t capacity)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(decide_mu_);
  absl::Status RestorePolicy(const std::string& blob);
  // The whole visible state and the log's head, for a new replica.
  ChangeBatch Snapshot();
  // Records committed entries and removals for replicas; call with
  // index_mu_ held (exclusively), so snapshots see a consistent head.
  void LogIndexChange(const std::vector<StoredEntry>& added,
                      const std::vector<EntryId>& removed)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(index_mu_);

  const std::string name_;
  const NamespaceConfig binding_;  // immutable fields of the config
  const int64_t create_time_unix_;
  const NamespaceEnv env_;

  absl::Mutex decide_mu_;
  DurableCounters counters_ ABSL_GUARDED_BY(decide_mu_);

  mutable absl::Mutex pending_mu_ ABSL_ACQUIRED_AFTER(decide_mu_);
  absl::flat_hash_map<std::string, Pending> pending_
      ABSL_GUARDED_BY(pending_mu_);
  absl::flat_hash_map<std::string, EpisodeRecord> outcomes_
      ABSL_GUARDED_BY(pending_mu_);
  int64_t pending_entries_ ABSL_GUARDED_BY(pending_mu_) = 0;

  mutable absl::Mutex index_mu_ ABSL_ACQUIRED_AFTER(pending_mu_);
  FlatIndex index_ ABSL_GUARDED_BY(index_mu_);

  // Changes for read replicas. Appended with pending_mu_ (episodes) or
  // index_mu_ (entries, settings) held, so a snapshot that holds both
  // reads a head that matches what it copies.
  ChangeLog changes_;

  mutable absl::Mutex policy_mu_ ABSL_ACQUIRED_AFTER(index_mu_);
  std::unique_ptr<ReplacementPolicy> policy_ ABSL_GUARDED_BY(policy_mu_);
  LookupCounters lookups_ ABSL_GUARDED_BY(policy_mu_);
  Settings settings_ ABSL_GUARDED_BY(policy_mu_);
};

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_NAMESPACE_STATE_H_
