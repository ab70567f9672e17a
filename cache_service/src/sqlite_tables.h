// The SQLite store's statements, one function each (internal): their SQL,
// parameter binding and row decoding. Schema in sqlite_schema.cc.
//
// None of these opens a transaction or checks that the namespace exists
// (except RequireNamespace itself); the caller does both.
#ifndef ACTIONCACHE_CACHE_SRC_SQLITE_TABLES_H_
#define ACTIONCACHE_CACHE_SRC_SQLITE_TABLES_H_

#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "sqlite_db.h"

namespace actioncache::cache::sqlite {

// ---- namespaces ----
// NOT_FOUND unless a namespace called `ns` exists.
absl::Status RequireNamespace(Db& db, const std::string& ns);
// Inserts a new namespace with zero counters.
absl::Status InsertNamespace(Db& db, const NamespaceInfo& info);
// Replaces the config; the creation time is the namespace's, not the
// config's, and is kept as it was, like the counters.
absl::Status UpdateNamespaceConfig(Db& db, const NamespaceInfo& info);
// Entries, outcomes and the checkpoint go with it by ON DELETE CASCADE.
absl::Status DeleteNamespace(Db& db, const std::string& name);
// Every namespace, by name.
absl::StatusOr<std::vector<StoredNamespace>> SelectNamespaces(Db& db);

// Counter updates. `next_entry_id` raises next_entry_id to at least that
// (0 leaves it).
absl::Status CountCommit(Db& db, const std::string& ns, int64_t added,
                         int64_t evicted, int64_t next_entry_id);
absl::Status CountOutcome(Db& db, const std::string& ns, int64_t aborts,
                          int64_t expired);
absl::Status CountEvictions(Db& db, const std::string& ns, int64_t evictions);

// ---- entries ----
absl::Status InsertEntry(Db& db, const std::string& ns,
                         const StoredEntry& entry);
// Returns how many of `ids` existed (and were deleted).
absl::StatusOr<int64_t> DeleteEntries(Db& db, const std::string& ns,
                                      const std::vector<EntryId>& ids);
// Calls `fn` for every entry of `ns` in increasing id order.
absl::Status SelectEntries(Db& db, const std::string& ns,
                           const std::function<void(StoredEntry&&)>& fn);

// ---- episodes ----
// Inserts the outcome, or replaces the earlier one of the same episode.
absl::Status UpsertEpisode(Db& db, const std::string& ns,
                           const EpisodeRecord& rec);
// Outcomes of `ns` decided at or after `since`, by time then episode id.
absl::StatusOr<std::vector<EpisodeRecord>> SelectEpisodes(Db& db,
                                                          const std::string& ns,
                                                          absl::Time since);
// Outcomes decided before `before`, in every namespace.
absl::Status DeleteEpisodesBefore(Db& db, absl::Time before);

// ---- provenance (sqlite_provenance.cc) ----
// Adds one decided episode of `rec.robot_id` to the robot's counters:
// a commit with its entries, an abort or an expiry; and its steps, hits.
absl::Status CountRobotOutcome(Db& db, const std::string& ns,
                               const EpisodeRecord& rec, int64_t committed);
// Ids and robots of the entries of `ns` matching `filter`, by id.
absl::StatusOr<std::vector<std::pair<EntryId, std::string>>> SelectMatching(
    Db& db, const std::string& ns, const PurgeFilter& filter);
// Counts `per_robot` purged entries for each robot, and their sum for `ns`.
absl::Status CountPurge(Db& db, const std::string& ns,
                        const std::map<std::string, int64_t>& per_robot);
// NOT_FOUND if `ns` has no entry `id`.
absl::StatusOr<EntryProvenance> SelectProvenance(Db& db, const std::string& ns,
                                                 EntryId id);
absl::StatusOr<std::vector<RobotStats>> SelectRobotStats(Db& db,
                                                         const std::string& ns);

// ---- checkpoints ----
absl::Status UpsertCheckpoint(Db& db, const std::string& ns,
                              const std::string& blob);
// NOT_FOUND if none was saved.
absl::StatusOr<std::string> SelectCheckpoint(Db& db, const std::string& ns);

}  // namespace actioncache::cache::sqlite

#endif  // ACTIONCACHE_CACHE_SRC_SQLITE_TABLES_H_
