// NamespaceState decisions: Commit, Abort, expiry, capacity changes and
// recovery. Each follows the same shape under decide_mu_:
//   1. take the episode's pending entries out (marked `deciding`, so
//      Stage and expiry leave it alone) or find its earlier outcome;
//   2. write the decision to the store in one durable transaction;
//   3. only then apply it in memory. If the store fails, the entries go
//      back to pending and memory is unchanged, so the caller may retry.
#include <algorithm>
#include <set>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "checkpoint_codec.h"
#include "namespace_state.h"

namespace actioncache::cache {
namespace {

absl::string_view StateName(EpisodeState s) {
  switch (s) {
    case EpisodeState::kPending: return "pending";
    case EpisodeState::kCommitted: return "committed";
    case EpisodeState::kAborted: return "aborted";
    case EpisodeState::kExpired: return "expired";
  }
  return "unknown";
}

EpisodeRecord MakeRecord(absl::string_view episode_id, EpisodeState state,
                         absl::string_view request_id, absl::Time now) {
  EpisodeRecord r;
  r.episode_id = std::string(episode_id);
  r.state = state;
  r.request_id = std::string(request_id);
  r.decided_at = now;
  return r;
}

void SetOwner(const std::string& robot_id, const std::string& task,
              const EpisodeCounts& counts, EpisodeRecord& r) {
  r.robot_id = robot_id;
  r.task = task;
  r.counts = counts;
}

}  // namespace

absl::StatusOr<NamespaceState::Taken> NamespaceState::TakePending(
    const EpisodeRef& episode,
    const std::optional<std::vector<int64_t>>& expected) {
  absl::MutexLock lock(&pending_mu_);
  Taken taken;
  if (auto it = outcomes_.find(episode.episode_id); it != outcomes_.end()) {
    // Outcomes recovered after a restart have no owner to check; a replay
    // changes nothing, so it is answered.
    if (!it->second.robot_id.empty() &&
        it->second.robot_id != episode.robot_id) {
      return absl::PermissionDeniedError(absl::StrCat(
          "episode '", episode.episode_id, "' belongs to another robot"));
    }
    taken.prior = it->second;
    return taken;
  }
  ASSIGN_OR_RETURN(Pending * p, FindOwned(episode));
  if (expected) {
    std::vector<int64_t> missing;
    for (int64_t step : *expected) {
      if (!p->by_step.count(step) != 0) missing.push_back(step);
    }
    if (!missing.empty()) {
      return absl::AbortedError(absl::StrCat(
          "not committed: ", missing.size(), " of ", expected->size(),
          " staged steps never reached the cache (first: step ", missing[0],
          "); the episode is still open: retry with the same request_id, "
          "or abort it"));
    }
    std::set<int64_t> wanted(expected->begin(), expected->end());
    for (int64_t step : wanted) taken.entries.push_back(p->by_step[step]);
  } else {
    for (auto& [step, e] : p->by_step) taken.entries.push_back(e);
  }
  p->deciding = true;
  taken.pending = static_cast<int64_t>(p->by_step.size());
  taken.robot_id = p->robot_id;
  taken.task = p->task;
  taken.counts = p->Counts();
  return taken;
}

void NamespaceState::ReturnPending(absl::string_view episode_id) {
  absl::MutexLock lock(&pending_mu_);
  if (auto it = pending_.find(episode_id); it != pending_.end()) {
    it->second.deciding = false;
  }
}

void NamespaceState::FinishEpisode(const EpisodeRecord& record,
                                   int64_t released) {
  absl::MutexLock lock(&pending_mu_);
  if (pending_.erase(record.episode_id) > 0) {
    NamespaceChange closed;
    closed.kind = NamespaceChange::Kind::kEpisodeClosed;
    closed.episode = {record.episode_id, record.robot_id};
    changes_.Append(std::move(closed));
  }
  pending_entries_ -= released;
  env_.budget->used -= released;
  outcomes_[record.episode_id] = record;
}

std::vector<PolicyRecord> NamespaceState::ChooseVictims(size_t incoming) {
  int64_t size;
  {
    absl::ReaderMutexLock lock(&index_mu_);
    size = index_.size();
  }
  absl::MutexLock lock(&policy_mu_);
  std::vector<PolicyRecord> victims;
  while (size + static_cast<int64_t>(incoming) > settings_.capacity) {
    std::optional<PolicyRecord> v = policy_->Evict();
    if (!v) break;
    victims.push_back(*v);
    --size;
  }
  return victims;
}

void NamespaceState::ApplyCommitted(const std::vector<StoredEntry>& added,
                                    const std::vector<PolicyRecord>& victims) {
  absl::MutexLock index_lock(&index_mu_);
  std::vector<EntryId> removed;
  for (const PolicyRecord& v : victims) {
    if (index_.Remove(v.id)) removed.push_back(v.id);
  }
  for (const StoredEntry& e : added) {
    index_.Add(e.id, e.key.data(), e.value.data());
  }
  LogIndexChange(added, removed);
  absl::MutexLock policy_lock(&policy_mu_);
  for (const StoredEntry& e : added) policy_->Insert(e.id);
}

absl::StatusOr<CommitResult> NamespaceState::Commit(
    const CommitRequest& request) {
  AwaitSteps(request);
  absl::MutexLock lock(&decide_mu_);
  const EpisodeRef ref{request.episode_id, request.robot_id};
  ASSIGN_OR_RETURN(Taken taken, TakePending(ref, request.expected_steps));
  if (taken.prior) {
    if (taken.prior->state != EpisodeState::kCommitted) {
      return absl::FailedPreconditionError(
          absl::StrCat("episode '", request.episode_id, "' was ",
                       StateName(taken.prior->state), "; it cannot commit"));
    }
    return CommitResult{taken.prior->entry_ids, taken.prior->evicted, true,
                        taken.prior->discarded, taken.prior->counts};
  }
  Settings settings;
  {
    absl::MutexLock policy_lock(&policy_mu_);
    settings = settings_;
  }
  if (settings.read_only ||
      static_cast<int64_t>(taken.entries.size()) > settings.capacity) {
    ReturnPending(request.episode_id);
    return absl::FailedPreconditionError(
        settings.read_only ? "namespace is read-only"
                           : "episode has more entries than the capacity");
  }
  std::vector<StoredEntry> added;
  EpisodeRecord record =
      MakeRecord(request.episode_id, EpisodeState::kCommitted,
                 request.request_id, env_.clock->Now());
  SetOwner(taken.robot_id, taken.task, taken.counts, record);
  record.discarded = taken.pending - static_cast<int64_t>(taken.entries.size());
  for (StagedEntry& e : taken.entries) {
    const EntryId id = counters_.next_entry_id + added.size();
    record.entry_ids.push_back(id);
    added.push_back(StoredEntry{id, record.episode_id, e.step,
                                std::move(e.key), std::move(e.value),
                                taken.robot_id, taken.task,
                                binding_.key_space_fingerprint,
                                record.decided_at});
  }
  std::vector<PolicyRecord> victims = ChooseVictims(added.size());
  std::vector<EntryId> victim_ids;
  for (const PolicyRecord& v : victims) victim_ids.push_back(v.id);
  record.evicted = victims.size();
  if (absl::Status s = env_.store->ApplyCommit(name_, record, added,
                                               victim_ids);
      !s.ok()) {
    absl::MutexLock policy_lock(&policy_mu_);
    for (const PolicyRecord& v : victims) policy_->Restore(v);
    ReturnPending(request.episode_id);
    return s;
  }
  ApplyCommitted(added, victims);
  counters_.next_entry_id += added.size();
  counters_.commits += 1;
  counters_.committed_entries_total += added.size();
  counters_.evictions += victims.size();
  FinishEpisode(record, taken.pending);
  return CommitResult{record.entry_ids, record.evicted, false,
                      record.discarded, record.counts};
}

absl::StatusOr<AbortResult> NamespaceState::Abort(
    const EpisodeRef& episode, absl::string_view request_id) {
  absl::MutexLock lock(&decide_mu_);
  ASSIGN_OR_RETURN(Taken taken, TakePending(episode, std::nullopt));
  if (taken.prior) {
    if (taken.prior->state == EpisodeState::kCommitted) {
      return absl::FailedPreconditionError(absl::StrCat(
          "episode '", episode.episode_id, "' was committed; it cannot abort"));
    }
    return AbortResult{0, true, taken.prior->counts};
  }
  EpisodeRecord record = MakeRecord(episode.episode_id, EpisodeState::kAborted,
                                    request_id, env_.clock->Now());
  SetOwner(taken.robot_id, taken.task, taken.counts, record);
  record.discarded = taken.pending;
  if (absl::Status s = env_.store->RecordOutcome(name_, record); !s.ok()) {
    ReturnPending(episode.episode_id);
    return s;
  }
  counters_.aborts += 1;
  FinishEpisode(record, record.discarded);
  return AbortResult{record.discarded, false, record.counts};
}

absl::StatusOr<int64_t> NamespaceState::ExpirePending() {
  absl::MutexLock lock(&decide_mu_);
  const absl::Time now = env_.clock->Now();
  std::vector<EpisodeRecord> stale;
  {
    absl::MutexLock pending_lock(&pending_mu_);
    for (const auto& [id, p] : pending_) {
      if (!p.deciding && now - p.last_touch >= PendingTtl()) {
        EpisodeRecord& r = stale.emplace_back(
            MakeRecord(id, EpisodeState::kExpired, "", now));
        SetOwner(p.robot_id, p.task, p.Counts(), r);
        r.discarded = static_cast<int64_t>(p.by_step.size());
      }
    }
  }
  for (const EpisodeRecord& record : stale) {
    RETURN_IF_ERROR(env_.store->RecordOutcome(name_, record));
    counters_.expired += 1;
    FinishEpisode(record, record.discarded);
  }
  return static_cast<int64_t>(stale.size());
}

void NamespaceState::ForgetOutcomesBefore(absl::Time cutoff) {
  absl::MutexLock lock(&pending_mu_);
  absl::erase_if(outcomes_, [cutoff](const auto& kv) {
    return kv.second.decided_at < cutoff;
  });
}

absl::Status NamespaceState::EvictToCapacity(int64_t capacity) {
  std::vector<PolicyRecord> victims;
  {
    absl::ReaderMutexLock index_lock(&index_mu_);
    absl::MutexLock policy_lock(&policy_mu_);
    for (int64_t size = index_.size(); size > capacity; --size) {
      std::optional<PolicyRecord> v = policy_->Evict();
      if (!v) break;
      victims.push_back(*v);
    }
  }
  if (victims.empty()) return absl::OkStatus();
  std::vector<EntryId> ids;
  for (const PolicyRecord& v : victims) ids.push_back(v.id);
  if (absl::Status s = env_.store->EvictEntries(name_, ids); !s.ok()) {
    absl::MutexLock policy_lock(&policy_mu_);
    for (const PolicyRecord& v : victims) policy_->Restore(v);
    return s;
  }
  ApplyCommitted({}, victims);
  counters_.evictions += victims.size();
  return absl::OkStatus();
}

absl::StatusOr<NamespaceInfo> NamespaceState::Update(
    const NamespaceUpdate& update) {
  absl::MutexLock lock(&decide_mu_);
  NamespaceInfo info = Info();
  if (update.default_t_hit) info.config.default_t_hit = *update.default_t_hit;
  if (update.read_only) info.config.read_only = *update.read_only;
  if (update.capacity) info.config.capacity = *update.capacity;
  RETURN_IF_ERROR(ValidateNamespaceConfig(info.config));
  RETURN_IF_ERROR(env_.store->UpdateNamespace(info));
  {
    absl::MutexLock index_lock(&index_mu_);  // see changes_
    absl::MutexLock policy_lock(&policy_mu_);
    settings_ = Settings{info.config.default_t_hit, info.config.read_only,
                         info.config.capacity};
    NamespaceChange change;
    change.kind = NamespaceChange::Kind::kSettings;
    change.default_t_hit = settings_.default_t_hit;
    change.read_only = settings_.read_only;
    changes_.Append(std::move(change));
  }
  RETURN_IF_ERROR(EvictToCapacity(info.config.capacity));
  return info;
}

absl::Status NamespaceState::RestorePolicy(const std::string& blob) {
  ASSIGN_OR_RETURN(PolicyCheckpoint c, DecodeCheckpoint(blob));
  absl::ReaderMutexLock index_lock(&index_mu_);
  absl::MutexLock policy_lock(&policy_mu_);
  lookups_ = LookupCounters{c.hits, c.misses, c.hit_similarity_sum};
  std::sort(c.records.begin(), c.records.end(),
            [](const PolicyRecord& a, const PolicyRecord& b) {
              return a.id < b.id;
            });
  for (const PolicyRecord& r : c.records) {
    if (index_.Contains(r.id)) policy_->Restore(r);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<NamespaceState>> NamespaceState::Recover(
    const StoredNamespace& stored, const NamespaceEnv& env,
    absl::Time outcomes_since) {
  std::unique_ptr<NamespaceState> ns(
      new NamespaceState(stored.info, env, stored.counters));
  absl::MutexLock lock(&ns->decide_mu_);
  std::vector<EntryId> ids;
  {
    absl::MutexLock index_lock(&ns->index_mu_);
    RETURN_IF_ERROR(env.store->ForEachEntry(
        ns->name_, [&](StoredEntry&& e) {
          ns->index_.Add(e.id, e.key.data(), e.value.data());
          ids.push_back(e.id);
        }));
  }
  absl::StatusOr<std::string> blob = env.store->LoadCheckpoint(ns->name_);
  if (blob.ok()) RETURN_IF_ERROR(ns->RestorePolicy(*blob));
  {
    // Entries committed after the checkpoint are newer than everything in
    // it; insert them in commit (id) order.
    absl::MutexLock policy_lock(&ns->policy_mu_);
    for (EntryId id : ids) {
      if (!ns->policy_->Contains(id)) ns->policy_->Insert(id);
    }
  }
  RETURN_IF_ERROR(ns->EvictToCapacity(stored.info.config.capacity));
  ASSIGN_OR_RETURN(std::vector<EpisodeRecord> outcomes,
                   env.store->LoadOutcomes(ns->name_, outcomes_since));
  absl::MutexLock pending_lock(&ns->pending_mu_);
  for (EpisodeRecord& r : outcomes) ns->outcomes_[r.episode_id] = std::move(r);
  return ns;
}

}  // namespace actioncache::cache
