#include "actioncache/policy_grpc/episode_table.h"

#include "absl/strings/str_cat.h"

namespace actioncache::policy_grpc {

absl::Status EpisodeTable::Start(const std::string& episode_id,
                                 const std::string& robot_id,
                                 const std::string& task) {
  absl::MutexLock lock(&mu_);
  auto [it, inserted] = episodes_.try_emplace(episode_id);
  if (!inserted && it->second.robot_id != robot_id) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", episode_id, "' belongs to another robot"));
  }
  if (inserted) {
    it->second.robot_id = robot_id;
    it->second.task = task;
  }
  it->second.last_seen = clock_->Now();
  return absl::OkStatus();
}

absl::Status EpisodeTable::Touch(const std::string& episode_id) {
  absl::MutexLock lock(&mu_);
  auto it = episodes_.find(episode_id);
  if (it == episodes_.end()) {
    if (!adopt_unknown_) {
      return absl::NotFoundError(absl::StrCat(
          "episode '", episode_id, "' was not started (StartEpisode)"));
    }
    it = episodes_.try_emplace(episode_id).first;
  }
  it->second.last_seen = clock_->Now();
  return absl::OkStatus();
}

void EpisodeTable::RecordStep(const std::string& episode_id, bool hit) {
  absl::MutexLock lock(&mu_);
  auto it = episodes_.find(episode_id);
  if (it == episodes_.end()) return;
  ++it->second.steps;
  it->second.hits += hit;
}

absl::StatusOr<EpisodeRecord> EpisodeTable::End(const std::string& episode_id,
                                                const std::string& robot_id) {
  absl::MutexLock lock(&mu_);
  auto it = episodes_.find(episode_id);
  if (it == episodes_.end()) {
    if (adopt_unknown_) return EpisodeRecord{};
    return absl::NotFoundError(
        absl::StrCat("episode '", episode_id, "' is not open"));
  }
  if (!it->second.robot_id.empty() && it->second.robot_id != robot_id) {
    return absl::FailedPreconditionError(absl::StrCat(
        "episode '", episode_id, "' belongs to another robot"));
  }
  EpisodeRecord r = std::move(it->second);
  episodes_.erase(it);
  return r;
}

int EpisodeTable::ExpireIdle() {
  absl::MutexLock lock(&mu_);
  const absl::Time cutoff = clock_->Now() - idle_ttl_;
  int n = 0;
  for (auto it = episodes_.begin(); it != episodes_.end();) {
    if (it->second.last_seen < cutoff) {
      episodes_.erase(it++);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

size_t EpisodeTable::size() const {
  absl::MutexLock lock(&mu_);
  return episodes_.size();
}

}  // namespace actioncache::policy_grpc
