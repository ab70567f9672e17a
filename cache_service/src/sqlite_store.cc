// SQLite implementation of Store (see store.h for the contract).
//
// On-disk format, schema version 1 (PRAGMA user_version):
//   namespaces   one row per namespace: its config and DurableCounters.
//   entries      committed entries; key / value are raw float32 BLOBs.
//   episodes     decided episode outcomes; entry_ids is a raw uint64 BLOB.
//   checkpoints  one opaque policy checkpoint per namespace.
// BLOBs hold little-endian values (the only hosts this builds for), so a
// float read back is bit-identical to the one written. Times are Unix
// milliseconds; durations are milliseconds.

#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/casts.h"
#include "absl/base/config.h"
#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "actioncache/common/status_macros.h"
#include "spdlog/spdlog.h"

// BLOB columns are written with memcpy of host values; on a big-endian host
// the files would not match the documented little-endian format.
#if !defined(ABSL_IS_LITTLE_ENDIAN)
#error "sqlite_store.cc assumes a little-endian host"
#endif

namespace actioncache::cache {
namespace {

constexpr int kSchemaVersion = 1;

// Ids are stored as SQLite INTEGER (int64). Keeping them below INT64_MAX
// keeps ORDER BY id equal to unsigned order and lets "max id + 1" fit.
constexpr EntryId kMaxEntryId =
    static_cast<EntryId>(std::numeric_limits<int64_t>::max()) - 1;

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
  next_entry_id INTEGER NOT NULL DEFAULT 1
);
CREATE TABLE IF NOT EXISTS entries (
  namespace TEXT NOT NULL REFERENCES namespaces(name) ON DELETE CASCADE,
  id INTEGER NOT NULL,
  episode_id TEXT NOT NULL,
  step INTEGER NOT NULL,
  key BLOB NOT NULL,
  value BLOB NOT NULL,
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

// Column order shared by every SELECT of a namespace row (ReadNamespace).
constexpr char kSelectNamespaces[] =
    "SELECT name, fingerprint, key_dim, value_shape, tau_levels, capacity, "
    "policy, policy_seed, default_t_hit, read_only, pending_ttl_ms, "
    "max_episode_entries, create_time_unix, commits, aborts, expired, "
    "evictions, committed_entries_total, next_entry_id FROM namespaces "
    "ORDER BY name";
// Parameters: ?1 name, ?2..?12 the config (BindConfig), ?13 create time.
constexpr char kInsertNamespace[] =
    "INSERT INTO namespaces (name, fingerprint, key_dim, value_shape, "
    "tau_levels, capacity, policy, policy_seed, default_t_hit, read_only, "
    "pending_ttl_ms, max_episode_entries, create_time_unix) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)";
// The creation time is the namespace's, not the config's: kept as it was.
constexpr char kUpdateNamespace[] =
    "UPDATE namespaces SET fingerprint = ?2, key_dim = ?3, value_shape = ?4, "
    "tau_levels = ?5, capacity = ?6, policy = ?7, policy_seed = ?8, "
    "default_t_hit = ?9, read_only = ?10, pending_ttl_ms = ?11, "
    "max_episode_entries = ?12 WHERE name = ?1";
// Entries, outcomes and the checkpoint go by ON DELETE CASCADE.
constexpr char kDeleteNamespace[] = "DELETE FROM namespaces WHERE name = ?1";
constexpr char kNamespaceExists[] = "SELECT 1 FROM namespaces WHERE name = ?1";

constexpr char kInsertEntry[] =
    "INSERT INTO entries (namespace, id, episode_id, step, key, value) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
constexpr char kDeleteEntry[] =
    "DELETE FROM entries WHERE namespace = ?1 AND id = ?2";
constexpr char kSelectEntries[] =
    "SELECT id, episode_id, step, key, value FROM entries "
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

constexpr char kUpsertCheckpoint[] =
    "INSERT INTO checkpoints (namespace, blob) VALUES (?1, ?2) "
    "ON CONFLICT (namespace) DO UPDATE SET blob = excluded.blob";
constexpr char kSelectCheckpoint[] =
    "SELECT blob FROM checkpoints WHERE namespace = ?1";

absl::Status SqliteError(sqlite3* db, absl::string_view what) {
  return absl::InternalError(absl::StrCat("sqlite: ", what, ": ",
                                          sqlite3_errmsg(db), " (code ",
                                          sqlite3_extended_errcode(db), ")"));
}

// A prepared statement lent out of StatementCache for one use. Parameters
// bind in call order (?1, ?2, ...). The destructor resets the statement so
// it ends its implicit read transaction and is ready for the next use.
// Only one Statement may borrow a given SQL text at a time, which holds
// because no store operation nests two uses of the same statement.
class Statement {
 public:
  explicit Statement(sqlite3_stmt* stmt) : stmt_(stmt) {}
  Statement(Statement&& other) noexcept
      : stmt_(std::exchange(other.stmt_, nullptr)),
        next_param_(other.next_param_),
        bind_rc_(other.bind_rc_) {}
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& operator=(Statement&&) = delete;
  ~Statement() {
    if (stmt_ == nullptr) return;
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  Statement& Int(int64_t v) {
    return Check(sqlite3_bind_int64(stmt_, next_param_++, v));
  }
  Statement& Real(double v) {
    return Check(sqlite3_bind_double(stmt_, next_param_++, v));
  }
  Statement& Text(absl::string_view v) {
    return Check(sqlite3_bind_text64(stmt_, next_param_++, v.data(), v.size(),
                                     SQLITE_TRANSIENT, SQLITE_UTF8));
  }
  Statement& Blob(const void* data, size_t size);

  // True while a row is available, false once the statement is done.
  absl::StatusOr<bool> Step();
  // Runs a statement that returns no rows.
  absl::Status Run();
  // Rows changed by the last Run (INSERT / UPDATE / DELETE).
  int64_t Changes() const { return sqlite3_changes(db()); }

  int64_t ColumnInt(int col) const { return sqlite3_column_int64(stmt_, col); }
  double ColumnReal(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string ColumnText(int col) const;
  absl::string_view ColumnBlob(int col) const;

 private:
  sqlite3* db() const { return sqlite3_db_handle(stmt_); }
  // Keeps the first bind failure; Step reports it.
  Statement& Check(int rc) {
    if (bind_rc_ == SQLITE_OK) bind_rc_ = rc;
    return *this;
  }

  sqlite3_stmt* stmt_;
  int next_param_ = 1;
  int bind_rc_ = SQLITE_OK;
};

Statement& Statement::Blob(const void* data, size_t size) {
  // sqlite3_bind_blob turns a null pointer (an empty vector's data()) into
  // SQL NULL, which the NOT NULL columns reject; bind an empty BLOB instead.
  if (size == 0) return Check(sqlite3_bind_zeroblob(stmt_, next_param_++, 0));
  // TRANSIENT (a copy) so callers may bind temporaries; the copy is small
  // next to the page writes the row causes anyway.
  return Check(
      sqlite3_bind_blob64(stmt_, next_param_++, data, size, SQLITE_TRANSIENT));
}

absl::StatusOr<bool> Statement::Step() {
  if (bind_rc_ != SQLITE_OK) {
    return absl::InternalError(absl::StrCat("sqlite: bind for '",
                                            sqlite3_sql(stmt_),
                                            "': ", sqlite3_errstr(bind_rc_)));
  }
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteError(db(), sqlite3_sql(stmt_));
}

absl::Status Statement::Run() {
  ASSIGN_OR_RETURN(const bool row, Step());
  if (row) {
    return absl::InternalError(
        absl::StrCat("sqlite: unexpected row from '", sqlite3_sql(stmt_), "'"));
  }
  return absl::OkStatus();
}

std::string Statement::ColumnText(int col) const {
  const auto* text =
      reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  // The byte count must be read after the text pointer (conversion order).
  const int size = sqlite3_column_bytes(stmt_, col);
  return text == nullptr ? std::string() : std::string(text, size);
}

absl::string_view Statement::ColumnBlob(int col) const {
  const void* blob = sqlite3_column_blob(stmt_, col);
  const int size = sqlite3_column_bytes(stmt_, col);
  if (blob == nullptr) return absl::string_view();  // empty BLOB
  return absl::string_view(static_cast<const char*>(blob), size);
}

// The connection's prepared statements, compiled on first use and kept for
// its lifetime: the hot-path statements are tiny, so re-parsing their SQL
// on every call would cost more than running them.
class StatementCache {
 public:
  explicit StatementCache(sqlite3* db) : db_(db) {}
  StatementCache(const StatementCache&) = delete;
  StatementCache& operator=(const StatementCache&) = delete;
  ~StatementCache() {
    for (auto& [sql, stmt] : stmts_) sqlite3_finalize(stmt);
  }

  absl::StatusOr<Statement> Get(absl::string_view sql) {
    auto it = stmts_.find(sql);
    if (it != stmts_.end()) return Statement(it->second);
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                           SQLITE_PREPARE_PERSISTENT, &stmt,
                           nullptr) != SQLITE_OK) {
      return SqliteError(db_, absl::StrCat("prepare '", sql, "'"));
    }
    stmts_.emplace(sql, stmt);
    return Statement(stmt);
  }

 private:
  sqlite3* db_;
  absl::flat_hash_map<std::string, sqlite3_stmt*> stmts_;
};

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using DbPtr = std::unique_ptr<sqlite3, CloseDb>;

// ---- Value encodings ---------------------------------------------------

template <typename T>
absl::StatusOr<std::vector<T>> DecodeArray(absl::string_view blob,
                                           absl::string_view field) {
  if (blob.size() % sizeof(T) != 0) {
    return absl::DataLossError(
        absl::StrCat("stored ", field, " has ", blob.size(),
                     " bytes, not a multiple of ", sizeof(T)));
  }
  std::vector<T> out(blob.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), blob.data(), blob.size());
  return out;
}

std::string EncodeShape(const std::vector<int64_t>& shape) {
  return absl::StrJoin(shape, ",");
}

absl::StatusOr<std::vector<int64_t>> DecodeShape(absl::string_view text) {
  std::vector<int64_t> shape;
  if (text.empty()) return shape;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    int64_t dim = 0;
    if (!absl::SimpleAtoi(part, &dim)) {
      return absl::DataLossError(
          absl::StrCat("stored value_shape '", text, "' is malformed"));
    }
    shape.push_back(dim);
  }
  return shape;
}

