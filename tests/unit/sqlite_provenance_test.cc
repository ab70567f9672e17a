// Provenance in the SQLite store: what each committed entry records, the
// per-robot counters, durable purges, and the in-place migration of a
// file of the previous schema version.
#include <gtest/gtest.h>

#include "actioncache/cache/store.h"
#include "sqlite_test_files.h"

namespace actioncache::cache {
namespace {

const absl::Time kT0 = absl::FromUnixSeconds(1'700'000'000);

NamespaceInfo Info() {
  NamespaceInfo info;
  info.name = "ns";
  info.config.key_space_fingerprint = "fp-7";
  info.config.key_dim = 2;
  info.config.value_shape = {1, 1};
  info.create_time_unix = 1;
  return info;
}

StoredEntry Entry(EntryId id, const std::string& robot, absl::Time at) {
  return StoredEntry{id,    "ep-" + robot + std::to_string(id / 10), 0,
                     {1, 0}, {0.5f}, robot, "press", "fp-7", at};
}

// Commits `entries` as one episode of their robot, with 3 steps, 1 hit.
void Commit(Store& store, const std::vector<StoredEntry>& entries) {
  EpisodeRecord r;
  r.episode_id = entries[0].episode_id;
  r.state = EpisodeState::kCommitted;
  r.decided_at = entries[0].committed_at;
  r.robot_id = entries[0].robot_id;
  r.counts = {3, 1};
  for (const StoredEntry& e : entries) r.entry_ids.push_back(e.id);
  ASSERT_TRUE(store.ApplyCommit("ns", r, entries, {}).ok());
}

TEST(SqliteProvenanceTest, EntriesRecordWhereTheyCameFrom) {
  TempDb db;
  auto store = OpenStore(db.path());
  ASSERT_TRUE(store->CreateNamespace(Info()).ok());
  Commit(*store, {Entry(10, "arm-1", kT0)});
  auto p = store->LoadProvenance("ns", 10);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->episode_id, "ep-arm-11");
  EXPECT_EQ(p->robot_id, "arm-1");
  EXPECT_EQ(p->task, "press");
  EXPECT_EQ(p->key_space_fingerprint, "fp-7");
  EXPECT_EQ(p->committed_at, kT0);
  EXPECT_TRUE(absl::IsNotFound(store->LoadProvenance("ns", 11).status()));
}

TEST(SqliteProvenanceTest, PurgesAreDurableAndCountedPerRobot) {
  TempDb db;
  {
    auto store = OpenStore(db.path());
    ASSERT_TRUE(store->CreateNamespace(Info()).ok());
    Commit(*store, {Entry(10, "arm-1", kT0), Entry(11, "arm-1", kT0)});
    Commit(*store, {Entry(20, "arm-2", kT0 + absl::Hours(1))});
    Commit(*store, {Entry(30, "arm-2", kT0 + absl::Hours(2))});
    PurgeFilter by_robot;
    by_robot.robot_id = "arm-1";
    EXPECT_EQ(*store->PurgeEntries("ns", by_robot),
              (std::vector<EntryId>{10, 11}));
    PurgeFilter by_time;  // [T0 + 1 h, T0 + 2 h): entry 20 only
    by_time.committed_after = kT0 + absl::Hours(1);
    by_time.committed_before = kT0 + absl::Hours(2);
    EXPECT_EQ(*store->PurgeEntries("ns", by_time), (std::vector<EntryId>{20}));
  }
  auto store = OpenStore(db.path());  // what survived closing
  std::vector<EntryId> left;
  ASSERT_TRUE(store->ForEachEntry("ns", [&](StoredEntry&& e) {
                       left.push_back(e.id);
                     }).ok());
  EXPECT_EQ(left, (std::vector<EntryId>{30}));
  auto robots = store->LoadRobotStats("ns");
  ASSERT_TRUE(robots.ok());
  ASSERT_EQ(robots->size(), 2u);
  const RobotStats& arm1 = (*robots)[0];
  EXPECT_EQ(arm1.robot_id, "arm-1");
  EXPECT_EQ(arm1.entries, 0);
  EXPECT_EQ(arm1.commits, 1);
  EXPECT_EQ(arm1.committed_entries_total, 2);
  EXPECT_EQ(arm1.purged, 2);
  EXPECT_EQ(arm1.steps, 3);
  EXPECT_EQ(arm1.hits, 1);
  EXPECT_EQ((*robots)[1].entries, 1);
  EXPECT_EQ((*robots)[1].commits, 2);
  EXPECT_EQ((*robots)[1].purged, 1);
  EXPECT_EQ((*store->LoadNamespaces())[0].counters.purged, 3);
}

// The version 1 schema, as files written before provenance hold it.
constexpr char kSchemaV1[] = R"sql(
CREATE TABLE namespaces (name TEXT PRIMARY KEY NOT NULL, fingerprint TEXT NOT NULL,
  key_dim INTEGER NOT NULL, value_shape TEXT NOT NULL, tau_levels BLOB NOT NULL,
  capacity INTEGER NOT NULL, policy TEXT NOT NULL, policy_seed INTEGER NOT NULL,
  default_t_hit REAL NOT NULL, read_only INTEGER NOT NULL,
  pending_ttl_ms INTEGER NOT NULL, max_episode_entries INTEGER NOT NULL,
  create_time_unix INTEGER NOT NULL, commits INTEGER NOT NULL DEFAULT 0,
  aborts INTEGER NOT NULL DEFAULT 0, expired INTEGER NOT NULL DEFAULT 0,
  evictions INTEGER NOT NULL DEFAULT 0,
  committed_entries_total INTEGER NOT NULL DEFAULT 0,
  next_entry_id INTEGER NOT NULL DEFAULT 1);
CREATE TABLE entries (namespace TEXT NOT NULL REFERENCES namespaces(name)
  ON DELETE CASCADE, id INTEGER NOT NULL, episode_id TEXT NOT NULL,
  step INTEGER NOT NULL, key BLOB NOT NULL, value BLOB NOT NULL,
  PRIMARY KEY (namespace, id));
CREATE TABLE episodes (namespace TEXT NOT NULL REFERENCES namespaces(name)
  ON DELETE CASCADE, episode_id TEXT NOT NULL, state INTEGER NOT NULL,
  request_id TEXT NOT NULL, entry_ids BLOB NOT NULL, evicted INTEGER NOT NULL,
  discarded INTEGER NOT NULL, decided_at_ms INTEGER NOT NULL,
  PRIMARY KEY (namespace, episode_id));
CREATE TABLE checkpoints (namespace TEXT PRIMARY KEY NOT NULL
  REFERENCES namespaces(name) ON DELETE CASCADE, blob BLOB NOT NULL);
INSERT INTO namespaces VALUES ('ns', 'fp-old', 2, '1,1', x'6666663F', 10,
  'lru', 0, 0.85, 0, 0, 0, 1, 1, 0, 0, 0, 1, 2);
INSERT INTO entries VALUES ('ns', 1, 'ep-old', 0, x'0000803F00000000',
  x'0000003F');
INSERT INTO episodes VALUES ('ns', 'ep-old', 1, '', x'0100000000000000', 0, 0,
  1700000000000);
PRAGMA user_version = 1;
)sql";

TEST(SqliteProvenanceTest, AVersionOneFileIsMigratedInPlace) {
  TempDb db;
  ExecRaw(OpenRaw(db.path()).get(), kSchemaV1);
  auto store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(QueryRaw(db.path(), "PRAGMA user_version"), "3");
  std::vector<StoredEntry> entries;
  ASSERT_TRUE(store->ForEachEntry("ns", [&](StoredEntry&& e) {
                       entries.push_back(std::move(e));
                     }).ok());
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].key, (std::vector<float>{1, 0}));
  auto p = store->LoadProvenance("ns", 1);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->key_space_fingerprint, "fp-old");
  EXPECT_EQ(p->committed_at, kT0);
  EXPECT_EQ(p->robot_id, "");
  // The migrated file takes new commits with their provenance.
  Commit(*store, {Entry(2, "arm-1", kT0)});
  EXPECT_EQ(store->LoadProvenance("ns", 2)->robot_id, "arm-1");
}

}  // namespace
}  // namespace actioncache::cache
