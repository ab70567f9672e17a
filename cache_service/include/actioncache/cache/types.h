// Plain value types of the cache library: namespace configuration, lookup
// options and results, staged entries and the answers of Commit / Abort.
// They carry no protobuf so the library builds and embeds without gRPC.
#ifndef ACTIONCACHE_CACHE_TYPES_H_
#define ACTIONCACHE_CACHE_TYPES_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"

namespace actioncache::cache {

// Ids are assigned by the cache at Commit, start at 1 and are never reused
// within a namespace, not even across restarts. 0 means "no entry".
using EntryId = uint64_t;

enum class PolicyKind { kLru, kLfu, kFifo, kRandom };

absl::string_view PolicyName(PolicyKind kind);
absl::StatusOr<PolicyKind> ParsePolicyName(absl::string_view name);

// What a namespace is bound to and how it behaves. See the proto's
// NamespaceConfig for the meaning and bounds of each field.
struct NamespaceConfig {
  std::string key_space_fingerprint;
  int key_dim = 500;                    // d
  std::vector<int64_t> value_shape;     // [H, A]
  std::vector<float> tau_levels = {0.9f};
  int64_t capacity = 3000;              // C
  PolicyKind policy = PolicyKind::kLru;
  uint64_t policy_seed = 0;
  float default_t_hit = 0.85f;          // T_hit
  bool read_only = false;
  absl::Duration pending_ttl = absl::ZeroDuration();  // zero: service default
  int max_episode_entries = 0;                        // zero: service default

  // Floats in one entry's value: len(tau_levels) * prod(value_shape).
  int64_t ValueSize() const;
  // The full value shape: [len(tau_levels)] + value_shape.
  std::vector<int64_t> FullValueShape() const;
  bool SameBinding(const NamespaceConfig& other) const;
  bool operator==(const NamespaceConfig& other) const;
};

// Rejects out-of-range or inconsistent settings with INVALID_ARGUMENT.
absl::Status ValidateNamespaceConfig(const NamespaceConfig& config);

struct NamespaceInfo {
  std::string name;
  NamespaceConfig config;
  int64_t create_time_unix = 0;
};

// The episode step a lookup serves. The cache counts it in the episode's
// steps and hits when `robot_id` is the episode's owner.
struct EpisodeStep {
  std::string episode_id;
  std::string robot_id;
  int64_t step = 0;
};

struct LookupOptions {
  std::optional<float> t_hit;  // unset: the namespace's default_t_hit
  bool read_only = false;      // no policy-metadata update on a hit
  bool prefill = false;        // T_hit = 1: always a miss, nothing updated
  bool with_value = true;      // copy the value out on a hit
  // Empty, or one per key of a LookupBatch, in key order.
  std::vector<EpisodeStep> steps;
};

struct LookupResult {
  bool hit = false;
  EntryId entry_id = 0;       // nearest entry; 0 when the namespace is empty
  float similarity = -1.0f;   // cosine similarity to it
  float t_hit = 0.0f;         // threshold the decision used
  std::vector<float> value;   // on a hit with with_value
  // With LookupOptions::steps: the step's episode is open and owned by
  // its robot, so a chunk made for it may be staged.
  bool episode_open = false;
  // Answered by a read replica (a near cache): how stale its view may be,
  // 0 while it follows the service. Always 0 from the service itself.
  absl::Duration replica_staleness;
};

struct StagedEntry {
  int64_t step = 0;
  std::vector<float> key;     // d floats, any non-zero norm
  std::vector<float> value;   // NamespaceConfig::ValueSize() floats
};

// What OpenEpisode registers: the episode's owner, task and key space.
struct EpisodeStart {
  std::string episode_id;
  std::string robot_id;  // the owner; empty: anonymous
  std::string task;
  std::string key_space_fingerprint;
};

// The episode a Stage or Abort acts on, and the robot it acts for.
struct EpisodeRef {
  std::string episode_id;
  std::string robot_id;
};

struct CommitRequest {
  std::string episode_id;
  std::string robot_id;
  std::string request_id;  // idempotency key; may be empty
  // The staged steps the robot was told about; the commit is exactly
  // these, and pending entries of other steps are discarded. Unset: every
  // pending entry (a single writer that saw each of its Stages answered).
  std::optional<std::vector<int64_t>> expected_steps = std::nullopt;
  // How long to wait for expected steps whose Stage has not arrived yet
  // (in flight from another policy server). Past it: ABORTED, nothing
  // applied, the episode stays pending.
  absl::Duration stage_wait = absl::ZeroDuration();
};

// Per-episode counts the cache keeps from tagged lookups (EpisodeStep).
struct EpisodeCounts {
  int64_t steps = 0;  // distinct steps looked up
  int64_t hits = 0;
};

struct CommitResult {
  std::vector<EntryId> entry_ids;  // in step order
  int64_t evicted = 0;
  bool replayed = false;
  int64_t discarded = 0;  // pending entries not named by expected_steps
  EpisodeCounts counts;
};

struct AbortResult {
  int64_t discarded = 0;
  bool replayed = false;
  EpisodeCounts counts;
};

enum class EpisodeState { kPending, kCommitted, kAborted, kExpired };

struct EpisodeInfo {
  std::string episode_id;
  EpisodeState state = EpisodeState::kPending;
  int64_t entries = 0;
  std::string request_id;
  std::string robot_id;
  std::string task;
  EpisodeCounts counts;
};

struct NamespaceStats {
  int64_t entries = 0;
  int64_t capacity = 0;
  int64_t pending_episodes = 0;
  int64_t pending_entries = 0;
  int64_t hits = 0;
  int64_t misses = 0;
  double hit_similarity_sum = 0.0;
  int64_t commits = 0;
  int64_t aborts = 0;
  int64_t expired = 0;
  int64_t evictions = 0;
  int64_t committed_entries_total = 0;
  int64_t purged = 0;  // entries removed by Purge

  double hit_rate() const;
  double mean_hit_similarity() const;
};

// Where a committed entry came from, recorded at its commit.
struct EntryProvenance {
  EntryId id = 0;
  std::string episode_id;
  int64_t step = 0;
  std::string robot_id;
  std::string task;
  std::string key_space_fingerprint;
  absl::Time committed_at;
};

// Which entries a purge removes: those matching every field that is set
// (at least one must be). Times are commit times, [after, before).
struct PurgeFilter {
  std::optional<std::string> robot_id;
  std::optional<std::string> episode_id;
  std::optional<absl::Time> committed_after;
  std::optional<absl::Time> committed_before;
};

// Per-robot counters of a namespace. entries is what is visible now; the
// rest count since the namespace was created and survive restarts.
struct RobotStats {
  std::string robot_id;
  int64_t entries = 0;
  int64_t commits = 0;
  int64_t aborts = 0;
  int64_t expired = 0;
  int64_t committed_entries_total = 0;
  int64_t purged = 0;
  int64_t steps = 0;  // of decided episodes, from tagged lookups
  int64_t hits = 0;
};

// Changes UpdateNamespace may make; unset fields stay as they are.
struct NamespaceUpdate {
  std::optional<float> default_t_hit;
  std::optional<bool> read_only;
  std::optional<int64_t> capacity;
};

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_TYPES_H_
