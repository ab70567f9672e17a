// The cache's side of read replicas (replica.h), through the Cache
// interface: the snapshot a new replica starts from, the changes after
// it in sequence order, a new snapshot for another epoch or a cursor too
// far behind, and lookups a replica reports back counting as the cache's
// own.
#include <gtest/gtest.h>

#include <thread>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/common/clock.h"
#include "../support/cache_episodes.h"

namespace actioncache::cache {
namespace {

using ::actioncache::testing::AbortAs;
using ::actioncache::testing::CommitAs;
using ::actioncache::testing::StageAs;
using Kind = NamespaceChange::Kind;

constexpr char kNs[] = "near";
constexpr char kFp[] = "fp-near";
constexpr int kDim = 8;

std::vector<float> AxisKey(int i) {
  std::vector<float> k(kDim, 0.0f);
  k[i % kDim] = 2.0f;  // stored normalised: 1 at i
  return k;
}

class CacheReplicaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    CacheOptions o;
    o.db_path = ":memory:";
    o.clock = &clock_;
    auto c = OpenLocalCache(o);
    ASSERT_TRUE(c.ok()) << c.status();
    cache_ = std::move(*c);
    NamespaceConfig config;
    config.key_space_fingerprint = kFp;
    config.key_dim = kDim;
    config.value_shape = {2};
    config.capacity = 100;
    config.default_t_hit = 0.9f;
    ASSERT_TRUE(cache_->CreateNamespace(kNs, config).ok());
  }

  // Commits episode `id` of robot arm-1 with one step per axis.
  std::vector<EntryId> CommitEpisode(const std::string& id,
                                     std::vector<int> axes) {
    std::vector<StagedEntry> entries;
    for (size_t s = 0; s < axes.size(); ++s) {
      entries.push_back({static_cast<int64_t>(s), AxisKey(axes[s]),
                         {float(axes[s]), 0.5f}});
    }
    EXPECT_TRUE(testing::StageAs(*cache_, kNs, kFp, id, entries).ok());
    auto r = CommitAs(*cache_, kNs, id, id);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->entry_ids : std::vector<EntryId>{};
  }

  ChangeBatch Read(const ChangeCursor& after) {
    auto b = cache_->ReadChanges(kNs, kFp, after, 1000, absl::ZeroDuration());
    EXPECT_TRUE(b.ok()) << b.status();
    return b.ok() ? *b : ChangeBatch{};
  }

