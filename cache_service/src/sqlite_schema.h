// Connection settings and schema of the SQLite store (internal).
//
// On-disk format, schema version 2 (PRAGMA user_version; a version 1 file
// is migrated in place when opened):
//   namespaces   one row per namespace: its config and DurableCounters.
//   entries      committed entries; key / value are raw float32 BLOBs;
//                provenance: robot, task, fingerprint, commit time.
//   episodes     decided episode outcomes; entry_ids is a raw uint64 BLOB.
//   robots       per-robot counters of each namespace.
//   checkpoints  one opaque policy checkpoint per namespace.
// BLOBs are little-endian (see sqlite_codec.h). Times are Unix
// milliseconds; durations are milliseconds.
#ifndef ACTIONCACHE_CACHE_SRC_SQLITE_SCHEMA_H_
#define ACTIONCACHE_CACHE_SRC_SQLITE_SCHEMA_H_

#include <string>

#include "absl/status/status.h"
#include "actioncache/cache/store.h"
#include "sqlite_db.h"

namespace actioncache::cache::sqlite {

// Sets the busy timeout, WAL journal mode, the synchronous level and
// foreign keys (which DropNamespace's ON DELETE CASCADE needs); fails if
// WAL or foreign keys cannot be had.
absl::Status ConfigureConnection(Db& db, const SqliteStoreOptions& options);

// Creates the schema in an empty file, or checks the version of an existing
// one: FAILED_PRECONDITION for another version or for a database that is
// not a store's.
absl::Status EnsureSchema(Db& db);

// DATA_LOSS, naming the file and what to do, unless SQLite's quick_check
// finds every page and b-tree intact (a file that is no database at all
// fails it too). Flipped bytes inside a row's payload pass it: SQLite
// keeps no page checksums.
absl::Status CheckIntegrity(Db& db, const std::string& path);

}  // namespace actioncache::cache::sqlite

#endif  // ACTIONCACHE_CACHE_SRC_SQLITE_SCHEMA_H_