// Fixed numbers, not the enum's order, so reordering EpisodeState cannot
// change the meaning of stored rows.
int64_t EncodeState(EpisodeState state) {
  switch (state) {
    case EpisodeState::kCommitted:
      return 1;
    case EpisodeState::kAborted:
      return 2;
    case EpisodeState::kExpired:
      return 3;
    case EpisodeState::kPending:
      break;
  }
  return 0;
}

absl::StatusOr<EpisodeState> DecodeState(int64_t code) {
  switch (code) {
    case 1:
      return EpisodeState::kCommitted;
    case 2:
      return EpisodeState::kAborted;
    case 3:
      return EpisodeState::kExpired;
    default:
      break;
  }
  return absl::DataLossError(absl::StrCat("stored episode state ", code));
}

int64_t ToSqlId(EntryId id) { return static_cast<int64_t>(id); }

absl::Status CheckEntryIds(const std::vector<StoredEntry>& entries) {
  for (const StoredEntry& entry : entries) {
    if (entry.id == 0 || entry.id > kMaxEntryId) {
      return absl::InvalidArgumentError(
          absl::StrCat("entry id ", entry.id, " is out of range"));
    }
  }
  return absl::OkStatus();
}

// ---- Row <-> struct ------------------------------------------------------

// Binds the eleven config columns, in kInsertNamespace / kUpdateNamespace
// parameter order.
void BindConfig(Statement& stmt, const NamespaceConfig& config) {
  const std::vector<float>& tau = config.tau_levels;
  stmt.Text(config.key_space_fingerprint)
      .Int(config.key_dim)
      .Text(EncodeShape(config.value_shape))
      .Blob(tau.data(), tau.size() * sizeof(float))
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
  absl::StatusOr<PolicyKind> policy = ParsePolicyName(row.ColumnText(6));
  if (!policy.ok()) {
    return absl::DataLossError(absl::StrCat("stored policy '",
                                            row.ColumnText(6),
                                            "': ", policy.status().message()));
  }
  config.policy = *policy;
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
  return ns;
}

