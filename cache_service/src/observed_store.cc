// A Store decorator that times every durable write (NewObservedStore).
#include <utility>

#include "actioncache/cache/store.h"

namespace actioncache::cache {
namespace {

// Thread-safety: as the wrapped store; the observer is called without locks.
class ObservedStore : public Store {
 public:
  ObservedStore(std::unique_ptr<Store> store, StoreObserver observer)
      : store_(std::move(store)), observer_(std::move(observer)) {}

  absl::Status CreateNamespace(const NamespaceInfo& info) override {
    return Timed(StoreWrite::kNamespace,
                 [&] { return store_->CreateNamespace(info); });
  }
  absl::Status UpdateNamespace(const NamespaceInfo& info) override {
    return Timed(StoreWrite::kNamespace,
                 [&] { return store_->UpdateNamespace(info); });
  }
  absl::Status DropNamespace(const std::string& name) override {
    return Timed(StoreWrite::kNamespace,
                 [&] { return store_->DropNamespace(name); });
  }
  absl::StatusOr<std::vector<StoredNamespace>> LoadNamespaces() override {
    return store_->LoadNamespaces();
  }
  absl::Status ApplyCommit(const std::string& ns, const EpisodeRecord& outcome,
                           const std::vector<StoredEntry>& added,
                           const std::vector<EntryId>& evicted) override {
    return Timed(StoreWrite::kCommit, [&] {
      return store_->ApplyCommit(ns, outcome, added, evicted);
    });
  }
  absl::Status RecordOutcome(const std::string& ns,
                             const EpisodeRecord& outcome) override {
    return Timed(StoreWrite::kOutcome,
                 [&] { return store_->RecordOutcome(ns, outcome); });
  }
  absl::Status EvictEntries(const std::string& ns,
                            const std::vector<EntryId>& ids) override {
    return Timed(StoreWrite::kEvict,
                 [&] { return store_->EvictEntries(ns, ids); });
  }
  absl::StatusOr<std::vector<EntryId>> PurgeEntries(
      const std::string& ns, const PurgeFilter& filter) override {
    const absl::Time start = absl::Now();
    auto purged = store_->PurgeEntries(ns, filter);
    observer_(StoreWrite::kPurge, absl::Now() - start, purged.ok());
    return purged;
  }
  absl::StatusOr<EntryProvenance> LoadProvenance(const std::string& ns,
                                                 EntryId id) override {
    return store_->LoadProvenance(ns, id);
  }
  absl::StatusOr<std::vector<RobotStats>> LoadRobotStats(
      const std::string& ns) override {
    return store_->LoadRobotStats(ns);
  }
  absl::Status ForEachEntry(
      const std::string& ns,
      const std::function<void(StoredEntry&&)>& fn) override {
    return store_->ForEachEntry(ns, fn);
  }
  absl::StatusOr<std::vector<EpisodeRecord>> LoadOutcomes(
      const std::string& ns, absl::Time since) override {
    return store_->LoadOutcomes(ns, since);
  }
  absl::Status PruneOutcomes(absl::Time before) override {
    return store_->PruneOutcomes(before);
  }
  absl::Status SaveCheckpoint(const std::string& ns,
                              const std::string& blob) override {
    return Timed(StoreWrite::kCheckpoint,
                 [&] { return store_->SaveCheckpoint(ns, blob); });
  }
  absl::StatusOr<std::string> LoadCheckpoint(const std::string& ns) override {
    return store_->LoadCheckpoint(ns);
  }

 private:
  template <typename Write>
  absl::Status Timed(StoreWrite write, Write&& fn) {
    const absl::Time start = absl::Now();
    absl::Status status = fn();
    observer_(write, absl::Now() - start, status.ok());
    return status;
  }

  const std::unique_ptr<Store> store_;
  const StoreObserver observer_;
};

}  // namespace

const char* StoreWriteName(StoreWrite write) {
  switch (write) {
    case StoreWrite::kCommit: return "commit";
    case StoreWrite::kOutcome: return "outcome";
    case StoreWrite::kEvict: return "evict";
    case StoreWrite::kPurge: return "purge";
    case StoreWrite::kCheckpoint: return "checkpoint";
    case StoreWrite::kNamespace: return "namespace";
  }
  return "unknown";
}

std::unique_ptr<Store> NewObservedStore(std::unique_ptr<Store> store,
                                        StoreObserver observer) {
  return std::make_unique<ObservedStore>(std::move(store), std::move(observer));
}

}  // namespace actioncache::cache
