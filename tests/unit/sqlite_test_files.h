// Test helpers for the SQLite store's tests: temporary database files,
// raw SQLite access beside the store, and opening a store.
#ifndef ACTIONCACHE_TESTS_UNIT_SQLITE_TEST_FILES_H_
#define ACTIONCACHE_TESTS_UNIT_SQLITE_TEST_FILES_H_

#include <sqlite3.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "actioncache/cache/store.h"
#include "gtest/gtest.h"

namespace actioncache::cache {

// ---- Files and direct SQLite access ----------------------------------------

inline void RemoveDbFiles(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    std::remove((path + suffix).c_str());
  }
}

// A database path unique to this test, removed before and after it.
class TempDb {
 public:
  TempDb() {
    static std::atomic<int> counter{0};
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        absl::StrCat(::testing::TempDir(), "sqlite_store_", test->name(), "_",
                     absl::ToUnixNanos(absl::Now()), "_", counter++, ".db");
    RemoveDbFiles(path_);
  }
  ~TempDb() { RemoveDbFiles(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct CloseRawDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using RawDb = std::unique_ptr<sqlite3, CloseRawDb>;

inline RawDb OpenRaw(const std::string& path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  return RawDb(db);
}

inline void ExecRaw(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK)
      << sql << ": " << (error ? error : "");
  sqlite3_free(error);
}

// Column 0 of the first row of `sql`, as text.
inline std::string QueryRaw(const std::string& path, const std::string& sql) {
  RawDb db = OpenRaw(path);
  sqlite3_stmt* stmt = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db.get(), sql.c_str(), -1, &stmt, nullptr),
            SQLITE_OK);
  std::string out;
  if (sqlite3_step(stmt) == SQLITE_ROW) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  return out;
}

// ---- Store helpers
// -------------------------------------------------------------

inline std::unique_ptr<Store> OpenStore(const std::string& path,
                                 bool sync_full = true) {
  SqliteStoreOptions options;
  options.path = path;
  options.sync_full = sync_full;
  absl::StatusOr<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? std::move(*store) : nullptr;
}

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_TESTS_UNIT_SQLITE_TEST_FILES_H_