absl::StatusOr<StoredEntry> ReadEntry(const Statement& row) {
  StoredEntry entry;
  entry.id = static_cast<EntryId>(row.ColumnInt(0));
  entry.episode_id = row.ColumnText(1);
  entry.step = row.ColumnInt(2);
  ASSIGN_OR_RETURN(entry.key, DecodeArray<float>(row.ColumnBlob(3), "key"));
  ASSIGN_OR_RETURN(entry.value, DecodeArray<float>(row.ColumnBlob(4), "value"));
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

// ---- Opening ---------------------------------------------------------------

absl::StatusOr<DbPtr> OpenDatabase(const std::string& path) {
  sqlite3* raw = nullptr;
  // NOMUTEX: the store serialises all use of the connection itself.
  const int rc = sqlite3_open_v2(
      path.c_str(), &raw,
      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
      nullptr);
  DbPtr db(raw);  // sqlite hands out a handle even on failure; close it
  if (rc != SQLITE_OK) {
    if (db == nullptr) return absl::InternalError("sqlite: out of memory");
    return SqliteError(db.get(), absl::StrCat("open '", path, "'"));
  }
  sqlite3_extended_result_codes(db.get(), 1);
  return db;
}

absl::Status Exec(sqlite3* db, const char* sql) {
  if (sqlite3_exec(db, sql, nullptr, nullptr, nullptr) != SQLITE_OK) {
    return SqliteError(db, sql);
  }
  return absl::OkStatus();
}

// Runs a one-off statement (a PRAGMA) and returns column 0 of its first
// row as text, or "" if it returns no row.
absl::StatusOr<std::string> QueryText(sqlite3* db, const char* sql) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &raw, nullptr) != SQLITE_OK) {
    return SqliteError(db, sql);
  }
  std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> stmt(raw,
                                                             sqlite3_finalize);
  const int rc = sqlite3_step(stmt.get());
  if (rc == SQLITE_DONE) return std::string();
  if (rc != SQLITE_ROW) return SqliteError(db, sql);
  const auto* text =
      reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0));
  return text == nullptr ? std::string() : std::string(text);
}

