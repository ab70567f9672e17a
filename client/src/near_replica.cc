#include "near_replica.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/lookup_rule.h"
#include "actioncache/cache_proto/replica_convert.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::client {
namespace {

absl::Status CheckLayout(const cache::ReplicaEntry& e, int key_dim,
                         int64_t value_size) {
  if (static_cast<int>(e.key.size()) != key_dim ||
      static_cast<int64_t>(e.value.size()) != value_size) {
    return absl::DataLossError(absl::StrCat(
        "entry ", e.id, " does not fit the namespace's layout (key ",
        e.key.size(), " of ", key_dim, ", value ", e.value.size(), " of ",
        value_size, ")"));
  }
  return absl::OkStatus();
}

// The committed entries of each change of `m`, decoded before the
// replica's lock is taken, so that lookups wait only for the index itself.
absl::StatusOr<std::vector<std::vector<cache::ReplicaEntry>>> DecodeCommitted(
    const v1::NamespaceChanges& m) {
  std::vector<std::vector<cache::ReplicaEntry>> out(m.changes_size());
  for (int i = 0; i < m.changes_size(); ++i) {
    if (!m.changes(i).has_committed()) continue;
    for (const v1::ReplicaEntry& p : m.changes(i).committed().entries()) {
      ASSIGN_OR_RETURN(cache::ReplicaEntry e, cache_proto::FromProto(p));
      out[i].push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace

void NearReplica::SetLayout(int key_dim, int64_t value_size,
                            const std::string& fingerprint) {
  absl::MutexLock lock(&mu_);
  if (key_dim == key_dim_ && value_size == value_size_ &&
      fingerprint == fingerprint_) {
    return;
  }
  key_dim_ = key_dim;
  value_size_ = value_size;
  fingerprint_ = fingerprint;
  index_ = std::make_unique<cache::FlatIndex>(key_dim, value_size);
  open_.clear();
  not_open_.clear();
  cursor_ = {};
  synced_ = false;
}

absl::Status NearReplica::AddSnapshotEntries(const v1::NamespaceChanges& m) {
  int key_dim;
  int64_t value_size;
  {
    absl::MutexLock lock(&mu_);
    key_dim = key_dim_;
    value_size = value_size_;
  }
  if (m.snapshot_begin()) {
    incoming_ = std::make_unique<cache::FlatIndex>(key_dim, value_size);
  }
  if (incoming_ == nullptr) {
    return absl::DataLossError("snapshot part without its beginning");
  }
  for (const v1::ReplicaEntry& p : m.snapshot_entries()) {
    ASSIGN_OR_RETURN(cache::ReplicaEntry e, cache_proto::FromProto(p));
    RETURN_IF_ERROR(CheckLayout(e, key_dim, value_size));
    incoming_->Add(e.id, e.key.data(), e.value.data());
  }
  return absl::OkStatus();
}

absl::Status NearReplica::Apply(const v1::NamespaceChanges& m, absl::Time now) {
  const bool in_snapshot = m.snapshot_begin() || incoming_ != nullptr;
  if (in_snapshot) RETURN_IF_ERROR(AddSnapshotEntries(m));
  ASSIGN_OR_RETURN(const std::vector<std::vector<cache::ReplicaEntry>> entries,
                   DecodeCommitted(m));
  absl::MutexLock lock(&mu_);
  last_heard_ = now;
  if (in_snapshot && !m.snapshot_end()) return absl::OkStatus();
  if (in_snapshot) {
    index_ = std::move(incoming_);
    open_.clear();
    not_open_.clear();
    for (const v1::EpisodeOwner& e : m.open_episodes()) {
      open_[e.episode_id()] = e.robot_id();
    }
    default_t_hit_ = m.settings().default_t_hit();
    read_only_ = m.settings().read_only();
    cursor_ = {m.epoch(), m.sequence()};
    synced_ = true;
    ++snapshots_;
  } else if (!synced_ || m.epoch() != cursor_.epoch) {
    return absl::DataLossError("changes of another epoch without a snapshot");
  }
  for (int i = 0; i < m.changes_size(); ++i) {
    const v1::NamespaceChange& c = m.changes(i);
    if (c.sequence() != cursor_.sequence + 1) {
      return absl::DataLossError(
          absl::StrCat("change ", c.sequence(), " follows ", cursor_.sequence));
    }
    RETURN_IF_ERROR(ApplyChange(c, entries[i]));
    cursor_.sequence = c.sequence();
  }
  return absl::OkStatus();
}

absl::Status NearReplica::ApplyChange(
    const v1::NamespaceChange& c,
    const std::vector<cache::ReplicaEntry>& entries) {
  switch (c.change_case()) {
    case v1::NamespaceChange::kCommitted:
      for (const cache::ReplicaEntry& e : entries) {
        RETURN_IF_ERROR(CheckLayout(e, key_dim_, value_size_));
        index_->Add(e.id, e.key.data(), e.value.data());
      }
      return absl::OkStatus();
    case v1::NamespaceChange::kRemoved:
      for (uint64_t id : c.removed().entry_ids()) index_->Remove(id);
      return absl::OkStatus();
    case v1::NamespaceChange::kEpisodeOpened:
      open_[c.episode_opened().episode_id()] = c.episode_opened().robot_id();
      not_open_.erase(c.episode_opened().episode_id());
      return absl::OkStatus();
    case v1::NamespaceChange::kEpisodeClosed:
      open_.erase(c.episode_closed().episode_id());
      return absl::OkStatus();
    case v1::NamespaceChange::kSettings:
      default_t_hit_ = c.settings().default_t_hit();
      read_only_ = c.settings().read_only();
      return absl::OkStatus();
    case v1::NamespaceChange::CHANGE_NOT_SET:
      break;
  }
  return absl::DataLossError("a change of no known kind");
}

void NearReplica::SetConnected(bool connected) {
  absl::MutexLock lock(&mu_);
  connected_ = connected;
  if (!connected) incoming_.reset();  // a cut snapshot starts over
}

std::string NearReplica::fingerprint() const {
  absl::ReaderMutexLock lock(&mu_);
  return fingerprint_;
}

void NearReplica::NoteOpened(const std::string& episode_id,
                             const std::string& robot_id) {
  absl::MutexLock lock(&mu_);
  open_[episode_id] = robot_id;
  not_open_.erase(episode_id);
}

void NearReplica::NoteNotOpen(const std::string& episode_id) {
  absl::MutexLock lock(&mu_);
  if (open_.contains(episode_id)) return;  // the stream was quicker
  if (not_open_.size() >= kMaxNotOpen) not_open_.clear();
  not_open_.insert(episode_id);
}

bool NearReplica::synced() const {
  absl::ReaderMutexLock lock(&mu_);
  return synced_;
}

cache::ChangeCursor NearReplica::cursor() const {
  absl::ReaderMutexLock lock(&mu_);
  return cursor_;
}

absl::Duration NearReplica::Staleness(absl::Time now,
                                      absl::Duration heartbeat) const {
  absl::ReaderMutexLock lock(&mu_);
  const absl::Duration silent = now - last_heard_;
  return connected_ && silent <= 2 * heartbeat ? absl::ZeroDuration() : silent;
}

int64_t NearReplica::entries() const {
  absl::ReaderMutexLock lock(&mu_);
  return index_ ? static_cast<int64_t>(index_->size()) : 0;
}

bool NearReplica::connected() const {
  absl::ReaderMutexLock lock(&mu_);
  return connected_;
}

int64_t NearReplica::snapshots() const {
  absl::ReaderMutexLock lock(&mu_);
  return snapshots_;
}

bool NearReplica::read_only() const {
  absl::ReaderMutexLock lock(&mu_);
  return read_only_;
}

bool NearReplica::KnowsEpisodes(
    const std::vector<cache::EpisodeStep>& steps) const {
  absl::ReaderMutexLock lock(&mu_);
  return std::all_of(
      steps.begin(), steps.end(),
      [this](const cache::EpisodeStep& s) ABSL_SHARED_LOCKS_REQUIRED(mu_) {
        return open_.contains(s.episode_id) || not_open_.contains(s.episode_id);
      });
}

absl::StatusOr<std::vector<cache::LookupResult>> NearReplica::Lookup(
    absl::Span<const float> keys, const cache::LookupOptions& options) {
  absl::ReaderMutexLock lock(&mu_);
  ASSIGN_OR_RETURN(const std::vector<float> queries,
                   cache::PrepareQueries(keys, key_dim_, options));
  std::vector<cache::LookupResult> results = cache::AnswerLookups(
      *index_, queries, cache::EffectiveTHit(options, default_t_hit_), options);
  for (size_t i = 0; i < options.steps.size() && i < results.size(); ++i) {
    auto it = open_.find(options.steps[i].episode_id);
    results[i].episode_open =
        it != open_.end() && it->second == options.steps[i].robot_id;
  }
  return results;
}

}  // namespace actioncache::client
