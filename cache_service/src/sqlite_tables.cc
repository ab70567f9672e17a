#include "sqlite_tables.h"

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/casts.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "actioncache/common/status_macros.h"
#include "sqlite_codec.h"
#include "sqlite_db.h"

namespace actioncache::cache::sqlite {
namespace {

// Column order shared by every SELECT of a namespace row (ReadNamespace).
constexpr char kSelectNamespaces[] =
    "SELECT name, fingerprint, key_dim, value_shape, tau_levels, capacity, "
    "policy, policy_seed, default_t_hit, read_only, pending_ttl_ms, "
    "max_episode_entries, create_time_unix, commits, aborts, expired, "
    "evictions, committed_entries_total, next_entry_id, purged FROM namespaces "
    "ORDER BY name";
// Parameters: ?1 name, ?2..?12 the config (BindConfig), ?13 create time.
constexpr char kInsertNamespace[] =
    "INSERT INTO namespaces (name, fingerprint, key_dim, value_shape, "
    "tau_levels, capacity, policy, policy_seed, default_t_hit, read_only, "
    "pending_ttl_ms, max_episode_entries, create_time_unix) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)";
constexpr char kUpdateNamespace[] =
    "UPDATE namespaces SET fingerprint = ?2, key_dim = ?3, value_shape = ?4, "
    "tau_levels = ?5, capacity = ?6, policy = ?7, policy_seed = ?8, "
    "default_t_hit = ?9, read_only = ?10, pending_ttl_ms = ?11, "
    "max_episode_entries = ?12 WHERE name = ?1";
constexpr char kDeleteNamespace[] = "DELETE FROM namespaces WHERE name = ?1";
constexpr char kNamespaceExists[] = "SELECT 1 FROM namespaces WHERE name = ?1";

// ?4 is one past the largest added id, or 0 when nothing was added.
constexpr char kCountCommit[] =
    "UPDATE namespaces SET commits = commits + 1, "
    "committed_entries_total = committed_entries_total + ?2, "
    "evictions = evictions + ?3, next_entry_id = max(next_entry_id, ?4) "
    "WHERE name = ?1";
constexpr char kCountOutcome[] =
    "UPDATE namespaces SET aborts = aborts + ?2, expired = expired + ?3 "
    "WHERE name = ?1";
constexpr char kCountEvictions[] =
    "UPDATE namespaces SET evictions = evictions + ?2 WHERE name = ?1";

constexpr char kInsertEntry[] =
    "INSERT INTO entries (namespace, id, episode_id, step, key, value, "
    "robot_id, task, fingerprint, committed_at_ms, checksum) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)";
constexpr char kDeleteEntry[] =
    "DELETE FROM entries WHERE namespace = ?1 AND id = ?2";
constexpr char kSelectEntries[] =
    "SELECT id, episode_id, step, key, value, checksum FROM entries "
    "WHERE namespace = ?1 ORDER BY id";

constexpr char kUpsertEpisode[] =
    "INSERT INTO episodes (namespace, episode_id, state, request_id, "
    "entry_ids, evicted, discarded, decided_at_ms) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) "
    "ON CONFLICT (namespace, episode_id) DO UPDATE SET "
    "state = excluded.state, request_id = excluded.request_id, "
    "entry_ids = excluded.entry_ids, evicted = excluded.evicted, "
    "discarded = excluded.discarded, decided_at_ms = excluded.decided_at_ms";
constexpr char kSelectEpisodes[] =
    "SELECT episode_id, state, request_id, entry_ids, evicted, discarded, "
    "decided_at_ms FROM episodes WHERE namespace = ?1 AND decided_at_ms >= ?2 "
    "ORDER BY decided_at_ms, episode_id";
constexpr char kPruneEpisodes[] =
    "DELETE FROM episodes WHERE decided_at_ms < ?1";

constexpr char kUpsertCheckpoint[] =
    "INSERT INTO checkpoints (namespace, blob) VALUES (?1, ?2) "
    "ON CONFLICT (namespace) DO UPDATE SET blob = excluded.blob";
constexpr char kSelectCheckpoint[] =
    "SELECT blob FROM checkpoints WHERE namespace = ?1";

// ---- Row <-> struct --------------------------------------------------------

// Binds the eleven config columns, in kInsertNamespace / kUpdateNamespace
// parameter order.
Statement& BindConfig(Statement& stmt, const NamespaceConfig& config) {
  return stmt.Text(config.key_space_fingerprint)
      .Int(config.key_dim)
      .Text(EncodeShape(config.value_shape))
      .Blob(EncodeArray(config.tau_levels))
      .Int(config.capacity)
      .Text(PolicyName(config.policy))
      .Int(absl::bit_cast<int64_t>(config.policy_seed))
      .Real(config.default_t_hit)  // float -> double is exact
      .Int(config.read_only ? 1 : 0)
      .Int(absl::ToInt64Milliseconds(config.pending_ttl))
      .Int(config.max_episode_entries);
}

// Reads the config from columns 1..11 of a kSelectNamespaces row.
absl::StatusOr<NamespaceConfig> ReadConfig(const Statement& row) {
  NamespaceConfig config;
  config.key_space_fingerprint = row.ColumnText(1);
  config.key_dim = static_cast<int>(row.ColumnInt(2));
  ASSIGN_OR_RETURN(config.value_shape, DecodeShape(row.ColumnText(3)));
  ASSIGN_OR_RETURN(config.tau_levels,
                   DecodeArray<float>(row.ColumnBlob(4), "tau_levels"));
  config.capacity = row.ColumnInt(5);
  ASSIGN_OR_RETURN(config.policy, DecodePolicy(row.ColumnText(6)));
  config.policy_seed = absl::bit_cast<uint64_t>(row.ColumnInt(7));
  config.default_t_hit = static_cast<float>(row.ColumnReal(8));
  config.read_only = row.ColumnInt(9) != 0;
  config.pending_ttl = absl::Milliseconds(row.ColumnInt(10));
  config.max_episode_entries = static_cast<int>(row.ColumnInt(11));
  return config;
}

absl::StatusOr<StoredNamespace> ReadNamespace(const Statement& row) {
  StoredNamespace ns;
  ns.info.name = row.ColumnText(0);
  ASSIGN_OR_RETURN(ns.info.config, ReadConfig(row));
  ns.info.create_time_unix = row.ColumnInt(12);
  ns.counters.commits = row.ColumnInt(13);
  ns.counters.aborts = row.ColumnInt(14);
  ns.counters.expired = row.ColumnInt(15);
  ns.counters.evictions = row.ColumnInt(16);
  ns.counters.committed_entries_total = row.ColumnInt(17);
  ns.counters.next_entry_id = static_cast<EntryId>(row.ColumnInt(18));
  ns.counters.purged = row.ColumnInt(19);
  return ns;
}

absl::StatusOr<StoredEntry> ReadEntry(const Statement& row) {
  StoredEntry entry;
  entry.id = static_cast<EntryId>(row.ColumnInt(0));
  entry.episode_id = row.ColumnText(1);
  entry.step = row.ColumnInt(2);
  ASSIGN_OR_RETURN(entry.key, DecodeArray<float>(row.ColumnBlob(3), "key"));
  ASSIGN_OR_RETURN(entry.value, DecodeArray<float>(row.ColumnBlob(4), "value"));
  const uint32_t stored = static_cast<uint32_t>(row.ColumnInt(5));
  if (EntryChecksum(entry) != stored) {
    return absl::DataLossError(absl::StrCat(
        "entry ", entry.id, " (episode '", entry.episode_id, "', step ",
        entry.step, ") fails its checksum: its stored bytes changed after "
        "they were written"));
  }
  return entry;
}

absl::StatusOr<EpisodeRecord> ReadEpisode(const Statement& row) {
  EpisodeRecord record;
  record.episode_id = row.ColumnText(0);
  ASSIGN_OR_RETURN(record.state, DecodeState(row.ColumnInt(1)));
  record.request_id = row.ColumnText(2);
  ASSIGN_OR_RETURN(record.entry_ids,
                   DecodeArray<EntryId>(row.ColumnBlob(3), "entry_ids"));
  record.evicted = row.ColumnInt(4);
  record.discarded = row.ColumnInt(5);
  record.decided_at = absl::FromUnixMillis(row.ColumnInt(6));
  return record;
}

// Steps `stmt` to its end, decoding each row with `read` and handing it to
// `sink`; stops at the first error.
template <typename T, typename Sink>
absl::Status ForEachRow(Statement& stmt,
                        absl::StatusOr<T> (*read)(const Statement&),
                        Sink&& sink) {
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return absl::OkStatus();
    ASSIGN_OR_RETURN(T value, read(stmt));
    sink(std::move(value));
  }
}

template <typename T>
absl::StatusOr<std::vector<T>> ReadAll(
    Statement& stmt, absl::StatusOr<T> (*read)(const Statement&)) {
  std::vector<T> out;
  RETURN_IF_ERROR(ForEachRow(
      stmt, read, [&out](T&& value) { out.push_back(std::move(value)); }));
  return out;
}

}  // namespace