// WAL lets a commit be one sequential append (one fsync) instead of the
// rollback journal's several, and keeps readers off the writer's lock.
absl::Status EnableWal(sqlite3* db, const std::string& path) {
  ASSIGN_OR_RETURN(std::string mode, QueryText(db, "PRAGMA journal_mode=WAL"));
  // An in-memory database has nothing to journal and reports "memory".
  if (path == ":memory:" || mode == "wal") return absl::OkStatus();
  // Silently staying in another mode would break the durability and
  // performance assumptions above (e.g. a file system without shared
  // memory support), so refuse instead.
  return absl::InternalError(absl::StrCat("sqlite: journal_mode is '", mode,
                                          "' instead of 'wal' for ", path));
}

absl::Status SetBusyTimeout(sqlite3* db, absl::Duration busy_timeout) {
  const int64_t ms = absl::ToInt64Milliseconds(busy_timeout);
  const int timeout = static_cast<int>(
      std::clamp<int64_t>(ms, 0, std::numeric_limits<int>::max()));
  if (sqlite3_busy_timeout(db, timeout) != SQLITE_OK) {
    return SqliteError(db, "busy_timeout");
  }
  return absl::OkStatus();
}

absl::Status ConfigureConnection(sqlite3* db,
                                 const SqliteStoreOptions& options) {
  // First, so that switching to WAL and creating the schema also wait for
  // another connection's lock instead of failing at once.
  RETURN_IF_ERROR(SetBusyTimeout(db, options.busy_timeout));
  RETURN_IF_ERROR(EnableWal(db, options.path));
  RETURN_IF_ERROR(Exec(db, options.sync_full ? "PRAGMA synchronous=FULL"
                                             : "PRAGMA synchronous=NORMAL"));
  RETURN_IF_ERROR(Exec(db, "PRAGMA foreign_keys=ON"));
  // DropNamespace relies on ON DELETE CASCADE; a build without foreign key
  // support ignores the pragma, which would leave orphaned rows.
  ASSIGN_OR_RETURN(std::string fk, QueryText(db, "PRAGMA foreign_keys"));
  if (fk != "1") {
    return absl::InternalError("sqlite: foreign keys cannot be enabled");
  }
  return absl::OkStatus();
}

