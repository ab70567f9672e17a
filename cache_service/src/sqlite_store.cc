// SQLite implementation of Store (see store.h for the contract). The
// on-disk format is described in sqlite_schema.h; the statements are in
// sqlite_tables.cc.

#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "actioncache/common/status_macros.h"
#include "crash_points.h"
#include "sqlite_codec.h"
#include "sqlite_db.h"
#include "sqlite_schema.h"
#include "sqlite_tables.h"

namespace actioncache::cache {
namespace {

using sqlite::Transaction;
using sqlite::TxMode;

// Store over one SQLite connection.
//
// Thread-safety: safe to call from any thread. The single sqlite3
// connection and its statement cache are guarded by mu_, so calls run one
// at a time; every public method takes mu_ for its whole duration,
// including the callbacks of ForEachEntry, which therefore must not call
// back into the store (nor throw). Each mutating method is one
// BEGIN IMMEDIATE ... COMMIT transaction (ROLLBACK on any error), so it is
// all-or-nothing and, once it returns OK, on stable storage as far as
// SqliteStoreOptions::sync_full promises.
class SqliteStore final : public Store {
 public:
  SqliteStore(std::unique_ptr<sqlite::Db> db, std::string path)
      : db_(std::move(db)), path_(std::move(path)) {}

  absl::Status CreateNamespace(const NamespaceInfo& info) override;
  absl::Status UpdateNamespace(const NamespaceInfo& info) override;
  absl::Status DropNamespace(const std::string& name) override;
  absl::StatusOr<std::vector<StoredNamespace>> LoadNamespaces() override;
  absl::Status ApplyCommit(const std::string& ns, const EpisodeRecord& outcome,
                           const std::vector<StoredEntry>& added,
                           const std::vector<EntryId>& evicted) override;
  absl::Status RecordOutcome(const std::string& ns,
                             const EpisodeRecord& outcome) override;
  absl::Status EvictEntries(const std::string& ns,
                            const std::vector<EntryId>& ids) override;
  absl::Status ForEachEntry(
      const std::string& ns,
      const std::function<void(StoredEntry&&)>& fn) override;
  absl::StatusOr<std::vector<EntryId>> PurgeEntries(
      const std::string& ns, const PurgeFilter& filter) override;
  absl::StatusOr<EntryProvenance> LoadProvenance(const std::string& ns,
                                                 EntryId id) override;
  absl::StatusOr<std::vector<RobotStats>> LoadRobotStats(
      const std::string& ns) override;
  absl::StatusOr<std::vector<EpisodeRecord>> LoadOutcomes(
      const std::string& ns, absl::Time since) override;
  absl::Status PruneOutcomes(absl::Time before) override;
  absl::Status SaveCheckpoint(const std::string& ns,
                              const std::string& blob) override;
  absl::StatusOr<std::string> LoadCheckpoint(const std::string& ns) override;

 private:
  // Write transactions are IMMEDIATE; read transactions are DEFERRED.
  absl::StatusOr<Transaction> BeginWrite() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return Transaction::Begin(*db_, TxMode::kImmediate);
  }
  absl::StatusOr<Transaction> BeginRead() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return Transaction::Begin(*db_, TxMode::kDeferred);
  }

  // The bodies of the transactions of the public methods of the same name.
  absl::Status CreateNamespaceLocked(const NamespaceInfo& info)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status UpdateNamespaceLocked(const NamespaceInfo& info)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status DropNamespaceLocked(const std::string& name)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status ApplyCommitLocked(const std::string& ns,
                                 const EpisodeRecord& outcome,
                                 const std::vector<StoredEntry>& added,
                                 const std::vector<EntryId>& evicted)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status RecordOutcomeLocked(const std::string& ns,
                                   const EpisodeRecord& outcome)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status EvictEntriesLocked(const std::string& ns,
                                  const std::vector<EntryId>& ids)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<std::vector<EntryId>> PurgeEntriesLocked(
      const std::string& ns, const PurgeFilter& filter)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status ForEachEntryLocked(const std::string& ns,
                                  const std::function<void(StoredEntry&&)>& fn)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<std::vector<EpisodeRecord>> LoadOutcomesLocked(
      const std::string& ns, absl::Time since)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status SaveCheckpointLocked(const std::string& ns,
                                    const std::string& blob)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<std::string> LoadCheckpointLocked(const std::string& ns)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  // The namespace check every per-namespace method starts with.
  absl::Status RequireNamespace(const std::string& ns)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return sqlite::RequireNamespace(*db_, ns);
  }

  absl::Mutex mu_;
  std::unique_ptr<sqlite::Db> db_ ABSL_GUARDED_BY(mu_);
  const std::string path_;  // for messages
};

// ---- Namespaces ------------------------------------------------------------

absl::Status SqliteStore::CreateNamespaceLocked(const NamespaceInfo& info) {
  absl::Status found = RequireNamespace(info.name);
  if (found.ok()) {
    return absl::AlreadyExistsError(absl::StrCat("namespace ", info.name));
  }
  if (!absl::IsNotFound(found)) return found;
  return sqlite::InsertNamespace(*db_, info);
}

