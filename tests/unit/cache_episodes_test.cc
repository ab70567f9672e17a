// Episodes in the embedded cache: the owner recorded by OpenEpisode, the
// commit of exactly the expected steps (waiting for stages in flight), and
// the step and hit counts kept from tagged lookups.
#include <gtest/gtest.h>

#include <thread>

#include "actioncache/cache/local_cache.h"
#include "actioncache/common/clock.h"

namespace actioncache::cache {
namespace {

constexpr char kNs[] = "ns";
constexpr char kFp[] = "fp";
constexpr int kDim = 8;

std::vector<float> Axis(int i) {
  std::vector<float> k(kDim, 0.0f);
  k[i % kDim] = 1.0f;
  return k;
}

StagedEntry Entry(int64_t step, int axis) {
  return StagedEntry{step, Axis(axis), std::vector<float>(4, 0.5f)};
}

class CacheEpisodesTest : public ::testing::Test {
 protected:
  void SetUp() override { Reopen(1'000'000); }
  void Reopen(int64_t max_pending_entries) {
    cache_.reset();
    CacheOptions o;
    o.max_pending_entries = max_pending_entries;
    o.db_path = ":memory:";
    o.sync_full = false;
    o.clock = &clock_;
    o.default_pending_ttl = absl::Seconds(60);
    cache_ = std::move(*OpenLocalCache(o));
    NamespaceConfig c;
    c.key_space_fingerprint = kFp;
    c.key_dim = kDim;
    c.value_shape = {2, 2};
    c.default_t_hit = 0.9f;
    ASSERT_TRUE(cache_->CreateNamespace(kNs, c).ok());
  }
  absl::Status Open(const std::string& ep, const std::string& robot) {
    return cache_->OpenEpisode(kNs, {ep, robot, "press", kFp}).status();
  }
  absl::Status Stage(const std::string& ep, const std::string& robot,
                     std::vector<StagedEntry> e) {
    return cache_->Stage(kNs, kFp, {ep, robot}, std::move(e)).status();
  }
  absl::StatusOr<CommitResult> Commit(
      const std::string& ep, const std::string& robot,
      std::optional<std::vector<int64_t>> steps,
      absl::Duration wait = absl::ZeroDuration()) {
    return cache_->Commit(kNs, CommitRequest{ep, robot, "r-" + ep,
                                             std::move(steps), wait});
  }

  ManualClock clock_{absl::FromUnixSeconds(1'700'000'000)};
  std::unique_ptr<LocalCache> cache_;
};

TEST_F(CacheEpisodesTest, AStepNamedTwiceInOneStageCountsOnceInTheBudget) {
  Reopen(/*max_pending_entries=*/2);
  ASSERT_TRUE(Open("ep-1", "arm-1").ok());
  ASSERT_TRUE(Stage("ep-1", "arm-1", {Entry(0, 1), Entry(0, 2)}).ok());
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 1);
  ASSERT_TRUE(Commit("ep-1", "arm-1", std::nullopt).ok());
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 0);
  EXPECT_EQ(cache_->GetStats(kNs)->pending_episodes, 0);
  // The whole budget is free again.
  ASSERT_TRUE(Open("ep-2", "arm-1").ok());
  EXPECT_TRUE(Stage("ep-2", "arm-1", {Entry(0, 1), Entry(1, 2)}).ok());
  EXPECT_EQ(Stage("ep-2", "arm-1", {Entry(2, 3)}).code(),
            absl::StatusCode::kResourceExhausted);
}

TEST_F(CacheEpisodesTest, OnlyTheOwnerActsOnItsEpisode) {
  EXPECT_EQ(Stage("ep", "arm-1", {Entry(0, 0)}).code(),
            absl::StatusCode::kNotFound);  // never opened
  ASSERT_TRUE(Open("ep", "arm-1").ok());
  ASSERT_TRUE(Open("ep", "arm-1").ok());  // idempotent
  EXPECT_EQ(Open("ep", "arm-2").code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(Stage("ep", "arm-2", {Entry(0, 0)}).code(),
            absl::StatusCode::kPermissionDenied);
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(0, 0)}).ok());
  EXPECT_EQ(Commit("ep", "arm-2", std::nullopt).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(cache_->Abort(kNs, {"ep", "arm-2"}, "").status().code(),
            absl::StatusCode::kPermissionDenied);
  ASSERT_TRUE(Commit("ep", "arm-1", std::nullopt).ok());
  // Nor may another robot replay the outcome, or reopen the id.
  EXPECT_EQ(Commit("ep", "arm-2", std::nullopt).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(Commit("ep", "arm-1", std::nullopt)->replayed);
  EXPECT_EQ(Open("ep", "arm-1").code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(cache_->OpenEpisode(kNs, {"ep2", "arm-1", "", "other-fp"})
                .status()
                .code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(CacheEpisodesTest, CommitsExactlyTheExpectedSteps) {
  ASSERT_TRUE(Open("ep", "arm-1").ok());
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(0, 0), Entry(1, 1), Entry(2, 2)}).ok());
  auto c = Commit("ep", "arm-1", std::vector<int64_t>{2, 0});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->entry_ids.size(), 2u);
  EXPECT_EQ(c->discarded, 1);  // step 1: the robot never heard of it
  EXPECT_TRUE(cache_->Lookup(kNs, kFp, Axis(0), {})->hit);
  EXPECT_FALSE(cache_->Lookup(kNs, kFp, Axis(1), {})->hit);
  EXPECT_TRUE(cache_->Lookup(kNs, kFp, Axis(2), {})->hit);
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->pending_entries, 0);
  EXPECT_EQ(stats->pending_episodes, 0);
}

