// NamespaceState episodes: Open registers an episode and its owner; Stage
// fills its pending buffer; tagged lookups count its steps and hits.
// Every call naming an episode is checked against the owner recorded by
// Open, so one robot can never stage into, commit or abort another's.
#include <set>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "namespace_state.h"

namespace actioncache::cache {

EpisodeCounts NamespaceState::Pending::Counts() const {
  EpisodeCounts c;
  c.steps = static_cast<int64_t>(looked_up.size());
  for (const auto& [step, hit] : looked_up) c.hits += hit;
  return c;
}

EpisodeInfo NamespaceState::Pending::Info(absl::string_view episode_id) const {
  EpisodeInfo info;
  info.episode_id = std::string(episode_id);
  info.state = EpisodeState::kPending;
  info.entries = static_cast<int64_t>(by_step.size());
  info.robot_id = robot_id;
  info.task = task;
  info.counts = Counts();
  return info;
}

absl::StatusOr<EpisodeInfo> NamespaceState::Open(const EpisodeStart& start) {
  RETURN_IF_ERROR(ValidateId("episode_id", start.episode_id));
  RETURN_IF_ERROR(ValidateOptionalId("robot_id", start.robot_id));
  if (start.task.size() > kMaxIdLength) {
    return absl::InvalidArgumentError("task is longer than 128 characters");
  }
  RETURN_IF_ERROR(CheckFingerprint(start.key_space_fingerprint));
  absl::MutexLock lock(&pending_mu_);
  if (outcomes_.contains(start.episode_id)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", start.episode_id, "' has already ended"));
  }
  auto [it, inserted] = pending_.try_emplace(start.episode_id);
  Pending& p = it->second;
  if (inserted) {
    p.robot_id = start.robot_id;
    p.task = start.task;
    NamespaceChange opened;
    opened.kind = NamespaceChange::Kind::kEpisodeOpened;
    opened.episode = {start.episode_id, start.robot_id};
    changes_.Append(std::move(opened));
  } else if (p.robot_id != start.robot_id) {
    return absl::AlreadyExistsError(absl::StrCat(
        "episode '", start.episode_id, "' was started by another robot"));
  }
  p.last_touch = env_.clock->Now();
  return p.Info(start.episode_id);
}

absl::StatusOr<NamespaceState::Pending*> NamespaceState::FindOwned(
    const EpisodeRef& episode) {
  auto it = pending_.find(episode.episode_id);
  if (it == pending_.end()) {
    return absl::NotFoundError(absl::StrCat(
        "episode '", episode.episode_id, "' is not open in namespace '",
        name_, "' (never started, or lost when the cache restarted)"));
  }
  if (it->second.robot_id != episode.robot_id) {
    return absl::PermissionDeniedError(absl::StrCat(
        "episode '", episode.episode_id, "' belongs to another robot"));
  }
  return &it->second;
}

absl::StatusOr<int64_t> NamespaceState::Stage(
    absl::string_view fingerprint, const EpisodeRef& episode,
    std::vector<StagedEntry> entries) {
  RETURN_IF_ERROR(CheckFingerprint(fingerprint));
  RETURN_IF_ERROR(ValidateId("episode_id", episode.episode_id));
  RETURN_IF_ERROR(ValidateOptionalId("robot_id", episode.robot_id));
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
  RETURN_IF_ERROR(AddToPending(episode, entries, &pending_after));
  return pending_after;
}

absl::Status NamespaceState::AddToPending(const EpisodeRef& episode,
                                          std::vector<StagedEntry>& entries,
                                          int64_t* pending_after) {
  const int64_t max_entries = MaxEpisodeEntries();
  absl::MutexLock lock(&pending_mu_);
  if (outcomes_.contains(episode.episode_id)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", episode.episode_id,
        "' has already ended; nothing more can be staged"));
  }
  ASSIGN_OR_RETURN(Pending * p, FindOwned(episode));
  if (p->deciding) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", episode.episode_id, "' is being committed"));
  }
  // A step named twice in one call is one new entry, not two.
  std::set<int64_t> fresh;
  for (const StagedEntry& e : entries) {
    if (!p->by_step.count(e.step) != 0) fresh.insert(e.step);
  }
  const int64_t added = static_cast<int64_t>(fresh.size());
  if (static_cast<int64_t>(p->by_step.size()) + added > max_entries) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "episode would exceed ", max_entries, " pending entries"));
  }
  if (env_.budget->used.fetch_add(added) + added > env_.budget->limit) {
    env_.budget->used -= added;
    return absl::ResourceExhaustedError(
        "the service holds too many pending entries; commit or abort "
        "episodes first");
  }
  for (StagedEntry& e : entries) p->by_step[e.step] = std::move(e);
  p->last_touch = env_.clock->Now();
  pending_entries_ += added;
  *pending_after = static_cast<int64_t>(p->by_step.size());
  return absl::OkStatus();
}

void NamespaceState::RecordSteps(const std::vector<EpisodeStep>& steps,
                                 std::vector<LookupResult>& results) {
  const absl::Time now = env_.clock->Now();
  absl::MutexLock lock(&pending_mu_);
  for (size_t i = 0; i < steps.size() && i < results.size(); ++i) {
    auto it = pending_.find(steps[i].episode_id);
    if (it == pending_.end() || it->second.robot_id != steps[i].robot_id) {
      continue;  // not an open episode of this robot: nothing to count
    }
    bool& hit = it->second.looked_up[steps[i].step];
    hit = hit || results[i].hit;
    it->second.last_touch = now;
    results[i].episode_open = !it->second.deciding;
  }
}

void NamespaceState::AwaitSteps(const CommitRequest& request) {
  if (!request.expected_steps || request.stage_wait <= absl::ZeroDuration()) {
    return;
  }
  struct Args {
    NamespaceState* self;
    const CommitRequest* request;
  } args{this, &request};
  // Runs under pending_mu_, as absl::Mutex evaluates conditions.
  auto ready = +[](Args* a) {
    auto it = a->self->pending_.find(a->request->episode_id);
    if (it == a->self->pending_.end()) return true;  // gone or decided
    for (int64_t step : *a->request->expected_steps) {
      if (!it->second.by_step.count(step) != 0) return false;
    }
    return true;
  };
  absl::MutexLock lock(&pending_mu_);
  pending_mu_.AwaitWithTimeout(absl::Condition(ready, &args),
                               request.stage_wait);
}

absl::StatusOr<EpisodeInfo> NamespaceState::GetEpisode(
    absl::string_view episode_id) {
  absl::MutexLock lock(&pending_mu_);
  EpisodeInfo info;
  info.episode_id = std::string(episode_id);
  if (auto it = outcomes_.find(episode_id); it != outcomes_.end()) {
    const EpisodeRecord& r = it->second;
    info.state = r.state;
    info.entries = r.state == EpisodeState::kCommitted
                       ? static_cast<int64_t>(r.entry_ids.size())
                       : r.discarded;
    info.request_id = r.request_id;
    info.robot_id = r.robot_id;
    info.task = r.task;
    info.counts = r.counts;
    return info;
  }
  if (auto it = pending_.find(episode_id); it != pending_.end()) {
    return it->second.Info(episode_id);
  }
  return absl::NotFoundError(absl::StrCat("episode '", episode_id,
                                          "' is unknown in namespace '",
                                          name_, "'"));
}

}  // namespace actioncache::cache
