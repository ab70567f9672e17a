// NamespaceState provenance: where an entry came from, per-robot counters,
// and purges. A purge is a decision like a commit: under decide_mu_, one
// durable transaction first, then the index and the replacement policy.
#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "namespace_state.h"

namespace actioncache::cache {

absl::StatusOr<EntryProvenance> NamespaceState::GetEntry(EntryId id) {
  return env_.store->LoadProvenance(name_, id);
}

absl::StatusOr<std::vector<RobotStats>> NamespaceState::RobotStatsList() {
  return env_.store->LoadRobotStats(name_);
}

absl::StatusOr<std::vector<EntryId>> NamespaceState::Purge(
    const PurgeFilter& filter) {
  if (!filter.robot_id && !filter.episode_id && !filter.committed_after &&
      !filter.committed_before) {
    return absl::InvalidArgumentError(
        "a purge names a robot, an episode or a time range (DropNamespace "
        "removes everything)");
  }
  if (filter.committed_after && filter.committed_before &&
      *filter.committed_after >= *filter.committed_before) {
    return absl::InvalidArgumentError("the time range is empty");
  }
  absl::MutexLock lock(&decide_mu_);
  ASSIGN_OR_RETURN(std::vector<EntryId> ids,
                   env_.store->PurgeEntries(name_, filter));
  {
    absl::MutexLock index_lock(&index_mu_);
    for (EntryId id : ids) index_.Remove(id);
    LogIndexChange({}, ids);
    absl::MutexLock policy_lock(&policy_mu_);
    for (EntryId id : ids) policy_->Erase(id);
  }
  counters_.purged += static_cast<int64_t>(ids.size());
  return ids;
}

}  // namespace actioncache::cache