absl::Status SqliteStore::UpdateNamespaceLocked(const NamespaceInfo& info) {
  RETURN_IF_ERROR(RequireNamespace(info.name));
  return sqlite::UpdateNamespaceConfig(*db_, info);
}

absl::Status SqliteStore::DropNamespaceLocked(const std::string& name) {
  RETURN_IF_ERROR(RequireNamespace(name));
  return sqlite::DeleteNamespace(*db_, name);
}

absl::Status SqliteStore::CreateNamespace(const NamespaceInfo& info) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  return tx.Finish(CreateNamespaceLocked(info));
}

absl::Status SqliteStore::UpdateNamespace(const NamespaceInfo& info) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  return tx.Finish(UpdateNamespaceLocked(info));
}

absl::Status SqliteStore::DropNamespace(const std::string& name) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  return tx.Finish(DropNamespaceLocked(name));
}

absl::StatusOr<std::vector<StoredNamespace>> SqliteStore::LoadNamespaces() {
  absl::MutexLock lock(&mu_);
  // One statement, so already one consistent snapshot.
  return sqlite::SelectNamespaces(*db_);
}

// ---- Commits and outcomes --------------------------------------------------

absl::Status SqliteStore::ApplyCommitLocked(
    const std::string& ns, const EpisodeRecord& outcome,
    const std::vector<StoredEntry>& added,
    const std::vector<EntryId>& evicted) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  EntryId max_id = 0;
  for (const StoredEntry& entry : added) {
    RETURN_IF_ERROR(sqlite::InsertEntry(*db_, ns, entry));
    max_id = std::max(max_id, entry.id);
  }
  RETURN_IF_ERROR(sqlite::DeleteEntries(*db_, ns, evicted).status());
  RETURN_IF_ERROR(sqlite::UpsertEpisode(*db_, ns, outcome));
  RETURN_IF_ERROR(sqlite::CountRobotOutcome(
      *db_, ns, outcome, static_cast<int64_t>(added.size())));
  return sqlite::CountCommit(*db_, ns, static_cast<int64_t>(added.size()),
                             static_cast<int64_t>(evicted.size()),
                             max_id == 0 ? 0 : sqlite::ToSqlId(max_id + 1));
}

absl::Status SqliteStore::ApplyCommit(const std::string& ns,
                                      const EpisodeRecord& outcome,
                                      const std::vector<StoredEntry>& added,
                                      const std::vector<EntryId>& evicted) {
  if (outcome.state != EpisodeState::kCommitted) {
    return absl::InvalidArgumentError(
        "ApplyCommit records a committed outcome only");
  }
  RETURN_IF_ERROR(sqlite::CheckEntryIds(added));
  absl::MutexLock lock(&mu_);
  AC_CRASH_POINT("commit.before_write");
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  absl::Status written = ApplyCommitLocked(ns, outcome, added, evicted);
  if (written.ok()) AC_CRASH_POINT("commit.before_sync");
  RETURN_IF_ERROR(tx.Finish(std::move(written)));
  AC_CRASH_POINT("commit.after_sync");
  return absl::OkStatus();
}

absl::Status SqliteStore::RecordOutcomeLocked(const std::string& ns,
                                              const EpisodeRecord& outcome) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  RETURN_IF_ERROR(sqlite::UpsertEpisode(*db_, ns, outcome));
  RETURN_IF_ERROR(sqlite::CountRobotOutcome(*db_, ns, outcome, 0));
  const bool aborted = outcome.state == EpisodeState::kAborted;
  return sqlite::CountOutcome(*db_, ns, aborted ? 1 : 0, aborted ? 0 : 1);
}

absl::Status SqliteStore::RecordOutcome(const std::string& ns,
                                        const EpisodeRecord& outcome) {
  if (outcome.state != EpisodeState::kAborted &&
      outcome.state != EpisodeState::kExpired) {
    return absl::InvalidArgumentError(
        "RecordOutcome takes an aborted or expired outcome only");
  }
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  absl::Status written = RecordOutcomeLocked(ns, outcome);
  if (written.ok()) AC_CRASH_POINT("outcome.before_sync");
  RETURN_IF_ERROR(tx.Finish(std::move(written)));
  AC_CRASH_POINT("outcome.after_sync");
  return absl::OkStatus();
}

absl::Status SqliteStore::EvictEntriesLocked(const std::string& ns,
                                             const std::vector<EntryId>& ids) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  // Only rows that existed count: recovery may evict ids already gone.
  ASSIGN_OR_RETURN(const int64_t deleted, sqlite::DeleteEntries(*db_, ns, ids));
  return sqlite::CountEvictions(*db_, ns, deleted);
}

absl::Status SqliteStore::EvictEntries(const std::string& ns,
                                       const std::vector<EntryId>& ids) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  absl::Status written = EvictEntriesLocked(ns, ids);
  if (written.ok()) AC_CRASH_POINT("evict.before_sync");
  return tx.Finish(std::move(written));
}