absl::StatusOr<int> SchemaVersion(sqlite3* db) {
  ASSIGN_OR_RETURN(std::string text, QueryText(db, "PRAGMA user_version"));
  int version = 0;
  if (!absl::SimpleAtoi(text, &version)) {
    return absl::InternalError(
        absl::StrCat("sqlite: user_version '", text, "' is not a number"));
  }
  return version;
}

absl::Status CreateOrCheckSchema(sqlite3* db) {
  // Checked inside the write transaction so two processes opening a new
  // file cannot both create the schema.
  ASSIGN_OR_RETURN(const int version, SchemaVersion(db));
  if (version == kSchemaVersion) return absl::OkStatus();
  if (version != 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("store schema version ", version, " is not supported (",
                     "this build reads version ", kSchemaVersion, ")"));
  }
  // The schema and its version are created in one transaction, so version
  // 0 with tables in the file means some other program's database.
  ASSIGN_OR_RETURN(std::string objects,
                   QueryText(db, "SELECT count(*) FROM sqlite_master"));
  if (objects != "0") {
    return absl::FailedPreconditionError(
        "file is an SQLite database without a store schema version");
  }
  RETURN_IF_ERROR(Exec(db, kSchemaSql));
  return Exec(db, absl::StrCat("PRAGMA user_version=", kSchemaVersion).c_str());
}

absl::Status EnsureSchema(sqlite3* db) {
  RETURN_IF_ERROR(Exec(db, "BEGIN IMMEDIATE"));
  absl::Status status = CreateOrCheckSchema(db);
  if (status.ok()) status = Exec(db, "COMMIT");
  if (!status.ok() && !sqlite3_get_autocommit(db)) {
    Exec(db, "ROLLBACK").IgnoreError();  // the first error is the one to report
  }
  return status;
}

// ---- The store ---------------------------------------------------------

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
  explicit SqliteStore(DbPtr db) : db_(std::move(db)), stmts_(db_.get()) {}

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
  absl::StatusOr<std::vector<EpisodeRecord>> LoadOutcomes(
      const std::string& ns, absl::Time since) override;
  absl::Status PruneOutcomes(absl::Time before) override;
  absl::Status SaveCheckpoint(const std::string& ns,
                              const std::string& blob) override;
  absl::StatusOr<std::string> LoadCheckpoint(const std::string& ns) override;

 private:
  enum class TxKind { kRead, kWrite };

  absl::StatusOr<Statement> Prepare(absl::string_view sql)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return stmts_.Get(sql);
  }
  absl::Status Run(absl::string_view sql) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status Begin(TxKind kind) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Commits when `body` is OK, else rolls back; returns the first error.
  absl::Status Finish(absl::Status body) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  absl::Status RequireNamespace(const std::string& ns)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status InsertEntry(const std::string& ns, const StoredEntry& entry)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<int64_t> DeleteEntries(const std::string& ns,
                                        const std::vector<EntryId>& ids)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status UpsertEpisode(const std::string& ns, const EpisodeRecord& rec)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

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

  absl::Mutex mu_;
  // Declared before stmts_ so the statements are finalised before the
  // connection closes.
  DbPtr db_ ABSL_GUARDED_BY(mu_);
  StatementCache stmts_ ABSL_GUARDED_BY(mu_);
};

