// The SQLite store's provenance statements (internal): per-robot counters,
// the entries a purge selects, and one entry's origin. See sqlite_tables.h.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "sqlite_codec.h"
#include "sqlite_tables.h"

namespace actioncache::cache::sqlite {
namespace {

constexpr char kCountRobot[] =
    "INSERT INTO robots (namespace, robot_id, commits, aborts, expired, "
    "committed_entries, steps, hits) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) "
    "ON CONFLICT (namespace, robot_id) DO UPDATE SET "
    "commits = commits + excluded.commits, aborts = aborts + excluded.aborts, "
    "expired = expired + excluded.expired, "
    "committed_entries = committed_entries + excluded.committed_entries, "
    "steps = steps + excluded.steps, hits = hits + excluded.hits";
// Each condition holds when its parameter is NULL (that field unset).
constexpr char kSelectMatching[] =
    "SELECT id, robot_id FROM entries WHERE namespace = ?1 "
    "AND (?2 IS NULL OR robot_id = ?2) AND (?3 IS NULL OR episode_id = ?3) "
    "AND (?4 IS NULL OR committed_at_ms >= ?4) "
    "AND (?5 IS NULL OR committed_at_ms < ?5) ORDER BY id";
constexpr char kCountRobotPurge[] =
    "INSERT INTO robots (namespace, robot_id, purged) VALUES (?1, ?2, ?3) "
    "ON CONFLICT (namespace, robot_id) DO UPDATE SET "
    "purged = purged + excluded.purged";
constexpr char kCountNamespacePurge[] =
    "UPDATE namespaces SET purged = purged + ?2 WHERE name = ?1";
constexpr char kSelectProvenance[] =
    "SELECT id, episode_id, step, robot_id, task, fingerprint, committed_at_ms "
    "FROM entries WHERE namespace = ?1 AND id = ?2";
constexpr char kSelectRobots[] =
    "SELECT r.robot_id, r.commits, r.aborts, r.expired, r.committed_entries, "
    "r.purged, r.steps, r.hits, (SELECT count(*) FROM entries e "
    "WHERE e.namespace = r.namespace AND e.robot_id = r.robot_id) "
    "FROM robots r WHERE r.namespace = ?1 ORDER BY r.robot_id";

Statement& OptionalText(Statement& s, const std::optional<std::string>& v) {
  return v ? s.Text(*v) : s.Null();
}

Statement& OptionalTime(Statement& s, const std::optional<absl::Time>& t) {
  return t ? s.Int(absl::ToUnixMillis(*t)) : s.Null();
}

}  // namespace

absl::Status CountRobotOutcome(Db& db, const std::string& ns,
                               const EpisodeRecord& rec, int64_t committed) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountRobot));
  return stmt.Text(ns)
      .Text(rec.robot_id)
      .Int(rec.state == EpisodeState::kCommitted ? 1 : 0)
      .Int(rec.state == EpisodeState::kAborted ? 1 : 0)
      .Int(rec.state == EpisodeState::kExpired ? 1 : 0)
      .Int(committed)
      .Int(rec.counts.steps)
      .Int(rec.counts.hits)
      .Run();
}

absl::StatusOr<std::vector<std::pair<EntryId, std::string>>> SelectMatching(
    Db& db, const std::string& ns, const PurgeFilter& f) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectMatching));
  stmt.Text(ns);
  OptionalText(stmt, f.robot_id);
  OptionalText(stmt, f.episode_id);
  OptionalTime(stmt, f.committed_after);
  OptionalTime(stmt, f.committed_before);
  std::vector<std::pair<EntryId, std::string>> out;
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return out;
    out.emplace_back(static_cast<EntryId>(stmt.ColumnInt(0)),
                     stmt.ColumnText(1));
  }
}

absl::Status CountPurge(Db& db, const std::string& ns,
                        const std::map<std::string, int64_t>& per_robot) {
  int64_t total = 0;
  for (const auto& [robot, n] : per_robot) {
    ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountRobotPurge));
    RETURN_IF_ERROR(stmt.Text(ns).Text(robot).Int(n).Run());
    total += n;
  }
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kCountNamespacePurge));
  return stmt.Text(ns).Int(total).Run();
}

absl::StatusOr<EntryProvenance> SelectProvenance(Db& db, const std::string& ns,
                                                 EntryId id) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectProvenance));
  ASSIGN_OR_RETURN(const bool row, stmt.Text(ns).Int(ToSqlId(id)).Step());
  if (!row) {
    return absl::NotFoundError(
        absl::StrCat("namespace '", ns, "' has no entry ", id));
  }
  EntryProvenance p;
  p.id = static_cast<EntryId>(stmt.ColumnInt(0));
  p.episode_id = stmt.ColumnText(1);
  p.step = stmt.ColumnInt(2);
  p.robot_id = stmt.ColumnText(3);
  p.task = stmt.ColumnText(4);
  p.key_space_fingerprint = stmt.ColumnText(5);
  p.committed_at = absl::FromUnixMillis(stmt.ColumnInt(6));
  return p;
}

absl::StatusOr<std::vector<RobotStats>> SelectRobotStats(
    Db& db, const std::string& ns) {
  ASSIGN_OR_RETURN(Statement stmt, db.Prepare(kSelectRobots));
  stmt.Text(ns);
  std::vector<RobotStats> out;
  for (;;) {
    ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) return out;
    RobotStats r;
    r.robot_id = stmt.ColumnText(0);
    r.commits = stmt.ColumnInt(1);
    r.aborts = stmt.ColumnInt(2);
    r.expired = stmt.ColumnInt(3);
    r.committed_entries_total = stmt.ColumnInt(4);
    r.purged = stmt.ColumnInt(5);
    r.steps = stmt.ColumnInt(6);
    r.hits = stmt.ColumnInt(7);
    r.entries = stmt.ColumnInt(8);
    out.push_back(std::move(r));
  }
}

}  // namespace actioncache::cache::sqlite