TEST_F(CacheEpisodesTest, WaitsForAStageStillInFlight) {
  ASSERT_TRUE(Open("ep", "arm-1").ok());
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(0, 0)}).ok());
  std::thread late([&] {
    absl::SleepFor(absl::Milliseconds(50));
    ASSERT_TRUE(Stage("ep", "arm-1", {Entry(1, 1)}).ok());
  });
  auto c = Commit("ep", "arm-1", std::vector<int64_t>{0, 1}, absl::Seconds(30));
  late.join();
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->entry_ids.size(), 2u);
}

TEST_F(CacheEpisodesTest, AStageThatNeverComesAbortsTheCommitAndKeepsTheEpisode) {
  ASSERT_TRUE(Open("ep", "arm-1").ok());
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(0, 0)}).ok());
  auto c = Commit("ep", "arm-1", std::vector<int64_t>{0, 1},
                  absl::Milliseconds(10));
  EXPECT_EQ(c.status().code(), absl::StatusCode::kAborted) << c.status();
  EXPECT_FALSE(cache_->Lookup(kNs, kFp, Axis(0), {})->hit);  // nothing applied
  auto ep = cache_->GetEpisode(kNs, "ep");
  EXPECT_EQ(ep->state, EpisodeState::kPending);
  EXPECT_EQ(ep->entries, 1);
  // Once the stage arrives, the same commit applies, whole.
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(1, 1)}).ok());
  auto again = Commit("ep", "arm-1", std::vector<int64_t>{0, 1});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->entry_ids.size(), 2u);
}

TEST_F(CacheEpisodesTest, AnEpisodeWithNothingStagedCommitsEmptyAndExpires) {
  ASSERT_TRUE(Open("empty", "arm-1").ok());
  auto c = Commit("empty", "arm-1", std::vector<int64_t>{});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(c->entry_ids.empty());
  ASSERT_TRUE(Open("idle", "arm-1").ok());
  clock_.Advance(absl::Seconds(61));
  EXPECT_EQ(*cache_->ExpirePending(), 1);
  EXPECT_EQ(cache_->GetEpisode(kNs, "idle")->state, EpisodeState::kExpired);
  EXPECT_EQ(cache_->GetStats(kNs)->expired, 1);
}

TEST_F(CacheEpisodesTest, TaggedLookupsCountTheOwnersStepsAndHits) {
  ASSERT_TRUE(Open("old", "arm-1").ok());
  ASSERT_TRUE(Stage("old", "arm-1", {Entry(0, 0)}).ok());
  ASSERT_TRUE(Commit("old", "arm-1", std::nullopt).ok());
  ASSERT_TRUE(Open("ep", "arm-2").ok());
  std::vector<float> keys = Axis(0);  // a hit
  const std::vector<float> miss = Axis(3);
  keys.insert(keys.end(), miss.begin(), miss.end());
  LookupOptions o;
  o.steps = {{"ep", "arm-2", 0}, {"ep", "arm-2", 1}};
  auto first = cache_->LookupBatch(kNs, kFp, keys, o);
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE((*first)[0].episode_open && (*first)[1].episode_open);
  o.steps = {{"ep", "arm-2", 1}, {"ep", "intruder", 2}};  // a retried step
  auto second = cache_->LookupBatch(kNs, kFp, keys, o);
  ASSERT_TRUE(second.ok());
  EXPECT_FALSE((*second)[1].episode_open);  // not the intruder's episode
  auto ep = cache_->GetEpisode(kNs, "ep");
  EXPECT_EQ(ep->counts.steps, 2);
  EXPECT_EQ(ep->counts.hits, 2);  // step 0, and step 1's retry hit
  EXPECT_EQ(ep->robot_id, "arm-2");
  EXPECT_EQ(ep->task, "press");
  auto a = cache_->Abort(kNs, {"ep", "arm-2"}, "a");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->counts.steps, 2);
  o.steps = {{"ep", "arm-2", 0}};
  EXPECT_EQ(cache_->LookupBatch(kNs, kFp, keys, o).status().code(),
            absl::StatusCode::kInvalidArgument);  // 2 keys, 1 step
}

TEST_F(CacheEpisodesTest, AStepNamedTwiceInOneStageIsOnePendingEntry) {
  ASSERT_TRUE(Open("ep", "arm-1").ok());
  ASSERT_TRUE(Stage("ep", "arm-1", {Entry(0, 0), Entry(0, 1)}).ok());
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 1);
  ASSERT_TRUE(Commit("ep", "arm-1", std::nullopt).ok());
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->pending_entries, 0);
  EXPECT_EQ(stats->entries, 1);
}

}  // namespace
}  // namespace actioncache::cache