// ---- Transactions and shared steps ---------------------------------------

absl::Status SqliteStore::Run(absl::string_view sql) {
  ASSIGN_OR_RETURN(Statement stmt, Prepare(sql));
  return stmt.Run();
}

absl::Status SqliteStore::Begin(TxKind kind) {
  // IMMEDIATE takes the write lock up front, so a writer waits (up to
  // busy_timeout) at BEGIN rather than failing mid-transaction on upgrade.
  // A read transaction gives the check-then-read methods one snapshot.
  return Run(kind == TxKind::kWrite ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
}

absl::Status SqliteStore::Finish(absl::Status body) {
  if (body.ok()) {
    body = Run("COMMIT");
    if (body.ok()) return body;
  }
  // Some errors (and a failed COMMIT of a full disk) already rolled back;
  // a failed COMMIT on SQLITE_BUSY leaves the transaction open.
  if (!sqlite3_get_autocommit(db_.get())) {
    absl::Status rollback = Run("ROLLBACK");
    if (!rollback.ok()) {
      spdlog::error("store rollback failed: {}", rollback.ToString());
    }
  }
  return body;
}

absl::Status SqliteStore::RequireNamespace(const std::string& ns) {
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kNamespaceExists));
  ASSIGN_OR_RETURN(const bool found, stmt.Text(ns).Step());
  if (!found) return absl::NotFoundError(absl::StrCat("namespace ", ns));
  return absl::OkStatus();
}

absl::Status SqliteStore::InsertEntry(const std::string& ns,
                                      const StoredEntry& entry) {
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kInsertEntry));
  return stmt.Text(ns)
      .Int(ToSqlId(entry.id))
      .Text(entry.episode_id)
      .Int(entry.step)
      .Blob(entry.key.data(), entry.key.size() * sizeof(float))
      .Blob(entry.value.data(), entry.value.size() * sizeof(float))
      .Run();
}

absl::StatusOr<int64_t> SqliteStore::DeleteEntries(
    const std::string& ns, const std::vector<EntryId>& ids) {
  int64_t deleted = 0;
  for (EntryId id : ids) {
    ASSIGN_OR_RETURN(Statement stmt, Prepare(kDeleteEntry));
    RETURN_IF_ERROR(stmt.Text(ns).Int(ToSqlId(id)).Run());
    deleted += stmt.Changes();
  }
  return deleted;
}

absl::Status SqliteStore::UpsertEpisode(const std::string& ns,
                                        const EpisodeRecord& rec) {
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kUpsertEpisode));
  return stmt.Text(ns)
      .Text(rec.episode_id)
      .Int(EncodeState(rec.state))
      .Text(rec.request_id)
      .Blob(rec.entry_ids.data(), rec.entry_ids.size() * sizeof(EntryId))
      .Int(rec.evicted)
      .Int(rec.discarded)
      .Int(absl::ToUnixMillis(rec.decided_at))
      .Run();
}

// ---- Namespaces --------------------------------------------------------

absl::Status SqliteStore::CreateNamespaceLocked(const NamespaceInfo& info) {
  absl::Status found = RequireNamespace(info.name);
  if (found.ok()) {
    return absl::AlreadyExistsError(absl::StrCat("namespace ", info.name));
  }
  if (!absl::IsNotFound(found)) return found;
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kInsertNamespace));
  stmt.Text(info.name);
  BindConfig(stmt, info.config);
  return stmt.Int(info.create_time_unix).Run();
}

