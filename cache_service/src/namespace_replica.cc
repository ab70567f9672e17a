// NamespaceState for read replicas (replica.h): the change stream a
// replica follows, the snapshot it starts from, and the lookups it
// reports back.
#include <utility>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "namespace_state.h"

namespace actioncache::cache {
namespace {

ReplicaEntry CopyEntry(EntryId id, const float* key, const float* value,
                       size_t dim, size_t value_size) {
  return ReplicaEntry{id, std::vector<float>(key, key + dim),
                      std::vector<float>(value, value + value_size)};
}

}  // namespace

void NamespaceState::LogIndexChange(const std::vector<StoredEntry>& added,
                                    const std::vector<EntryId>& removed) {
  if (!removed.empty()) {
    NamespaceChange change;
    change.kind = NamespaceChange::Kind::kRemoved;
    change.removed = removed;
    changes_.Append(std::move(change));
  }
  if (added.empty()) return;
  NamespaceChange change;
  change.kind = NamespaceChange::Kind::kCommitted;
  for (const StoredEntry& e : added) {
    change.entries.push_back(ReplicaEntry{e.id, e.key, e.value});
  }
  changes_.Append(std::move(change));
}

ChangeBatch NamespaceState::Snapshot() {
  ChangeBatch batch;
  batch.snapshot = true;
  absl::MutexLock pending_lock(&pending_mu_);
  for (const auto& [id, p] : pending_) {
    batch.open_episodes.push_back({id, p.robot_id});
  }
  absl::ReaderMutexLock index_lock(&index_mu_);
  batch.entries.reserve(index_.size());
  for (size_t slot = 0; slot < index_.size(); ++slot) {
    const EntryId id = index_.IdAt(slot);
    batch.entries.push_back(CopyEntry(id, index_.KeyOf(id), index_.ValueAt(slot),
                                      index_.dim(), index_.value_size()));
  }
  {
    absl::MutexLock policy_lock(&policy_mu_);
    batch.default_t_hit = settings_.default_t_hit;
    batch.read_only = settings_.read_only;
  }
  batch.cursor = {changes_.epoch(), changes_.head()};
  return batch;
}

absl::StatusOr<ChangeBatch> NamespaceState::ReadChanges(
    absl::string_view fingerprint, const ChangeCursor& after, int max_changes,
    absl::Duration wait) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  if (max_changes < 1) {
    return absl::InvalidArgumentError("max_changes must be at least 1");
  }
  if (after.epoch == changes_.epoch()) {
    std::optional<std::vector<NamespaceChange>> changes =
        changes_.ReadAfter(after.sequence, max_changes, wait);
    if (changes) {
      ChangeBatch batch;
      batch.cursor = after;
      if (!changes->empty()) batch.cursor.sequence = changes->back().sequence;
      batch.changes = std::move(*changes);
      return batch;
    }
  }
  return Snapshot();  // a new replica, another epoch, or too far behind
}

absl::Status NamespaceState::ApplyReport(
    absl::string_view fingerprint, const std::vector<ReportedLookup>& lookups) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  std::vector<LookupResult> results(lookups.size());
  std::vector<EpisodeStep> steps(lookups.size());
  bool tagged = false;
  {
    absl::ReaderMutexLock index_lock(&index_mu_);
    absl::MutexLock policy_lock(&policy_mu_);
    for (size_t i = 0; i < lookups.size(); ++i) {
      const ReportedLookup& l = lookups[i];
      results[i].hit = l.hit;
      steps[i] = l.step;
      tagged |= !l.step.episode_id.empty();
      if (!l.hit) {
        ++lookups_.misses;
        continue;
      }
      ++lookups_.hits;
      lookups_.hit_similarity_sum += l.similarity;
      // An entry evicted since the replica's lookup is no longer tracked.
      if (l.touch && !settings_.read_only && index_.Contains(l.entry_id)) {
        policy_->Touch(l.entry_id);
      }
    }
  }
  if (tagged) RecordSteps(steps, results);
  return absl::OkStatus();
}

}  // namespace actioncache::cache