// ---- Provenance and purges ------------------------------------------------

absl::StatusOr<std::vector<EntryId>> SqliteStore::PurgeEntriesLocked(
    const std::string& ns, const PurgeFilter& filter) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  ASSIGN_OR_RETURN(auto matching, sqlite::SelectMatching(*db_, ns, filter));
  std::vector<EntryId> ids;
  std::map<std::string, int64_t> per_robot;
  for (const auto& [id, robot] : matching) {
    ids.push_back(id);
    ++per_robot[robot];
  }
  RETURN_IF_ERROR(sqlite::DeleteEntries(*db_, ns, ids).status());
  RETURN_IF_ERROR(sqlite::CountPurge(*db_, ns, per_robot));
  return ids;
}

absl::StatusOr<std::vector<EntryId>> SqliteStore::PurgeEntries(
    const std::string& ns, const PurgeFilter& filter) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  absl::StatusOr<std::vector<EntryId>> ids = PurgeEntriesLocked(ns, filter);
  if (ids.ok()) AC_CRASH_POINT("purge.before_sync");
  RETURN_IF_ERROR(tx.Finish(ids.status()));
  return ids;
}

absl::StatusOr<EntryProvenance> SqliteStore::LoadProvenance(
    const std::string& ns, EntryId id) {
  absl::MutexLock lock(&mu_);
  return sqlite::SelectProvenance(*db_, ns, id);
}

absl::StatusOr<std::vector<RobotStats>> SqliteStore::LoadRobotStats(
    const std::string& ns) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(RequireNamespace(ns));
  return sqlite::SelectRobotStats(*db_, ns);
}

absl::Status SqliteStore::PruneOutcomes(absl::Time before) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  return tx.Finish(sqlite::DeleteEpisodesBefore(*db_, before));
}

// ---- Reads -----------------------------------------------------------------

absl::Status SqliteStore::ForEachEntryLocked(
    const std::string& ns, const std::function<void(StoredEntry&&)>& fn) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  return sqlite::SelectEntries(*db_, ns, fn);
}

absl::Status SqliteStore::ForEachEntry(
    const std::string& ns, const std::function<void(StoredEntry&&)>& fn) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginRead());
  absl::Status read = tx.Finish(ForEachEntryLocked(ns, fn));
  if (!absl::IsDataLoss(read)) return read;
  return absl::DataLossError(absl::StrCat(
      "store file ", path_, " is corrupted: namespace '", ns, "', ",
      read.message(), ". Restore the file from a backup, or move it aside "
      "to start with an empty cache"));
}

absl::StatusOr<std::vector<EpisodeRecord>> SqliteStore::LoadOutcomesLocked(
    const std::string& ns, absl::Time since) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  return sqlite::SelectEpisodes(*db_, ns, since);
}

absl::StatusOr<std::vector<EpisodeRecord>> SqliteStore::LoadOutcomes(
    const std::string& ns, absl::Time since) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginRead());
  absl::StatusOr<std::vector<EpisodeRecord>> out =
      LoadOutcomesLocked(ns, since);
  RETURN_IF_ERROR(tx.Finish(out.status()));
  return out;
}

// ---- Checkpoints -----------------------------------------------------------

absl::Status SqliteStore::SaveCheckpointLocked(const std::string& ns,
                                               const std::string& blob) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  return sqlite::UpsertCheckpoint(*db_, ns, blob);
}

absl::Status SqliteStore::SaveCheckpoint(const std::string& ns,
                                         const std::string& blob) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginWrite());
  absl::Status written = SaveCheckpointLocked(ns, blob);
  if (written.ok()) AC_CRASH_POINT("checkpoint.before_sync");
  return tx.Finish(std::move(written));
}

absl::StatusOr<std::string> SqliteStore::LoadCheckpointLocked(
    const std::string& ns) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  return sqlite::SelectCheckpoint(*db_, ns);
}

absl::StatusOr<std::string> SqliteStore::LoadCheckpoint(const std::string& ns) {
  absl::MutexLock lock(&mu_);
  ASSIGN_OR_RETURN(Transaction tx, BeginRead());
  absl::StatusOr<std::string> out = LoadCheckpointLocked(ns);
  RETURN_IF_ERROR(tx.Finish(out.status()));
  return out;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const SqliteStoreOptions& options) {
  ASSIGN_OR_RETURN(std::unique_ptr<sqlite::Db> db,
                   sqlite::Db::Open(options.path));
  RETURN_IF_ERROR(sqlite::CheckIntegrity(*db, options.path));
  RETURN_IF_ERROR(sqlite::ConfigureConnection(*db, options));
  RETURN_IF_ERROR(sqlite::EnsureSchema(*db));
  return std::unique_ptr<Store>(std::make_unique<SqliteStore>(std::move(db), options.path));
}

}  // namespace actioncache::cache