absl::Status SqliteStore::UpdateNamespaceLocked(const NamespaceInfo& info) {
  RETURN_IF_ERROR(RequireNamespace(info.name));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kUpdateNamespace));
  stmt.Text(info.name);
  BindConfig(stmt, info.config);
  return stmt.Run();
}

absl::Status SqliteStore::DropNamespaceLocked(const std::string& name) {
  RETURN_IF_ERROR(RequireNamespace(name));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kDeleteNamespace));
  return stmt.Text(name).Run();
}

absl::Status SqliteStore::CreateNamespace(const NamespaceInfo& info) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(CreateNamespaceLocked(info));
}

absl::Status SqliteStore::UpdateNamespace(const NamespaceInfo& info) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(UpdateNamespaceLocked(info));
}

absl::Status SqliteStore::DropNamespace(const std::string& name) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(DropNamespaceLocked(name));
}

absl::StatusOr<std::vector<StoredNamespace>> SqliteStore::LoadNamespaces() {
  absl::MutexLock lock(&mu_);
  // One statement, so already one consistent snapshot.
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kSelectNamespaces));
  std::vector<StoredNamespace> out;
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return out;
    ASSIGN_OR_RETURN(StoredNamespace ns, ReadNamespace(stmt));
    out.push_back(std::move(ns));
  }
}

// ---- Commits and outcomes ------------------------------------------------

absl::Status SqliteStore::ApplyCommitLocked(
    const std::string& ns, const EpisodeRecord& outcome,
    const std::vector<StoredEntry>& added,
    const std::vector<EntryId>& evicted) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  EntryId max_id = 0;
  for (const StoredEntry& entry : added) {
    RETURN_IF_ERROR(InsertEntry(ns, entry));
    max_id = std::max(max_id, entry.id);
  }
  RETURN_IF_ERROR(DeleteEntries(ns, evicted).status());
  RETURN_IF_ERROR(UpsertEpisode(ns, outcome));
  ASSIGN_OR_RETURN(Statement count, Prepare(kCountCommit));
  return count.Text(ns)
      .Int(static_cast<int64_t>(added.size()))
      .Int(static_cast<int64_t>(evicted.size()))
      .Int(max_id == 0 ? 0 : ToSqlId(max_id + 1))
      .Run();
}

absl::Status SqliteStore::ApplyCommit(const std::string& ns,
                                      const EpisodeRecord& outcome,
                                      const std::vector<StoredEntry>& added,
                                      const std::vector<EntryId>& evicted) {
  if (outcome.state != EpisodeState::kCommitted) {
    return absl::InvalidArgumentError(
        "ApplyCommit records a committed outcome only");
  }
  RETURN_IF_ERROR(CheckEntryIds(added));
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(ApplyCommitLocked(ns, outcome, added, evicted));
}

absl::Status SqliteStore::RecordOutcomeLocked(const std::string& ns,
                                              const EpisodeRecord& outcome) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  RETURN_IF_ERROR(UpsertEpisode(ns, outcome));
  const bool aborted = outcome.state == EpisodeState::kAborted;
  ASSIGN_OR_RETURN(Statement count, Prepare(kCountOutcome));
  return count.Text(ns).Int(aborted ? 1 : 0).Int(aborted ? 0 : 1).Run();
}

absl::Status SqliteStore::RecordOutcome(const std::string& ns,
                                        const EpisodeRecord& outcome) {
  if (outcome.state != EpisodeState::kAborted &&
      outcome.state != EpisodeState::kExpired) {
    return absl::InvalidArgumentError(
        "RecordOutcome takes an aborted or expired outcome only");
  }
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(RecordOutcomeLocked(ns, outcome));
}

