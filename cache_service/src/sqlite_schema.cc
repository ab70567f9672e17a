#include "sqlite_schema.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "actioncache/cache/store.h"
#include "actioncache/common/status_macros.h"
#include "sqlite_codec.h"
#include "sqlite_db.h"

namespace actioncache::cache::sqlite {
namespace {

constexpr int kSchemaVersion = 3;

// Entries are a rowid table rather than WITHOUT ROWID: a row holds a few KB
// of key and value, and WITHOUT ROWID tables are only a win for rows much
// smaller than a page. The (namespace, id) primary key index serves the
// ordered scan and the deletes.
constexpr char kSchemaSql[] = R"sql(
CREATE TABLE IF NOT EXISTS namespaces (
  name TEXT PRIMARY KEY NOT NULL,
  fingerprint TEXT NOT NULL,
  key_dim INTEGER NOT NULL,
  value_shape TEXT NOT NULL,
  tau_levels BLOB NOT NULL,
  capacity INTEGER NOT NULL,
  policy TEXT NOT NULL,
  policy_seed INTEGER NOT NULL,
  default_t_hit REAL NOT NULL,
  read_only INTEGER NOT NULL,
  pending_ttl_ms INTEGER NOT NULL,
  max_episode_entries INTEGER NOT NULL,
  create_time_unix INTEGER NOT NULL,
  commits INTEGER NOT NULL DEFAULT 0,
  aborts INTEGER NOT NULL DEFAULT 0,
  expired INTEGER NOT NULL DEFAULT 0,
  evictions INTEGER NOT NULL DEFAULT 0,
  committed_entries_total INTEGER NOT NULL DEFAULT 0,
  next_entry_id INTEGER NOT NULL DEFAULT 1,
  purged INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS entries (
  namespace TEXT NOT NULL REFERENCES namespaces(name) ON DELETE CASCADE,
  id INTEGER NOT NULL,
  episode_id TEXT NOT NULL,
  step INTEGER NOT NULL,
  key BLOB NOT NULL,
  value BLOB NOT NULL,
  robot_id TEXT NOT NULL DEFAULT '',
  task TEXT NOT NULL DEFAULT '',
  fingerprint TEXT NOT NULL DEFAULT '',
  committed_at_ms INTEGER NOT NULL DEFAULT 0,
  checksum INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (namespace, id)
);
CREATE TABLE IF NOT EXISTS episodes (
  namespace TEXT NOT NULL REFERENCES namespaces(name) ON DELETE CASCADE,
  episode_id TEXT NOT NULL,
  state INTEGER NOT NULL,
  request_id TEXT NOT NULL,
  entry_ids BLOB NOT NULL,
  evicted INTEGER NOT NULL,
  discarded INTEGER NOT NULL,
  decided_at_ms INTEGER NOT NULL,
  PRIMARY KEY (namespace, episode_id)
);
CREATE INDEX IF NOT EXISTS episodes_by_decided_at ON episodes(decided_at_ms);
CREATE TABLE IF NOT EXISTS checkpoints (
  namespace TEXT PRIMARY KEY NOT NULL
      REFERENCES namespaces(name) ON DELETE CASCADE,
  blob BLOB NOT NULL
);
)sql";

// Version 2 added provenance: who committed each entry, when, under which
// key space, per-robot counters, and the indexes purges select by.
constexpr char kProvenanceSql[] = R"sql(
CREATE INDEX IF NOT EXISTS entries_by_robot ON entries(namespace, robot_id);
CREATE INDEX IF NOT EXISTS entries_by_episode ON entries(namespace, episode_id);
CREATE INDEX IF NOT EXISTS entries_by_commit_time
  ON entries(namespace, committed_at_ms);
CREATE TABLE IF NOT EXISTS robots (
  namespace TEXT NOT NULL REFERENCES namespaces(name) ON DELETE CASCADE,
  robot_id TEXT NOT NULL,
  commits INTEGER NOT NULL DEFAULT 0,
  aborts INTEGER NOT NULL DEFAULT 0,
  expired INTEGER NOT NULL DEFAULT 0,
  committed_entries INTEGER NOT NULL DEFAULT 0,
  purged INTEGER NOT NULL DEFAULT 0,
  steps INTEGER NOT NULL DEFAULT 0,
  hits INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (namespace, robot_id)
);
)sql";

// Version 1 to 2, in the transaction that checks the version: entries
// committed before it keep an empty robot and task, their namespace's
// fingerprint, and their episode's decision time if it is still known.
constexpr char kMigrateV1Sql[] = R"sql(
ALTER TABLE namespaces ADD COLUMN purged INTEGER NOT NULL DEFAULT 0;
ALTER TABLE entries ADD COLUMN robot_id TEXT NOT NULL DEFAULT '';
ALTER TABLE entries ADD COLUMN task TEXT NOT NULL DEFAULT '';
ALTER TABLE entries ADD COLUMN fingerprint TEXT NOT NULL DEFAULT '';
ALTER TABLE entries ADD COLUMN committed_at_ms INTEGER NOT NULL DEFAULT 0;
UPDATE entries SET
  fingerprint = (SELECT n.fingerprint FROM namespaces n
                 WHERE n.name = entries.namespace),
  committed_at_ms = COALESCE(
      (SELECT e.decided_at_ms FROM episodes e
       WHERE e.namespace = entries.namespace
         AND e.episode_id = entries.episode_id), 0);
)sql";

