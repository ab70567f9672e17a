// LocalCache: the namespace table in front of NamespaceState, plus
// recovery at open and the periodic maintenance hooks.
#include <map>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "namespace_state.h"

namespace actioncache::cache {
namespace {

// Thread-safety: map_mu_ guards the name -> namespace table only; each
// namespace synchronises itself. Operations take a shared_ptr to the
// namespace and release map_mu_ before doing any work, so a slow commit in
// one namespace never blocks another. create/update/drop of namespaces are
// serialised by admin_mu_ so the table and the store agree.
class LocalCacheImpl final : public LocalCache {
 public:
  LocalCacheImpl(const CacheOptions& options, std::unique_ptr<Store> store)
      : options_(options),
        store_(std::move(store)),
        budget_(options.max_pending_entries) {
    env_.store = store_.get();
    env_.clock = options.clock ? options.clock : &real_clock_;
    env_.budget = &budget_;
    env_.default_pending_ttl = options.default_pending_ttl;
    env_.default_max_episode_entries = options.default_max_episode_entries;
  }

  absl::Status Recover() {
    ASSIGN_OR_RETURN(std::vector<StoredNamespace> stored,
                     store_->LoadNamespaces());
    const absl::Time since = env_.clock->Now() - options_.outcome_retention;
    for (const StoredNamespace& s : stored) {
      ASSIGN_OR_RETURN(std::unique_ptr<NamespaceState> ns,
                       NamespaceState::Recover(s, env_, since));
      absl::MutexLock lock(&map_mu_);
      namespaces_[s.info.name] = std::move(ns);
    }
    return absl::OkStatus();
  }

  absl::StatusOr<NamespaceInfo> CreateNamespace(
      absl::string_view name, const NamespaceConfig& config) override {
    RETURN_IF_ERROR(ValidateName("namespace", name));
    RETURN_IF_ERROR(ValidateNamespaceConfig(config));
    absl::MutexLock admin(&admin_mu_);
    if (absl::StatusOr<Ptr> existing = Find(name); existing.ok()) {
      NamespaceInfo info = (*existing)->Info();
      if (info.config == config) return info;
      return absl::AlreadyExistsError(absl::StrCat(
          "namespace '", name, "' exists with a different config"));
    }
    NamespaceInfo info{std::string(name), config,
                       absl::ToUnixSeconds(env_.clock->Now())};
    RETURN_IF_ERROR(store_->CreateNamespace(info));
    absl::MutexLock lock(&map_mu_);
    namespaces_[info.name] = NamespaceState::CreateEmpty(info, env_);
    return info;
  }

  absl::StatusOr<NamespaceInfo> GetNamespace(absl::string_view name) override {
    ASSIGN_OR_RETURN(Ptr ns, Find(name));
    return ns->Info();
  }

  absl::StatusOr<std::vector<NamespaceInfo>> ListNamespaces() override {
    std::vector<NamespaceInfo> out;
    for (const Ptr& ns : All()) out.push_back(ns->Info());
    return out;
  }

  absl::StatusOr<NamespaceInfo> UpdateNamespace(
      absl::string_view name, const NamespaceUpdate& update) override {
    absl::MutexLock admin(&admin_mu_);
    ASSIGN_OR_RETURN(Ptr ns, Find(name));
    return ns->Update(update);
  }

  absl::StatusOr<int64_t> DropNamespace(absl::string_view name) override {
    absl::MutexLock admin(&admin_mu_);
    ASSIGN_OR_RETURN(Ptr ns, Find(name));
    const int64_t entries = ns->Stats().entries;
    RETURN_IF_ERROR(store_->DropNamespace(std::string(name)));
    ns->ReleaseForDrop();
    absl::MutexLock lock(&map_mu_);
    namespaces_.erase(std::string(name));
    return entries;
  }