// ---- namespaces ------------------------------------------------------------

absl::Status RequireNamespace(Db& db, const std::string& ns) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kNamespaceExists));
  ASSIGN_OR_RETURN(const bool found, stmt.Text(ns).Step());
  if (!found) return absl::NotFoundError(absl::StrCat("namespace ", ns));
  return absl::OkStatus();
}

absl::Status InsertNamespace(Db& db, const NamespaceInfo& info) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kInsertNamespace));
  return BindConfig(stmt.Text(info.name), info.config)
      .Int(info.create_time_unix)
      .Run();
}

absl::Status UpdateNamespaceConfig(Db& db, const NamespaceInfo& info) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kUpdateNamespace));
  return BindConfig(stmt.Text(info.name), info.config).Run();
}

absl::Status DeleteNamespace(Db& db, const std::string& name) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kDeleteNamespace));
  return stmt.Text(name).Run();
}

absl::StatusOr<std::vector<StoredNamespace>> SelectNamespaces(Db& db) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectNamespaces));
  return ReadAll(stmt, &ReadNamespace);
}

absl::Status CountCommit(Db& db, const std::string& ns, int64_t added,
                         int64_t evicted, int64_t next_entry_id) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountCommit));
  return stmt.Text(ns).Int(added).Int(evicted).Int(next_entry_id).Run();
}