absl::Status SqliteStore::EvictEntriesLocked(const std::string& ns,
                                             const std::vector<EntryId>& ids) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  // Only rows that existed count: recovery may evict ids already gone.
  ASSIGN_OR_RETURN(const int64_t deleted, DeleteEntries(ns, ids));
  ASSIGN_OR_RETURN(Statement count, Prepare(kCountEvictions));
  return count.Text(ns).Int(deleted).Run();
}

absl::Status SqliteStore::EvictEntries(const std::string& ns,
                                       const std::vector<EntryId>& ids) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(EvictEntriesLocked(ns, ids));
}

absl::Status SqliteStore::PruneOutcomes(absl::Time before) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  absl::StatusOr<Statement> stmt = Prepare(kPruneEpisodes);
  if (!stmt.ok()) return Finish(stmt.status());
  return Finish(stmt->Int(absl::ToUnixMillis(before)).Run());
}

// ---- Reads -----------------------------------------------------------------

absl::Status SqliteStore::ForEachEntryLocked(
    const std::string& ns, const std::function<void(StoredEntry&&)>& fn) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kSelectEntries));
  stmt.Text(ns);
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return absl::OkStatus();
    ASSIGN_OR_RETURN(StoredEntry entry, ReadEntry(stmt));
    fn(std::move(entry));
  }
}

absl::Status SqliteStore::ForEachEntry(
    const std::string& ns, const std::function<void(StoredEntry&&)>& fn) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kRead));
  return Finish(ForEachEntryLocked(ns, fn));
}

absl::StatusOr<std::vector<EpisodeRecord>> SqliteStore::LoadOutcomesLocked(
    const std::string& ns, absl::Time since) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kSelectEpisodes));
  stmt.Text(ns).Int(absl::ToUnixMillis(since));
  std::vector<EpisodeRecord> out;
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return out;
    ASSIGN_OR_RETURN(EpisodeRecord record, ReadEpisode(stmt));
    out.push_back(std::move(record));
  }
}

absl::StatusOr<std::vector<EpisodeRecord>> SqliteStore::LoadOutcomes(
    const std::string& ns, absl::Time since) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kRead));
  absl::StatusOr<std::vector<EpisodeRecord>> out =
      LoadOutcomesLocked(ns, since);
  RETURN_IF_ERROR(Finish(out.status()));
  return out;
}

// ---- Checkpoints -----------------------------------------------------------

absl::Status SqliteStore::SaveCheckpointLocked(const std::string& ns,
                                               const std::string& blob) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kUpsertCheckpoint));
  return stmt.Text(ns).Blob(blob.data(), blob.size()).Run();
}

absl::Status SqliteStore::SaveCheckpoint(const std::string& ns,
                                         const std::string& blob) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kWrite));
  return Finish(SaveCheckpointLocked(ns, blob));
}

absl::StatusOr<std::string> SqliteStore::LoadCheckpointLocked(
    const std::string& ns) {
  RETURN_IF_ERROR(RequireNamespace(ns));
  ASSIGN_OR_RETURN(Statement stmt, Prepare(kSelectCheckpoint));
  ASSIGN_OR_RETURN(const bool row, stmt.Text(ns).Step());
  if (!row) return absl::NotFoundError(absl::StrCat("no checkpoint for ", ns));
  return std::string(stmt.ColumnBlob(0));
}

absl::StatusOr<std::string> SqliteStore::LoadCheckpoint(const std::string& ns) {
  absl::MutexLock lock(&mu_);
  RETURN_IF_ERROR(Begin(TxKind::kRead));
  absl::StatusOr<std::string> out = LoadCheckpointLocked(ns);
  RETURN_IF_ERROR(Finish(out.status()));
  return out;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(
    const SqliteStoreOptions& options) {
  ASSIGN_OR_RETURN(DbPtr db, OpenDatabase(options.path));
  RETURN_IF_ERROR(ConfigureConnection(db.get(), options));
  RETURN_IF_ERROR(EnsureSchema(db.get()));
  return std::unique_ptr<Store>(std::make_unique<SqliteStore>(std::move(db)));
}

}  // namespace actioncache::cache