// Version 2 to 3 adds each entry's checksum (sqlite_codec.h), computed
// here for the rows already in the file.
constexpr char kAddChecksumSql[] =
    "ALTER TABLE entries ADD COLUMN checksum INTEGER NOT NULL DEFAULT 0";
constexpr char kSelectForChecksum[] =
    "SELECT rowid, id, step, episode_id, key, value FROM entries";
constexpr char kSetChecksum[] =
    "UPDATE entries SET checksum = ?1 WHERE rowid = ?2";

absl::Status MigrateV2(Db& db) {
  RETURN_IF_ERROR(db.Exec(kAddChecksumSql));
  std::vector<std::pair<int64_t, uint32_t>> sums;  // rowid, checksum
  {
    ASSIGN_OR_RETURN(Statement rows, db.Prepare(kSelectForChecksum));
    for (;;) {
      ASSIGN_OR_RETURN(const bool more, rows.Step());
      if (!more) break;
      sums.emplace_back(
          rows.ColumnInt(0),
          EntryChecksum(static_cast<EntryId>(rows.ColumnInt(1)),
                        rows.ColumnInt(2), rows.ColumnText(3),
                        rows.ColumnBlob(4), rows.ColumnBlob(5)));
    }
  }
  for (const auto& [rowid, sum] : sums) {  // not while the SELECT runs
    ASSIGN_OR_RETURN(Statement update, db.Prepare(kSetChecksum));
    RETURN_IF_ERROR(update.Int(sum).Int(rowid).Run());
  }
  return absl::OkStatus();
}

// WAL lets a commit be one sequential append (one fsync) instead of the
// rollback journal's several, and keeps readers off the writer's lock.
absl::Status EnableWal(Db& db, const std::string& path) {
  ASSIGN_OR_RETURN(std::string mode, db.QueryText("PRAGMA journal_mode=WAL"));
  // An in-memory database has nothing to journal and reports "memory".
  if (path == ":memory:" || mode == "wal") return absl::OkStatus();
  // Silently staying in another mode would break the durability and
  // performance assumptions above (e.g. a file system without shared
  // memory support), so refuse instead.
  return absl::InternalError(absl::StrCat("sqlite: journal_mode is '", mode,
                                          "' instead of 'wal' for ", path));
}