absl::Status CountOutcome(Db& db, const std::string& ns, int64_t aborts,
                          int64_t expired) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountOutcome));
  return stmt.Text(ns).Int(aborts).Int(expired).Run();
}

absl::Status CountEvictions(Db& db, const std::string& ns, int64_t evictions) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountEvictions));
  return stmt.Text(ns).Int(evictions).Run();
}

// ---- entries ---------------------------------------------------------------

absl::Status InsertEntry(Db& db, const std::string& ns,
                         const StoredEntry& entry) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kInsertEntry));
  return stmt.Text(ns)
      .Int(ToSqlId(entry.id))
      .Text(entry.episode_id)
      .Int(entry.step)
      .Blob(EncodeArray(entry.key))
      .Blob(EncodeArray(entry.value))
      .Text(entry.robot_id)
      .Text(entry.task)
      .Text(entry.key_space_fingerprint)
      .Int(absl::ToUnixMillis(entry.committed_at))
      .Int(EntryChecksum(entry))
      .Run();
}

absl::StatusOr<int64_t> DeleteEntries(Db& db, const std::string& ns,
                                      const std::vector<EntryId>& ids) {
  int64_t deleted = 0;
  for (EntryId id : ids) {
    ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kDeleteEntry));
    RETURN_IF_ERROR(stmt.Text(ns).Int(ToSqlId(id)).Run());
    deleted += stmt.Changes();
  }
  return deleted;
}

absl::Status SelectEntries(Db& db, const std::string& ns,
                           const std::function<void(StoredEntry&&)>& fn) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectEntries));
  stmt.Text(ns);
  return ForEachRow(stmt, &ReadEntry, fn);
}

// ---- episodes --------------------------------------------------------------

absl::Status UpsertEpisode(Db& db, const std::string& ns,
                           const EpisodeRecord& rec) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kUpsertEpisode));
  return stmt.Text(ns)
      .Text(rec.episode_id)
      .Int(EncodeState(rec.state))
      .Text(rec.request_id)
      .Blob(EncodeArray(rec.entry_ids))
      .Int(rec.evicted)
      .Int(rec.discarded)
      .Int(absl::ToUnixMillis(rec.decided_at))
      .Run();
}

absl::StatusOr<std::vector<EpisodeRecord>> SelectEpisodes(Db& db,
                                                          const std::string& ns,
                                                          absl::Time since) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectEpisodes));
  stmt.Text(ns).Int(absl::ToUnixMillis(since));
  return ReadAll(stmt, &ReadEpisode);
}

absl::Status DeleteEpisodesBefore(Db& db, absl::Time before) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kPruneEpisodes));
  return stmt.Int(absl::ToUnixMillis(before)).Run();
}

// ---- checkpoints -----------------------------------------------------------

absl::Status UpsertCheckpoint(Db& db, const std::string& ns,
                              const std::string& blob) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kUpsertCheckpoint));
  return stmt.Text(ns).Blob(blob).Run();
}

absl::StatusOr<std::string> SelectCheckpoint(Db& db, const std::string& ns) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectCheckpoint));
  ASSIGN_OR_RETURN(const bool row, stmt.Text(ns).Step());
  if (!row) return absl::NotFoundError(absl::StrCat("no checkpoint for ", ns));
  return std::string(stmt.ColumnBlob(0));
}

}  // namespace actioncache::cache::sqlite
