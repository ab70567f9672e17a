// Entry checksums in the SQLite store: bytes of an entry changed inside
// the file (which SQLite's own checks accept) are refused when the entry
// is read back, with a message naming the file, the namespace and the
// entry; a file of the previous schema version gets its checksums
// computed in place.
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "actioncache/cache/store.h"
#include "sqlite_test_files.h"

namespace actioncache::cache {
namespace {

NamespaceInfo Info() {
  NamespaceInfo info;
  info.name = "ns";
  info.config.key_space_fingerprint = "fp";
  info.config.key_dim = 2;
  info.config.value_shape = {1, 2};
  info.create_time_unix = 1;
  return info;
}

// A file with namespace "ns" and entries 1..3 of one committed episode.
void Fill(const std::string& path) {
  auto store = OpenStore(path);
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(Info()).ok());
  std::vector<StoredEntry> entries;
  EpisodeRecord r;
  r.episode_id = "ep";
  r.state = EpisodeState::kCommitted;
  for (int i = 1; i <= 3; ++i) {
    entries.push_back(StoredEntry{static_cast<EntryId>(i), "ep", i,
                                  {1, 0}, {0.25f * i, 0.5f}, "arm", "task",
                                  "fp", absl::FromUnixSeconds(1)});
    r.entry_ids.push_back(i);
  }
  ASSERT_TRUE(store->ApplyCommit("ns", r, entries, {}).ok());
}

absl::Status ReadAll(Store& store, std::vector<StoredEntry>* out) {
  return store.ForEachEntry("ns",
                            [&](StoredEntry&& e) { out->push_back(e); });
}

// The changes a flipped bit on disk makes, each row otherwise valid.
constexpr const char* kChanges[] = {
    "value = x'0000803E0000003F'",  // {0.25, 0.5}: entry 1's value
    "key = x'000000000000803F'",    // {0, 1}
    "step = 7", "episode_id = 'ep-other'", "id = 9"};

TEST(SqliteChecksumTest, AChangedColumnIsRefusedWhenRead) {
  for (const char* change : kChanges) {
    SCOPED_TRACE(change);
    TempDb db;
    Fill(db.path());
    ExecRaw(OpenRaw(db.path()).get(),
            std::string("UPDATE entries SET ") + change + " WHERE id = 2");
    auto store = OpenStore(db.path());  // the file's structure is intact
    ASSERT_NE(store, nullptr);
    std::vector<StoredEntry> read;
    const absl::Status s = ReadAll(*store, &read);
    EXPECT_TRUE(absl::IsDataLoss(s)) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), "corrupted")) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), db.path())) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), "namespace 'ns'")) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), "fails its checksum")) << s;
    for (const StoredEntry& e : read) {  // only the untouched rows
      EXPECT_TRUE(e.id == 1 || e.id == 3) << e.id;
    }
  }
}

TEST(SqliteChecksumMigrationTest, AVersionTwoFileGetsItsChecksums) {
  TempDb db;
  Fill(db.path());
  ExecRaw(OpenRaw(db.path()).get(),
          "ALTER TABLE entries DROP COLUMN checksum; PRAGMA user_version = 2");
  {
    auto store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    EXPECT_EQ(QueryRaw(db.path(), "PRAGMA user_version"), "3");
    std::vector<StoredEntry> read;
    ASSERT_TRUE(ReadAll(*store, &read).ok());
    ASSERT_EQ(read.size(), 3u);
    EXPECT_EQ(read[2].value, (std::vector<float>{0.75f, 0.5f}));
  }
  // The migrated checksums guard the old rows like new ones.
  ExecRaw(OpenRaw(db.path()).get(), "UPDATE entries SET step = 0 WHERE id = 3");
  auto store = OpenStore(db.path());
  std::vector<StoredEntry> read;
  EXPECT_TRUE(absl::IsDataLoss(ReadAll(*store, &read)));
}

}  // namespace
}  // namespace actioncache::cache
