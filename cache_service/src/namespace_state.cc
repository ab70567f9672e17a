// NamespaceState: construction, settings, lookups, staging and stats.
// Decisions (Commit, Abort, expiry, recovery) are in namespace_decide.cc.
#include "namespace_state.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "checkpoint_codec.h"

namespace actioncache::cache {

NamespaceState::NamespaceState(const NamespaceInfo& info,
                               const NamespaceEnv& env,
                               const DurableCounters& counters)
    : name_(info.name),
      binding_(info.config),
      create_time_unix_(info.create_time_unix),
      env_(env),
      counters_(counters),
      index_(info.config.key_dim, info.config.ValueSize()),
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

absl::Status NamespaceState::ValidateKeys(absl::Span<const float> keys) const {
  const size_t d = binding_.key_dim;
  if (keys.empty() || keys.size() % d != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "key must have key_dim = ", d, " floats, got ", keys.size()));
  }
  RETURN_IF_ERROR(ValidateFinite("key", keys.data(), keys.size()));
  for (size_t row = 0; row < keys.size(); row += d) {
    const float* k = keys.data() + row;
    if (std::all_of(k, k + d, [](float x) { return x == 0.0f; })) {
      return absl::InvalidArgumentError("key has zero norm");
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<LookupResult>> NamespaceState::Lookup(
    absl::string_view fingerprint, absl::Span<const float> keys,
    const LookupOptions& options) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  RETURN_IF_ERROR(ValidateKeys(keys));
  if (options.t_hit && !(*options.t_hit > 0 && *options.t_hit <= 1)) {
    return absl::InvalidArgumentError("t_hit must be in (0, 1]");
  }
  const size_t d = binding_.key_dim;
  const size_t n = keys.size() / d;
  std::vector<float> queries(keys.begin(), keys.end());
  for (size_t i = 0; i < n; ++i) NormalizeL2(&queries[i * d], d);

  Settings settings;
  {
    absl::MutexLock lock(&policy_mu_);
    settings = settings_;
  }
  const float t_hit = options.prefill ? 1.0f
                                      : options.t_hit.value_or(
                                            settings.default_t_hit);
  std::vector<LookupResult> results(n);
  {
    absl::ReaderMutexLock lock(&index_mu_);
    auto matches = n == 1 ? std::vector<std::optional<FlatIndex::Match>>{
                                index_.TopOne(queries.data())}
                          : index_.TopOneBatch(queries.data(), n);
    for (size_t i = 0; i < n; ++i) {
      LookupResult& r = results[i];
      r.t_hit = t_hit;
      if (!matches[i]) continue;
      r.entry_id = matches[i]->id;
      r.similarity = std::min(1.0f, matches[i]->similarity);
      r.hit = !options.prefill && r.similarity >= t_hit;
      if (r.hit && options.with_value) {
        const float* v = index_.ValueAt(matches[i]->slot);
        r.value.assign(v, v + index_.value_size());
      }
    }
  }
  RecordLookups(results, !options.read_only && !options.prefill &&
                             !settings.read_only);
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
  RETURN_IF_ERROR(ValidateKeys(e.key));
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

absl::StatusOr<int64_t> NamespaceState::Stage(
    absl::string_view fingerprint, absl::string_view episode_id,
    std::vector<StagedEntry> entries) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  RETURN_IF_ERROR(ValidateId("episode_id", episode_id));
  if (entries.empty()) {
    return absl::InvalidArgumentError("stage needs at least one entry");
  }
  {
    absl::MutexLock lock(&policy_mu_);
    if (settings_.read_only) {
      return absl::FailedPreconditionError(
          absl::StrCat("namespace '", name_, "' is read-only"));
    }
  }
  for (StagedEntry& e : entries) {
    RETURN_IF_ERROR(ValidateEntry(e));
    NormalizeL2(e.key.data(), e.key.size());
  }
  int64_t pending_after = 0;
  RETURN_IF_ERROR(AddToPending(episode_id, entries, &pending_after));
  return pending_after;
}

absl::Status NamespaceState::AddToPending(absl::string_view episode_id,
                                          std::vector<StagedEntry>& entries,
                                          int64_t* pending_after) {
  const int64_t max_entries = MaxEpisodeEntries();
  absl::MutexLock lock(&pending_mu_);
  if (auto it = outcomes_.find(episode_id); it != outcomes_.end()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", episode_id, "' has already ended; nothing more can be "
        "staged"));
  }
  Pending& p = pending_[episode_id];
  if (p.deciding) {
    return absl::FailedPreconditionError(
        absl::StrCat("episode '", episode_id, "' is being committed"));
  }
  int64_t added = 0;
  for (const StagedEntry& e : entries) added += p.by_step.count(e.step) == 0;
  if (static_cast<int64_t>(p.by_step.size()) + added > max_entries) {
    if (p.by_step.empty()) pending_.erase(std::string(episode_id));
    return absl::ResourceExhaustedError(absl::StrCat(
        "episode would exceed ", max_entries, " pending entries"));
  }
  if (env_.budget->used.fetch_add(added) + added > env_.budget->limit) {
    env_.budget->used -= added;
    if (p.by_step.empty()) pending_.erase(std::string(episode_id));
    return absl::ResourceExhaustedError(
        "the service holds too many pending entries; commit or abort "
        "episodes first");
  }
  for (StagedEntry& e : entries) p.by_step[e.step] = std::move(e);
  p.last_touch = env_.clock->Now();
  pending_entries_ += added;
  *pending_after = static_cast<int64_t>(p.by_step.size());
  return absl::OkStatus();
}

absl::StatusOr<EpisodeInfo> NamespaceState::GetEpisode(
    absl::string_view episode_id) {
  absl::MutexLock lock(&pending_mu_);
  EpisodeInfo info;
  info.episode_id = std::string(episode_id);
  if (auto it = outcomes_.find(episode_id); it != outcomes_.end()) {
    info.state = it->second.state;
    info.entries = it->second.state == EpisodeState::kCommitted
                       ? it->second.entry_ids.size()
                       : it->second.discarded;
    info.request_id = it->second.request_id;
    return info;
  }
  if (auto it = pending_.find(episode_id); it != pending_.end()) {
    info.state = EpisodeState::kPending;
    info.entries = it->second.by_step.size();
    return info;
  }
  return absl::NotFoundError(absl::StrCat("episode '", episode_id,
                                          "' is unknown in namespace '",
                                          name_, "'"));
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
