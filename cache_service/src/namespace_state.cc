// NamespaceState: construction, settings, lookups and stats. Episodes
// (open, stage, counts) are in namespace_episodes.cc; decisions (Commit,
// Abort, expiry, recovery) in namespace_decide.cc.
#include "namespace_state.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "actioncache/cache/lookup_rule.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "checkpoint_codec.h"

namespace actioncache::cache {

namespace {

// What the change log keeps for replicas that reconnect (change_log.h).
constexpr size_t kKeptChanges = 16384;
constexpr size_t kKeptChangeBytes = size_t{64} << 20;

// Differs between namespaces of the same name over time (a restart, a
// drop and re-create): the time and where this state lives, mixed.
uint64_t NewEpoch(const void* self) {
  const uint64_t e = SplitMix64::Mix(
      static_cast<uint64_t>(absl::ToUnixNanos(absl::Now())) ^
      reinterpret_cast<uintptr_t>(self));
  return e == 0 ? 1 : e;
}

}  // namespace

NamespaceState::NamespaceState(const NamespaceInfo& info,
                               const NamespaceEnv& env,
                               const DurableCounters& counters)
    : name_(info.name),
      binding_(info.config),
      create_time_unix_(info.create_time_unix),
      env_(env),
      counters_(counters),
      index_(info.config.key_dim, info.config.ValueSize()),
      changes_(NewEpoch(this), kKeptChanges, kKeptChangeBytes),
      policy_(NewReplacementPolicy(info.config.policy,
                                   info.config.policy_seed)),
      settings_{info.config.default_t_hit, info.config.read_only,
                info.config.capacity} {}

NamespaceState::~NamespaceState() { ReleaseForDrop(); }

std::unique_ptr<NamespaceState> NamespaceState::CreateEmpty(
    const NamespaceInfo& info, const NamespaceEnv& env) {
  return std::unique_ptr<NamespaceState>(
      new NamespaceState(info, env, DurableCounters{}));
}

NamespaceInfo NamespaceState::Info() const {
  NamespaceInfo info{name_, binding_, create_time_unix_};
  absl::MutexLock lock(&policy_mu_);
  info.config.default_t_hit = settings_.default_t_hit;
  info.config.read_only = settings_.read_only;
  info.config.capacity = settings_.capacity;
  return info;
}

int64_t NamespaceState::ReleaseForDrop() {
  absl::MutexLock lock(&pending_mu_);
  env_.budget->used -= pending_entries_;
  const int64_t released = pending_entries_;
  pending_entries_ = 0;
  pending_.clear();
  changes_.Close();  // replicas waiting on it return at once
  return released;
}

absl::Duration NamespaceState::PendingTtl() const {
  return binding_.pending_ttl > absl::ZeroDuration() ? binding_.pending_ttl
                                                     : env_.default_pending_ttl;
}

int64_t NamespaceState::MaxEpisodeEntries() const {
  const int64_t limit = binding_.max_episode_entries > 0
                            ? binding_.max_episode_entries
                            : env_.default_max_episode_entries;
  absl::MutexLock lock(&policy_mu_);
  return std::min(limit, settings_.capacity);
}

absl::Status NamespaceState::CheckFingerprint(
    absl::string_view fingerprint) const {
  if (fingerprint != binding_.key_space_fingerprint) {
    return absl::FailedPreconditionError(absl::StrCat(
        "key space fingerprint '", fingerprint, "' does not match namespace '",
        name_, "' (bound to '", binding_.key_space_fingerprint, "')"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<LookupResult>> NamespaceState::Lookup(
    absl::string_view fingerprint, absl::Span<const float> keys,
    const LookupOptions& options) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  ASSIGN_OR_RETURN(const std::vector<float> queries,
                   PrepareQueries(keys, binding_.key_dim, options));
  Settings settings;
  {
    absl::MutexLock lock(&policy_mu_);
    settings = settings_;
  }
  const float t_hit = EffectiveTHit(options, settings.default_t_hit);
  std::vector<LookupResult> results;
  {
    absl::ReaderMutexLock lock(&index_mu_);
    results = AnswerLookups(index_, queries, t_hit, options);
  }
  RecordLookups(results, !options.read_only && !options.prefill &&
                             !settings.read_only);
  if (!options.steps.empty()) RecordSteps(options.steps, results);
  return results;
}

void NamespaceState::RecordLookups(const std::vector<LookupResult>& results,
                                   bool touch) {
  absl::MutexLock lock(&policy_mu_);
  for (const LookupResult& r : results) {
    if (!r.hit) {
      ++lookups_.misses;
      continue;
    }
    ++lookups_.hits;
    lookups_.hit_similarity_sum += r.similarity;
    if (touch) policy_->Touch(r.entry_id);
  }
}

absl::Status NamespaceState::ValidateEntry(const StagedEntry& e) const {
  RETURN_IF_ERROR(CheckKeys(e.key, binding_.key_dim));
  if (e.key.size() != static_cast<size_t>(binding_.key_dim)) {
    return absl::InvalidArgumentError("each staged entry holds one key");
  }
  if (static_cast<int64_t>(e.value.size()) != binding_.ValueSize()) {
    return absl::InvalidArgumentError(
        absl::StrCat("value must have ", binding_.ValueSize(),
                     " floats (shape [levels] + value_shape), got ",
                     e.value.size()));
  }
  return ValidateFinite("value", e.value.data(), e.value.size());
}

NamespaceStats NamespaceState::Stats() {
  NamespaceStats s;
  {
    absl::MutexLock lock(&decide_mu_);
    s.commits = counters_.commits;
    s.aborts = counters_.aborts;
    s.expired = counters_.expired;
    s.evictions = counters_.evictions;
    s.committed_entries_total = counters_.committed_entries_total;
    s.purged = counters_.purged;
  }
  {
    absl::MutexLock lock(&pending_mu_);
    s.pending_episodes = pending_.size();
    s.pending_entries = pending_entries_;
  }
  {
    absl::ReaderMutexLock lock(&index_mu_);
    s.entries = index_.size();
  }
  absl::MutexLock lock(&policy_mu_);
  s.capacity = settings_.capacity;
  s.hits = lookups_.hits;
  s.misses = lookups_.misses;
  s.hit_similarity_sum = lookups_.hit_similarity_sum;
  return s;
}

std::string NamespaceState::CheckpointBlob() {
  absl::MutexLock lock(&policy_mu_);
  PolicyCheckpoint c;
  c.hits = lookups_.hits;
  c.misses = lookups_.misses;
  c.hit_similarity_sum = lookups_.hit_similarity_sum;
  c.records = policy_->Snapshot();
  return EncodeCheckpoint(c);
}

}  // namespace actioncache::cache
