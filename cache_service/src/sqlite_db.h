// Thin RAII layer over the SQLite C API (internal to the SQLite store): a
// connection with its cache of prepared statements, a borrowed statement
// with bind / step / column helpers, and a transaction guard. Every
// failure becomes an absl::Status.
#ifndef ACTIONCACHE_CACHE_SRC_SQLITE_DB_H_
#define ACTIONCACHE_CACHE_SRC_SQLITE_DB_H_

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"

namespace actioncache::cache::sqlite {

// INTERNAL "sqlite: <what>: <message> (code <extended code>)" for the last
// error on `db`.
absl::Status Error(sqlite3* db, absl::string_view what);

// A prepared statement lent out of a Db's statement cache for one use.
// Parameters bind in call order (?1, ?2, ...). The destructor resets the
// statement so it ends its implicit read transaction and is ready for the
// next use. Only one Statement may borrow a given SQL text at a time, which
// holds because no store operation nests two uses of the same statement.
//
// Thread-safety: not thread-safe; used only by the thread that serialises
// access to its Db.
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
  ~Statement();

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
  Statement& Null() { return Check(sqlite3_bind_null(stmt_, next_param_++)); }
  // Binds `bytes` as a BLOB (an empty one, never NULL, when empty).
  Statement& Blob(absl::string_view bytes);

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

// One SQLite connection and its prepared statements, which are compiled on
// first use and kept for the connection's lifetime: the hot-path statements
// are tiny, so re-parsing their SQL on every call would cost more than
// running them.
//
// Thread-safety: not thread-safe. The connection is opened with
// SQLITE_OPEN_NOMUTEX, so the owner must serialise every use of a Db and
// of the Statements and Transactions made from it (SqliteStore holds its
// mutex for that).
class Db {
 public:
  // Opens `path` read-write, creating it if missing, with extended result
  // codes on.
  static absl::StatusOr<std::unique_ptr<Db>> Open(const std::string& path);

  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  // Finalises the cached statements, then closes the connection.
  ~Db();

  // The cached statement for `sql`, prepared on first use.
  absl::StatusOr<Statement> Prepare(absl::string_view sql);
  // Runs the cached statement for `sql`, which must return no rows.
  absl::Status Run(absl::string_view sql);
  // Runs `sql` (one or more statements) once, without caching it.
  absl::Status Exec(const char* sql);
  // Runs a one-off statement (a PRAGMA) and returns column 0 of its first
  // row as text, or "" if it returns no row.
  absl::StatusOr<std::string> QueryText(const char* sql);
  // How long a statement waits on a locked database before failing
  // (clamped to [0, INT_MAX] ms).
  absl::Status SetBusyTimeout(absl::Duration timeout);

  // True while a transaction is open (BEGIN without COMMIT / ROLLBACK).
  bool InTransaction() const { return sqlite3_get_autocommit(db_) == 0; }
  // Error() for this connection.
  absl::Status Error(absl::string_view what) const;

 private:
  explicit Db(sqlite3* db) : db_(db) {}

  sqlite3* const db_;
  absl::flat_hash_map<std::string, sqlite3_stmt*> stmts_;
};

enum class TxMode {
  // Takes the write lock at the first write. A read transaction gives the
  // check-then-read operations one snapshot.
  kDeferred,
  // Takes the write lock up front, so a writer waits (up to the busy
  // timeout) at BEGIN rather than failing mid-transaction on upgrade.
  kImmediate,
};

// An open transaction on a Db: BEGIN on Begin, COMMIT or ROLLBACK on
// Finish, ROLLBACK if destroyed unfinished.
//
// Thread-safety: not thread-safe; belongs to the thread that serialises
// access to its Db.
class Transaction {
 public:
  static absl::StatusOr<Transaction> Begin(Db& db, TxMode mode);

  Transaction(Transaction&& other) noexcept
      : db_(std::exchange(other.db_, nullptr)) {}
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  Transaction& operator=(Transaction&&) = delete;
  ~Transaction();

  // Commits when `body` is OK, else rolls back; returns the first error
  // (body's, else COMMIT's). Ends the transaction: call it at most once.
  absl::Status Finish(absl::Status body);

 private:
  explicit Transaction(Db* db) : db_(db) {}

  Db* db_;  // null once finished or moved from
};

}  // namespace actioncache::cache::sqlite

#endif  // ACTIONCACHE_CACHE_SRC_SQLITE_DB_H_
