// Provenance through the embedded cache: each committed entry knows its
// robot, episode, task, key space and commit time; per-robot counters; a
// purge removes a robot's, an episode's or a time range's entries from
// lookups, the replacement policy and the file, at once.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "actioncache/cache/local_cache.h"
#include "actioncache/common/clock.h"

namespace actioncache::cache {
namespace {

constexpr char kNs[] = "ns";
constexpr char kFp[] = "fp";
constexpr int kDim = 8;

StagedEntry Entry(int64_t step, int axis) {
  std::vector<float> k(kDim, 0.0f);
  k[axis] = 1.0f;
  return StagedEntry{step, k, std::vector<float>(4, 0.5f)};
}

class CacheProvenanceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = ::testing::TempDir() + "/provenance_" +
            std::to_string(std::random_device{}()) + ".db";
    Reopen();
    NamespaceConfig c;
    c.key_space_fingerprint = kFp;
    c.key_dim = kDim;
    c.value_shape = {2, 2};
    c.capacity = 4;
    c.default_t_hit = 0.9f;
    ASSERT_TRUE(cache_->CreateNamespace(kNs, c).ok());
  }
  void TearDown() override {
    cache_.reset();
    for (const char* s : {"", "-wal", "-shm"}) std::remove((path_ + s).c_str());
  }
  void Reopen() {
    cache_.reset();
    CacheOptions o;
    o.db_path = path_;
    o.sync_full = false;
    o.clock = &clock_;
    cache_ = std::move(*OpenLocalCache(o));
  }
  // One committed episode of `robot` holding an entry per axis.
  std::vector<EntryId> Run(const std::string& ep, const std::string& robot,
                           std::vector<int> axes) {
    EXPECT_TRUE(cache_->OpenEpisode(kNs, {ep, robot, "press", kFp}).ok());
    std::vector<StagedEntry> entries;
    for (size_t i = 0; i < axes.size(); ++i) entries.push_back(Entry(i, axes[i]));
    EXPECT_TRUE(cache_->Stage(kNs, kFp, {ep, robot}, entries).ok());
    auto c = cache_->Commit(kNs, CommitRequest{ep, robot, ep});
    EXPECT_TRUE(c.ok()) << c.status();
    return c.ok() ? c->entry_ids : std::vector<EntryId>{};
  }
  bool Hits(int axis) {
    return cache_->Lookup(kNs, kFp, Entry(0, axis).key, {})->hit;
  }

  ManualClock clock_{absl::FromUnixSeconds(1'700'000'000)};
  std::string path_;
  std::unique_ptr<LocalCache> cache_;
};

TEST_F(CacheProvenanceTest, EveryEntryKnowsWhereItCameFrom) {
  const std::vector<EntryId> ids = Run("ep-1", "arm-1", {0, 1});
  auto e = cache_->GetEntry(kNs, ids[1]);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->episode_id, "ep-1");
  EXPECT_EQ(e->step, 1);
  EXPECT_EQ(e->robot_id, "arm-1");
  EXPECT_EQ(e->task, "press");
  EXPECT_EQ(e->key_space_fingerprint, kFp);
  EXPECT_EQ(e->committed_at, clock_.Now());
  auto robots = cache_->ListRobotStats(kNs);
  ASSERT_EQ(robots->size(), 1u);
  EXPECT_EQ((*robots)[0].entries, 2);
  EXPECT_EQ((*robots)[0].commits, 1);
}

TEST_F(CacheProvenanceTest, APurgeTakesARobotsEntriesBackDurably) {
  Run("ep-1", "arm-1", {0, 1});
  clock_.Advance(absl::Hours(1));
  Run("ep-2", "arm-2", {2});
  EXPECT_EQ(cache_->Purge(kNs, {}).status().code(),
            absl::StatusCode::kInvalidArgument);  // nothing named
  PurgeFilter f;
  f.robot_id = "arm-1";  // "this arm was miscalibrated yesterday"
  auto purged = cache_->Purge(kNs, f);
  ASSERT_TRUE(purged.ok()) << purged.status();
  EXPECT_EQ(purged->size(), 2u);
  EXPECT_FALSE(Hits(0));
  EXPECT_FALSE(Hits(1));
  EXPECT_TRUE(Hits(2));
  EXPECT_TRUE(absl::IsNotFound(cache_->GetEntry(kNs, (*purged)[0]).status()));
  // The policy forgot them: filling up to C = 4 evicts none yet.
  Run("ep-3", "arm-2", {3, 4, 5});
  EXPECT_EQ(cache_->GetStats(kNs)->evictions, 0);
  EXPECT_EQ(cache_->GetStats(kNs)->entries, 4);
  Reopen();
  EXPECT_FALSE(Hits(0));
  EXPECT_TRUE(Hits(2));
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->purged, 2);
  EXPECT_EQ(stats->entries, 4);
  PurgeFilter range;  // ep-2's hour
  range.committed_after = absl::FromUnixSeconds(1'700'000'000) + absl::Minutes(30);
  range.committed_before = range.committed_after.value() + absl::Minutes(60);
  EXPECT_EQ(cache_->Purge(kNs, range)->size(), 4u);  // ep-2 and ep-3
  PurgeFilter episode;
  episode.episode_id = "ep-1";
  EXPECT_TRUE(cache_->Purge(kNs, episode)->empty());  // already gone
}

}  // namespace
}  // namespace actioncache::cache
