// A Cache that hands every call to another one: the base of decorators
// that change a few calls (a near cache's lookups, a tracing cache's
// records) and pass the rest on. `Base` is Cache, or LocalCache for a
// decorator of the embedded cache (which then adds its maintenance calls).
//
// Thread-safety: as the inner cache's.
#ifndef ACTIONCACHE_CACHE_FORWARDING_CACHE_H_
#define ACTIONCACHE_CACHE_FORWARDING_CACHE_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "actioncache/cache/local_cache.h"

namespace actioncache::cache {

template <typename Base>
class Forwarding : public Base {
 public:
  explicit Forwarding(std::unique_ptr<Base> inner) : inner_(std::move(inner)) {}

  absl::StatusOr<NamespaceInfo> CreateNamespace(
      absl::string_view name, const NamespaceConfig& config) override {
    return inner_->CreateNamespace(name, config);
  }
  absl::StatusOr<NamespaceInfo> GetNamespace(absl::string_view name) override {
    return inner_->GetNamespace(name);
  }
  absl::StatusOr<std::vector<NamespaceInfo>> ListNamespaces() override {
    return inner_->ListNamespaces();
  }
  absl::StatusOr<NamespaceInfo> UpdateNamespace(
      absl::string_view name, const NamespaceUpdate& update) override {
    return inner_->UpdateNamespace(name, update);
  }
  absl::StatusOr<int64_t> DropNamespace(absl::string_view name) override {
    return inner_->DropNamespace(name);
  }
  absl::StatusOr<LookupResult> Lookup(absl::string_view ns,
                                      absl::string_view fingerprint,
                                      absl::Span<const float> key,
                                      const LookupOptions& options) override {
    return inner_->Lookup(ns, fingerprint, key, options);
  }
  absl::StatusOr<std::vector<LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const LookupOptions& options) override {
    return inner_->LookupBatch(ns, fingerprint, keys, options);
  }
  absl::StatusOr<EpisodeInfo> OpenEpisode(absl::string_view ns,
                                          const EpisodeStart& start) override {
    return inner_->OpenEpisode(ns, start);
  }
  absl::StatusOr<int64_t> Stage(absl::string_view ns,
                                absl::string_view fingerprint,
                                const EpisodeRef& episode,
                                std::vector<StagedEntry> entries) override {
    return inner_->Stage(ns, fingerprint, episode, std::move(entries));
  }
  absl::StatusOr<CommitResult> Commit(absl::string_view ns,
                                      const CommitRequest& request) override {
    return inner_->Commit(ns, request);
  }
  absl::StatusOr<AbortResult> Abort(absl::string_view ns,
                                    const EpisodeRef& episode,
                                    absl::string_view request_id) override {
    return inner_->Abort(ns, episode, request_id);
  }
  absl::StatusOr<EpisodeInfo> GetEpisode(absl::string_view ns,
                                         absl::string_view episode_id) override {
    return inner_->GetEpisode(ns, episode_id);
  }
  absl::StatusOr<NamespaceStats> GetStats(absl::string_view ns) override {
    return inner_->GetStats(ns);
  }
  absl::StatusOr<EntryProvenance> GetEntry(absl::string_view ns,
                                           EntryId id) override {
    return inner_->GetEntry(ns, id);
  }
  absl::StatusOr<std::vector<RobotStats>> ListRobotStats(
      absl::string_view ns) override {
    return inner_->ListRobotStats(ns);
  }
  absl::StatusOr<std::vector<EntryId>> Purge(
      absl::string_view ns, const PurgeFilter& filter) override {
    return inner_->Purge(ns, filter);
  }
  absl::StatusOr<ChangeBatch> ReadChanges(absl::string_view ns,
                                          absl::string_view fingerprint,
                                          const ChangeCursor& after,
                                          int max_changes,
                                          absl::Duration wait) override {
    return inner_->ReadChanges(ns, fingerprint, after, max_changes, wait);
  }
  absl::Status ReportLookups(
      absl::string_view ns, absl::string_view fingerprint,
      const std::vector<ReportedLookup>& lookups) override {
    return inner_->ReportLookups(ns, fingerprint, lookups);
  }

 protected:
  Base& inner() { return *inner_; }

 private:
  const std::unique_ptr<Base> inner_;
};

using ForwardingCache = Forwarding<Cache>;

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_FORWARDING_CACHE_H_