  ManualClock clock_{absl::FromUnixSeconds(1'700'000'000)};
  std::unique_ptr<LocalCache> cache_;
};

TEST_F(CacheReplicaTest, ANewReplicaStartsFromTheVisibleState) {
  const std::vector<EntryId> ids = CommitEpisode("ep-1", {0, 1});
  ASSERT_TRUE(cache_->OpenEpisode(kNs, {"ep-open", "arm-2", "t", kFp}).ok());
  const ChangeBatch b = Read({});
  EXPECT_TRUE(b.snapshot);
  EXPECT_NE(b.cursor.epoch, 0u);
  ASSERT_EQ(b.entries.size(), 2u);
  EXPECT_EQ(b.entries[0].id, ids[0]);
  EXPECT_EQ(b.entries[1].key, (std::vector<float>{0, 1, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(b.entries[1].value, (std::vector<float>{1, 0.5f}));
  ASSERT_EQ(b.open_episodes.size(), 1u);
  EXPECT_EQ(b.open_episodes[0].episode_id, "ep-open");
  EXPECT_EQ(b.open_episodes[0].robot_id, "arm-2");
  EXPECT_FLOAT_EQ(b.default_t_hit, 0.9f);
  EXPECT_TRUE(b.changes.empty());
  // Nothing new since: the same cursor, no snapshot.
  const ChangeBatch again = Read(b.cursor);
  EXPECT_FALSE(again.snapshot);
  EXPECT_TRUE(again.changes.empty());
  EXPECT_EQ(again.cursor.sequence, b.cursor.sequence);
}

TEST_F(CacheReplicaTest, ChangesFollowInSequenceOrder) {
  const ChangeCursor start = Read({}).cursor;
  const std::vector<EntryId> ids = CommitEpisode("ep-1", {0, 1});
  ASSERT_TRUE(testing::StageAs(*cache_, kNs, kFp, "ep-2", {{0, AxisKey(2), {2, 0}}}).ok());
  ASSERT_TRUE(AbortAs(*cache_, kNs, "ep-2", "ep-2").ok());
  PurgeFilter purge;
  purge.episode_id = "ep-1";
  ASSERT_TRUE(cache_->Purge(kNs, purge).ok());
  NamespaceUpdate update;
  update.default_t_hit = 0.8f;
  ASSERT_TRUE(cache_->UpdateNamespace(kNs, update).ok());

  const ChangeBatch b = Read(start);
  EXPECT_FALSE(b.snapshot);
  std::vector<Kind> kinds;
  for (size_t i = 0; i < b.changes.size(); ++i) {
    kinds.push_back(b.changes[i].kind);
    EXPECT_EQ(b.changes[i].sequence, start.sequence + i + 1);
  }
  EXPECT_EQ(kinds, (std::vector<Kind>{Kind::kEpisodeOpened, Kind::kCommitted,
                                      Kind::kEpisodeClosed, Kind::kEpisodeOpened,
                                      Kind::kEpisodeClosed, Kind::kRemoved,
                                      Kind::kSettings}));
  ASSERT_EQ(b.changes.size(), 7u);
  EXPECT_EQ(b.changes[0].episode.episode_id, "ep-1");
  ASSERT_EQ(b.changes[1].entries.size(), 2u);
  EXPECT_EQ(b.changes[1].entries[1].id, ids[1]);
  EXPECT_EQ(b.changes[1].entries[0].value, (std::vector<float>{0, 0.5f}));
  EXPECT_EQ(b.changes[5].removed, ids);
  EXPECT_FLOAT_EQ(b.changes[6].default_t_hit, 0.8f);
  EXPECT_EQ(b.cursor.sequence, b.changes.back().sequence);
}

TEST_F(CacheReplicaTest, EvictionsAreChangesToo) {
  const ChangeCursor start = Read({}).cursor;
  const std::vector<EntryId> ids = CommitEpisode("ep-1", {0, 1, 2});
  NamespaceUpdate cut;
  cut.capacity = 1;
  ASSERT_TRUE(cache_->UpdateNamespace(kNs, cut).ok());
  const ChangeBatch b = Read(start);
  ASSERT_FALSE(b.changes.empty());
  EXPECT_EQ(b.changes.back().kind, Kind::kRemoved);
  EXPECT_EQ(b.changes.back().removed.size(), 2u);  // LRU: the two oldest
}

TEST_F(CacheReplicaTest, AnotherEpochOrACursorTooFarBehindGetsASnapshot) {
  const ChangeCursor start = Read({}).cursor;
  EXPECT_TRUE(Read({start.epoch + 1, start.sequence}).snapshot);
  EXPECT_TRUE(Read({start.epoch, start.sequence + 5}).snapshot);  // ahead
  // More changes than the cache keeps (16,384): open that many episodes.
  for (int i = 0; i < 16400; ++i) {
    ASSERT_TRUE(cache_->OpenEpisode(kNs, {absl::StrCat("e", i), "arm", "t", kFp}).ok());
  }
  const ChangeBatch b = Read(start);
  EXPECT_TRUE(b.snapshot);
  EXPECT_EQ(b.open_episodes.size(), 16400u);
  EXPECT_EQ(b.cursor.sequence, start.sequence + 16400);
  // A recent cursor still continues.
  const ChangeBatch recent = Read({start.epoch, start.sequence + 16300});
  EXPECT_FALSE(recent.snapshot);
  EXPECT_EQ(recent.changes.size(), 100u);
}

TEST_F(CacheReplicaTest, AWaitingReaderWakesOnTheNextChange) {
  const ChangeCursor start = Read({}).cursor;
  absl::StatusOr<ChangeBatch> got;
  std::thread reader([&] {
    got = cache_->ReadChanges(kNs, kFp, start, 10, absl::Seconds(30));
  });
  ASSERT_TRUE(cache_->OpenEpisode(kNs, {"ep-w", "arm", "t", kFp}).ok());
  reader.join();  // returns at the change, long before 30 s
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->changes.size(), 1u);
  EXPECT_EQ(got->changes[0].episode.episode_id, "ep-w");
}

TEST_F(CacheReplicaTest, AWrongFingerprintIsRefused) {
  auto b = cache_->ReadChanges(kNs, "fp-other", {}, 10, absl::ZeroDuration());
  EXPECT_TRUE(absl::IsFailedPrecondition(b.status())) << b.status();
  auto r = cache_->ReportLookups(kNs, "fp-other", {});
  EXPECT_TRUE(absl::IsFailedPrecondition(r)) << r;
}

TEST_F(CacheReplicaTest, ReportedLookupsCountAsTheCachesOwn) {
  const std::vector<EntryId> ids = CommitEpisode("ep-1", {0, 1});
  ASSERT_TRUE(cache_->OpenEpisode(kNs, {"ep-run", "arm-1", "t", kFp}).ok());
  ReportedLookup hit{true, ids[0], 0.95f, true, {"ep-run", "arm-1", 3}};
  ReportedLookup miss{false, 0, 0, true, {"ep-run", "arm-1", 4}};
  ASSERT_TRUE(cache_->ReportLookups(kNs, kFp, {hit, miss}).ok());
  auto stats = cache_->GetStats(kNs);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->hits, 1);
  EXPECT_EQ(stats->misses, 1);
  EXPECT_NEAR(stats->hit_similarity_sum, 0.95, 1e-6);
  auto ep = cache_->GetEpisode(kNs, "ep-run");
  ASSERT_TRUE(ep.ok());
  EXPECT_EQ(ep->counts.steps, 2);
  EXPECT_EQ(ep->counts.hits, 1);
  // The reported hit made ids[0] the most recent: an eviction to one
  // entry keeps it (LRU).
  NamespaceUpdate cut;
  cut.capacity = 1;
  ASSERT_TRUE(cache_->UpdateNamespace(kNs, cut).ok());
  auto found = cache_->Lookup(kNs, kFp, AxisKey(0), {});
  ASSERT_TRUE(found.ok());
  EXPECT_TRUE(found->hit);
  EXPECT_EQ(found->entry_id, ids[0]);
}

TEST_F(CacheReplicaTest, AReportNamingAnEvictedEntryIsHarmless) {
  const std::vector<EntryId> ids = CommitEpisode("ep-1", {0});
  PurgeFilter purge;
  purge.episode_id = "ep-1";
  ASSERT_TRUE(cache_->Purge(kNs, purge).ok());
  ASSERT_TRUE(cache_->ReportLookups(kNs, kFp, {{true, ids[0], 1.0f, true, {}}}).ok());
  EXPECT_EQ(cache_->GetStats(kNs)->entries, 0);
}

}  // namespace
}  // namespace actioncache::cache
