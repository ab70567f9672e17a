#include "sqlite_db.h"

#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "actioncache/common/status_macros.h"
#include "spdlog/spdlog.h"

namespace actioncache::cache::sqlite {

absl::Status Error(sqlite3* db, absl::string_view what) {
  return absl::InternalError(absl::StrCat("sqlite: ", what, ": ",
                                          sqlite3_errmsg(db), " (code ",
                                          sqlite3_extended_errcode(db), ")"));
}

// ---- Statement -------------------------------------------------------------

Statement::~Statement() {
  if (stmt_ == nullptr) return;
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

Statement& Statement::Blob(absl::string_view bytes) {
  // sqlite3_bind_blob turns a null pointer (an empty vector's data()) into
  // SQL NULL, which the NOT NULL columns reject; bind an empty BLOB instead.
  if (bytes.empty()) {
    return Check(sqlite3_bind_zeroblob(stmt_, next_param_++, 0));
  }
  // TRANSIENT (a copy) so callers may bind temporaries; the copy is small
  // next to the page writes the row causes anyway.
  return Check(sqlite3_bind_blob64(stmt_, next_param_++, bytes.data(),
                                   bytes.size(), SQLITE_TRANSIENT));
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
  return Error(db(), sqlite3_sql(stmt_));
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

// ---- Db --------------------------------------------------------------------

absl::StatusOr<std::unique_ptr<Db>> Db::Open(const std::string& path) {
  sqlite3* raw = nullptr;
  // NOMUTEX: the owner serialises all use of the connection itself.
  const int rc = sqlite3_open_v2(
      path.c_str(), &raw,
      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
      nullptr);
  std::unique_ptr<Db> db(new Db(raw));  // sqlite hands out a handle even on
                                        // failure; this closes it
  if (rc != SQLITE_OK) {
    if (raw == nullptr) return absl::InternalError("sqlite: out of memory");
    return db->Error(absl::StrCat("open '", path, "'"));
  }
  sqlite3_extended_result_codes(raw, 1);
  return db;
}

Db::~Db() {
  for (auto& [sql, stmt] : stmts_) sqlite3_finalize(stmt);
  if (db_ != nullptr) sqlite3_close_v2(db_);
}

absl::StatusOr<Statement> Db::Prepare(absl::string_view sql) {
  auto it = stmts_.find(sql);
  if (it != stmts_.end()) return Statement(it->second);
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                         SQLITE_PREPARE_PERSISTENT, &stmt,
                         nullptr) != SQLITE_OK) {
    return Error(absl::StrCat("prepare '", sql, "'"));
  }
  stmts_.emplace(sql, stmt);
  return Statement(stmt);
}

absl::Status Db::Run(absl::string_view sql) {
  ASSIGN_OR_RETURN(Statement stmt, Prepare(sql));
  return stmt.Run();
}

absl::Status Db::Exec(const char* sql) {
  if (sqlite3_exec(db_, sql, nullptr, nullptr, nullptr) != SQLITE_OK) {
    return Error(sql);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> Db::QueryText(const char* sql) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db_, sql, -1, &raw, nullptr) != SQLITE_OK) {
    return Error(sql);
  }
  std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> stmt(raw,
                                                             sqlite3_finalize);
  const int rc = sqlite3_step(stmt.get());
  if (rc == SQLITE_DONE) return std::string();
  if (rc != SQLITE_ROW) return Error(sql);
  const auto* text =
      reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0));
  return text == nullptr ? std::string() : std::string(text);
}

absl::Status Db::SetBusyTimeout(absl::Duration timeout) {
  const int64_t ms = absl::ToInt64Milliseconds(timeout);
  const int clamped = static_cast<int>(
      std::clamp<int64_t>(ms, 0, std::numeric_limits<int>::max()));
  if (sqlite3_busy_timeout(db_, clamped) != SQLITE_OK) {
    return Error("busy_timeout");
  }
  return absl::OkStatus();
}

absl::Status Db::Error(absl::string_view what) const {
  return sqlite::Error(db_, what);
}

// ---- Transaction -----------------------------------------------------------

namespace {

// Some errors (and a failed COMMIT of a full disk) already rolled back; a
// failed COMMIT on SQLITE_BUSY leaves the transaction open.
void RollBackIfOpen(Db& db) {
  if (!db.InTransaction()) return;
  absl::Status rollback = db.Run("ROLLBACK");
  if (!rollback.ok()) {
    spdlog::error("store rollback failed: {}", rollback.ToString());
  }
}

}  // namespace

absl::StatusOr<Transaction> Transaction::Begin(Db& db, TxMode mode) {
  RETURN_IF_ERROR(db.Run(mode == TxMode::kImmediate ? "BEGIN IMMEDIATE"
                                                    : "BEGIN DEFERRED"));
  return Transaction(&db);
}

Transaction::~Transaction() {
  if (db_ != nullptr) RollBackIfOpen(*db_);
}

absl::Status Transaction::Finish(absl::Status body) {
  Db& db = *std::exchange(db_, nullptr);
  if (body.ok()) {
    body = db.Run("COMMIT");
    if (body.ok()) return body;
  }
  RollBackIfOpen(db);
  return body;
}

}  // namespace actioncache::cache::sqlite