absl::Status EnableForeignKeys(Db& db) {
  RETURN_IF_ERROR(db.Exec("PRAGMA foreign_keys=ON"));
  // DropNamespace relies on ON DELETE CASCADE; a build without foreign key
  // support ignores the pragma, which would leave orphaned rows.
  ASSIGN_OR_RETURN(std::string fk, db.QueryText("PRAGMA foreign_keys"));
  if (fk != "1") {
    return absl::InternalError("sqlite: foreign keys cannot be enabled");
  }
  return absl::OkStatus();
}

absl::StatusOr<int> SchemaVersion(Db& db) {
  ASSIGN_OR_RETURN(std::string text, db.QueryText("PRAGMA user_version"));
  int version = 0;
  if (!absl::SimpleAtoi(text, &version)) {
    return absl::InternalError(
        absl::StrCat("sqlite: user_version '", text, "' is not a number"));
  }
  return version;
}

absl::Status CreateSchema(Db& db) {
  // The schema and its version are created in one transaction, so version
  // 0 with tables in the file means some other program's database.
  ASSIGN_OR_RETURN(std::string objects,
                   db.QueryText("SELECT count(*) FROM sqlite_master"));
  if (objects != "0") {
    return absl::FailedPreconditionError(
        "file is an SQLite database without a store schema version");
  }
  RETURN_IF_ERROR(db.Exec(kSchemaSql));
  RETURN_IF_ERROR(db.Exec(kProvenanceSql));
  return db.Exec(absl::StrCat("PRAGMA user_version=", kSchemaVersion).c_str());
}

absl::Status CreateOrCheckSchema(Db& db) {
  // Checked inside the write transaction so two processes opening a new
  // file cannot both create the schema.
  ASSIGN_OR_RETURN(const int version, SchemaVersion(db));
  if (version == kSchemaVersion) return absl::OkStatus();
  if (version == 1 || version == 2) {
    if (version == 1) {
      RETURN_IF_ERROR(db.Exec(kMigrateV1Sql));
      RETURN_IF_ERROR(db.Exec(kProvenanceSql));
    }
    RETURN_IF_ERROR(MigrateV2(db));
    return db.Exec(absl::StrCat("PRAGMA user_version=", kSchemaVersion).c_str());
  }
  if (version != 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("store schema version ", version, " is not supported (",
                     "this build reads version ", kSchemaVersion, ")"));
  }
  return CreateSchema(db);
}

}  // namespace

absl::Status ConfigureConnection(Db& db, const SqliteStoreOptions& options) {
  // First, so that switching to WAL and creating the schema also wait for
  // another connection's lock instead of failing at once.
  RETURN_IF_ERROR(db.SetBusyTimeout(options.busy_timeout));
  RETURN_IF_ERROR(EnableWal(db, options.path));
  RETURN_IF_ERROR(db.Exec(options.sync_full ? "PRAGMA synchronous=FULL"
                                            : "PRAGMA synchronous=NORMAL"));
  return EnableForeignKeys(db);
}

absl::Status EnsureSchema(Db& db) {
  ASSIGN_OR_RETURN(Transaction tx, Transaction::Begin(db, TxMode::kImmediate));
  return tx.Finish(CreateOrCheckSchema(db));
}

absl::Status CheckIntegrity(Db& db, const std::string& path) {
  // quick_check walks every page and b-tree (not the index contents):
  // O(file size), once at start-up, before recovery reads the entries.
  absl::StatusOr<std::string> verdict = db.QueryText("PRAGMA quick_check");
  if (verdict.ok() && *verdict == "ok") return absl::OkStatus();
  return absl::DataLossError(absl::StrCat(
      "store file ", path, " is corrupted (",
      verdict.ok() ? *verdict : verdict.status().ToString(),
      "); nothing was served from it. Restore it from a backup, or move it "
      "aside to start with an empty cache"));
}

}  // namespace actioncache::cache::sqlite