  absl::StatusOr<LookupResult> Lookup(absl::string_view ns,
                                      absl::string_view fingerprint,
                                      absl::Span<const float> key,
                                      const LookupOptions& options) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    if (key.size() != static_cast<size_t>(state->key_dim())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "key must have key_dim = ", state->key_dim(), " floats, got ",
          key.size()));
    }
    ASSIGN_OR_RETURN(std::vector<LookupResult> r,
                     state->Lookup(fingerprint, key, options));
    return std::move(r[0]);
  }

  absl::StatusOr<std::vector<LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const LookupOptions& options) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Lookup(fingerprint, keys, options);
  }

  absl::StatusOr<EpisodeInfo> OpenEpisode(absl::string_view ns,
                                          const EpisodeStart& start) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Open(start);
  }

  absl::StatusOr<int64_t> Stage(absl::string_view ns,
                                absl::string_view fingerprint,
                                const EpisodeRef& episode,
                                std::vector<StagedEntry> entries) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Stage(fingerprint, episode, std::move(entries));
  }

  absl::StatusOr<CommitResult> Commit(absl::string_view ns,
                                      const CommitRequest& request) override {
    RETURN_IF_ERROR(ValidateId("episode_id", request.episode_id));
    RETURN_IF_ERROR(ValidateOptionalId("robot_id", request.robot_id));
    RETURN_IF_ERROR(ValidateOptionalId("request_id", request.request_id));
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Commit(request);
  }

  absl::StatusOr<AbortResult> Abort(absl::string_view ns,
                                    const EpisodeRef& episode,
                                    absl::string_view request_id) override {
    RETURN_IF_ERROR(ValidateId("episode_id", episode.episode_id));
    RETURN_IF_ERROR(ValidateOptionalId("robot_id", episode.robot_id));
    RETURN_IF_ERROR(ValidateOptionalId("request_id", request_id));
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Abort(episode, request_id);
  }

  absl::StatusOr<EpisodeInfo> GetEpisode(
      absl::string_view ns, absl::string_view episode_id) override {
    RETURN_IF_ERROR(ValidateId("episode_id", episode_id));
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->GetEpisode(episode_id);
  }

  absl::StatusOr<NamespaceStats> GetStats(absl::string_view ns) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Stats();
  }

  absl::StatusOr<ChangeBatch> ReadChanges(absl::string_view ns,
                                          absl::string_view fingerprint,
                                          const ChangeCursor& after,
                                          int max_changes,
                                          absl::Duration wait) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->ReadChanges(fingerprint, after, max_changes, wait);
  }

  absl::Status ReportLookups(
      absl::string_view ns, absl::string_view fingerprint,
      const std::vector<ReportedLookup>& lookups) override {
    for (const ReportedLookup& l : lookups) {
      if (l.step.episode_id.empty()) continue;
      RETURN_IF_ERROR(ValidateId("episode_id", l.step.episode_id));
      RETURN_IF_ERROR(ValidateOptionalId("robot_id", l.step.robot_id));
    }
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->ApplyReport(fingerprint, lookups);
  }

  absl::StatusOr<EntryProvenance> GetEntry(absl::string_view ns,
                                           EntryId id) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->GetEntry(id);
  }

  absl::StatusOr<std::vector<RobotStats>> ListRobotStats(
      absl::string_view ns) override {
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->RobotStatsList();
  }

  absl::StatusOr<std::vector<EntryId>> Purge(
      absl::string_view ns, const PurgeFilter& filter) override {
    if (filter.robot_id) {
      RETURN_IF_ERROR(ValidateOptionalId("robot_id", *filter.robot_id));
    }
    if (filter.episode_id) {
      RETURN_IF_ERROR(ValidateId("episode_id", *filter.episode_id));
    }
    ASSIGN_OR_RETURN(Ptr state, Find(ns));
    return state->Purge(filter);
  }

  absl::StatusOr<int64_t> ExpirePending() override {
    int64_t expired = 0;
    const absl::Time cutoff = env_.clock->Now() - options_.outcome_retention;
    for (const Ptr& ns : All()) {
      ASSIGN_OR_RETURN(int64_t n, ns->ExpirePending());
      expired += n;
      ns->ForgetOutcomesBefore(cutoff);
    }
    RETURN_IF_ERROR(store_->PruneOutcomes(cutoff));
    return expired;
  }

  absl::Status Checkpoint() override {
    for (const Ptr& ns : All()) {
      const std::string name = ns->Info().name;
      RETURN_IF_ERROR(store_->SaveCheckpoint(name, ns->CheckpointBlob()));
    }
    return absl::OkStatus();
  }

 private:
  using Ptr = std::shared_ptr<NamespaceState>;

  // INVALID_ARGUMENT for a name no namespace can have, NOT_FOUND for an
  // unknown one.
  absl::StatusOr<Ptr> Find(absl::string_view name) {
    RETURN_IF_ERROR(ValidateName("namespace", name));
    absl::MutexLock lock(&map_mu_);
    auto it = namespaces_.find(std::string(name));
    if (it == namespaces_.end()) {
      return absl::NotFoundError(
          absl::StrCat("namespace '", name, "' does not exist"));
    }
    return it->second;
  }

  std::vector<Ptr> All() {
    absl::MutexLock lock(&map_mu_);
    std::vector<Ptr> out;
    for (const auto& [name, ns] : namespaces_) out.push_back(ns);
    return out;
  }

  const CacheOptions options_;
  const std::unique_ptr<Store> store_;
  RealClock real_clock_;
  PendingBudget budget_;
  NamespaceEnv env_;

  absl::Mutex admin_mu_;
  absl::Mutex map_mu_ ABSL_ACQUIRED_AFTER(admin_mu_);
  std::map<std::string, Ptr> namespaces_ ABSL_GUARDED_BY(map_mu_);
};

}  // namespace

absl::StatusOr<std::unique_ptr<LocalCache>> OpenLocalCache(
    const CacheOptions& options) {
  SqliteStoreOptions store_options;
  store_options.path = options.db_path;
  store_options.sync_full = options.sync_full;
  ASSIGN_OR_RETURN(std::unique_ptr<Store> store,
                   OpenSqliteStore(store_options));
  if (options.store_observer) {
    store = NewObservedStore(std::move(store), options.store_observer);
  }
  auto cache = std::make_unique<LocalCacheImpl>(options, std::move(store));
  RETURN_IF_ERROR(cache->Recover());
  return cache;
}

}  // namespace actioncache::cache
