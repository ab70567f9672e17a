// Semantics of the embedded cache (DESIGN section 6), through LocalCache.
#include "actioncache/cache/local_cache.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>
#include <thread>

#include "absl/synchronization/mutex.h"

#include "actioncache/common/clock.h"
#include "../support/cache_episodes.h"

namespace actioncache::cache {
namespace {

using ::actioncache::testing::AbortAs;
using ::actioncache::testing::CommitAs;
using ::actioncache::testing::StageAs;

constexpr char kNs[] = "pi05";
constexpr char kFp[] = "fp-1";
constexpr int kDim = 16;

NamespaceConfig SmallConfig(int64_t capacity = 100,
                            PolicyKind policy = PolicyKind::kLru) {
  NamespaceConfig c;
  c.key_space_fingerprint = kFp;
  c.key_dim = kDim;
  c.value_shape = {2, 3};
  c.tau_levels = {0.9f};
  c.capacity = capacity;
  c.policy = policy;
  c.default_t_hit = 0.9f;
  return c;
}

// A unit basis-like key: mostly axis `i`, so distinct i are orthogonal.
std::vector<float> AxisKey(int i, float scale = 1.0f) {
  std::vector<float> k(kDim, 0.0f);
  k[i % kDim] = scale;
  return k;
}

std::vector<float> Value(float v) { return std::vector<float>(6, v); }

StagedEntry Entry(int64_t step, int axis, float v) {
  return StagedEntry{step, AxisKey(axis), Value(v)};
}

class CacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = ::testing::TempDir() + "/cache_test_" +
            std::to_string(std::random_device{}()) + ".db";
    Reopen();
    ASSERT_TRUE(cache_->CreateNamespace(kNs, SmallConfig()).ok());
  }
  void TearDown() override {
    cache_.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::remove((path_ + suffix).c_str());
    }
  }
  void Reopen(StoreObserver observer = nullptr) {
    cache_.reset();
    CacheOptions o;
    o.store_observer = std::move(observer);
    o.db_path = path_;
    o.clock = &clock_;
    o.default_pending_ttl = absl::Seconds(60);
    auto c = OpenLocalCache(o);
    ASSERT_TRUE(c.ok()) << c.status();
    cache_ = std::move(*c);
  }
  LookupResult Find(int axis, LookupOptions o = {}) {
    auto r = cache_->Lookup(kNs, kFp, AxisKey(axis), o);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : LookupResult{};
  }
  void StageAndCommit(const std::string& ep, std::vector<StagedEntry> e) {
    ASSERT_TRUE(StageAs(*cache_, kNs, kFp, ep, std::move(e)).ok());
    ASSERT_TRUE(CommitAs(*cache_, kNs, ep, "req-" + ep).ok());
  }

  ManualClock clock_{absl::FromUnixSeconds(1'700'000'000)};
  std::string path_;
  std::unique_ptr<LocalCache> cache_;
};

TEST_F(CacheTest, EmptyNamespaceMisses) {
  LookupResult r = Find(0);
  EXPECT_FALSE(r.hit);
  EXPECT_EQ(r.entry_id, 0u);
}

TEST_F(CacheTest, PendingEntriesAreInvisibleUntilCommit) {
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep1", {Entry(0, 1, 0.5f)}).ok());
  EXPECT_FALSE(Find(1).hit);
  auto commit = CommitAs(*cache_, kNs, "ep1", "r1");
  ASSERT_TRUE(commit.ok()) << commit.status();
  ASSERT_EQ(commit->entry_ids.size(), 1u);
  LookupResult r = Find(1);
  EXPECT_TRUE(r.hit);
  EXPECT_EQ(r.entry_id, commit->entry_ids[0]);
  EXPECT_NEAR(r.similarity, 1.0f, 1e-6);
  EXPECT_EQ(r.value, Value(0.5f));
}

TEST_F(CacheTest, HitRuleUsesThresholdAndOverride) {
  StageAndCommit("ep1", {Entry(0, 1, 1.0f)});
  std::vector<float> q = AxisKey(1);
  q[2] = 1.0f;  // cosine 1/sqrt(2) = 0.707 to axis 1
  auto r = cache_->Lookup(kNs, kFp, q, {});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->hit);
  EXPECT_NEAR(r->similarity, 0.7071f, 1e-3);
  LookupOptions lower;
  lower.t_hit = 0.7f;
  r = cache_->Lookup(kNs, kFp, q, lower);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->hit);
  EXPECT_FLOAT_EQ(r->t_hit, 0.7f);
}

TEST_F(CacheTest, PrefillAlwaysMissesAndCountsMiss) {
  StageAndCommit("ep1", {Entry(0, 1, 1.0f)});
  LookupOptions prefill;
  prefill.prefill = true;
  LookupResult r = Find(1, prefill);
  EXPECT_FALSE(r.hit);
  EXPECT_GT(r.similarity, 0.99f);
  auto stats = cache_->GetStats(kNs);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->misses, 1);
  EXPECT_EQ(stats->hits, 0);
}

TEST_F(CacheTest, CommitIsAllOrNothingAndIdempotent) {
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep", {Entry(0, 1, 1.f)}).ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep", {Entry(1, 2, 2.f)}).ok());
  // Restaging a step replaces it rather than adding a duplicate.
  auto pending = StageAs(*cache_, kNs, kFp, "ep", {Entry(1, 3, 3.f)});
  ASSERT_TRUE(pending.ok());
  EXPECT_EQ(*pending, 2);
  auto first = CommitAs(*cache_, kNs, "ep", "r");
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(first->replayed);
  auto again = CommitAs(*cache_, kNs, "ep", "r");
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->replayed);
  EXPECT_EQ(again->entry_ids, first->entry_ids);
  EXPECT_TRUE(Find(1).hit);
  EXPECT_FALSE(Find(2).hit);
  EXPECT_TRUE(Find(3).hit);
  EXPECT_EQ(cache_->GetStats(kNs)->entries, 2);
  EXPECT_EQ(cache_->GetStats(kNs)->commits, 1);
}

TEST_F(CacheTest, AbortDiscardsAndCommitAfterAbortFails) {
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep", {Entry(0, 1, 1.f)}).ok());
  auto abort = AbortAs(*cache_, kNs, "ep", "a");
  ASSERT_TRUE(abort.ok());
  EXPECT_EQ(abort->discarded, 1);
  EXPECT_TRUE(AbortAs(*cache_, kNs, "ep", "a")->replayed);
  EXPECT_EQ(CommitAs(*cache_, kNs, "ep", "c").status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "ep", {Entry(1, 1, 1.f)}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_FALSE(Find(1).hit);
  EXPECT_EQ(cache_->GetStats(kNs)->aborts, 1);
}

TEST_F(CacheTest, StoreObserverSeesEachDurableWriteOnce) {
  struct Seen {
    absl::Mutex mu;
    std::vector<std::string> writes;
  };
  auto seen = std::make_shared<Seen>();
  Reopen([seen](StoreWrite write, absl::Duration took, bool ok) {
    absl::MutexLock lock(&seen->mu);
    seen->writes.push_back(std::string(StoreWriteName(write)) +
                           (ok && took >= absl::ZeroDuration() ? "" : "!"));
  });
  StageAndCommit("ep", {Entry(0, 1, 1.f)});
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "bad", {Entry(0, 2, 1.f)}).ok());
  ASSERT_TRUE(AbortAs(*cache_, kNs, "bad", "a").ok());
  EXPECT_TRUE(AbortAs(*cache_, kNs, "bad", "a")->replayed);  // no write
  EXPECT_TRUE(Find(1).hit);                                  // reads: none
  ASSERT_TRUE(cache_->Checkpoint().ok());
  absl::MutexLock lock(&seen->mu);
  EXPECT_EQ(seen->writes, (std::vector<std::string>{"commit", "outcome",
                                                    "checkpoint"}));
}

TEST_F(CacheTest, AbortAfterCommitFails) {
  StageAndCommit("ep", {Entry(0, 1, 1.f)});
  EXPECT_EQ(AbortAs(*cache_, kNs, "ep", "").status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(CacheTest, UnknownEpisodeAndNamespaceAreNotFound) {
  EXPECT_EQ(CommitAs(*cache_, kNs, "nope", "").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(AbortAs(*cache_, kNs, "nope", "").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(cache_->GetEpisode(kNs, "nope").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(cache_->Lookup("other", kFp, AxisKey(1), {}).status().code(),
            absl::StatusCode::kNotFound);
}

TEST_F(CacheTest, ANameNoNamespaceCanHaveIsInvalidNotUnknown) {
  for (const std::string name : {std::string(""), std::string("n\xc3\xa9"),
                                 std::string(65, 'a'), std::string("a b")}) {
    EXPECT_EQ(cache_->GetNamespace(name).status().code(),
              absl::StatusCode::kInvalidArgument) << name;
    EXPECT_EQ(cache_->Lookup(name, kFp, AxisKey(1), {}).status().code(),
              absl::StatusCode::kInvalidArgument) << name;
    EXPECT_EQ(cache_->DropNamespace(name).status().code(),
              absl::StatusCode::kInvalidArgument) << name;
  }
}

TEST_F(CacheTest, BadInputIsRejected) {
  using absl::StatusCode;
  auto code = [&](std::vector<float> key) {
    return cache_->Lookup(kNs, kFp, key, {}).status().code();
  };
  EXPECT_EQ(code(std::vector<float>(kDim - 1, 1.f)),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(code(std::vector<float>(kDim, 0.f)), StatusCode::kInvalidArgument);
  std::vector<float> nan_key = AxisKey(1);
  nan_key[3] = std::nanf("");
  EXPECT_EQ(code(nan_key), StatusCode::kInvalidArgument);
  EXPECT_EQ(cache_->Lookup(kNs, "fp-2", AxisKey(1), {}).status().code(),
            StatusCode::kFailedPrecondition);
  LookupOptions bad_t;
  bad_t.t_hit = 1.5f;
  EXPECT_EQ(cache_->Lookup(kNs, kFp, AxisKey(1), bad_t).status().code(),
            StatusCode::kInvalidArgument);
  StagedEntry short_value{0, AxisKey(1), std::vector<float>(5, 1.f)};
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "ep", {short_value}).status().code(),
            StatusCode::kInvalidArgument);
  StagedEntry inf_value = Entry(0, 1, std::numeric_limits<float>::infinity());
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "ep", {inf_value}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "", {Entry(0, 1, 1.f)}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, std::string(129, 'e'), {Entry(0, 1, 1.f)})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "ep", {}).status().code(),
            StatusCode::kInvalidArgument);
  // Nothing of the above reached the pending buffers.
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 0);
}

TEST_F(CacheTest, CreateNamespaceIsIdempotentButRefusesOtherConfig) {
  EXPECT_TRUE(cache_->CreateNamespace(kNs, SmallConfig()).ok());
  EXPECT_EQ(cache_->CreateNamespace(kNs, SmallConfig(5)).status().code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(cache_->CreateNamespace("bad name", SmallConfig()).status().code(),
            absl::StatusCode::kInvalidArgument);
  NamespaceConfig bad = SmallConfig();
  bad.key_dim = 0;
  EXPECT_EQ(cache_->CreateNamespace("x", bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(CacheTest, EvictsByPolicyToStayWithinCapacity) {
  ASSERT_TRUE(cache_->CreateNamespace("small", SmallConfig(2)).ok());
  auto stage = [&](const std::string& ep, int axis) {
    ASSERT_TRUE(StageAs(*cache_, "small", kFp, ep, {Entry(0, axis, 1.f)}).ok());
    ASSERT_TRUE(CommitAs(*cache_, "small", ep, "").ok());
  };
  stage("a", 1);
  stage("b", 2);
  // Hit entry 1 so LRU keeps it and evicts 2.
  ASSERT_TRUE(cache_->Lookup("small", kFp, AxisKey(1), {})->hit);
  stage("c", 3);
  EXPECT_TRUE(cache_->Lookup("small", kFp, AxisKey(1), {})->hit);
  EXPECT_FALSE(cache_->Lookup("small", kFp, AxisKey(2), {})->hit);
  EXPECT_TRUE(cache_->Lookup("small", kFp, AxisKey(3), {})->hit);
  auto stats = cache_->GetStats("small");
  EXPECT_EQ(stats->entries, 2);
  EXPECT_EQ(stats->evictions, 1);
}

TEST_F(CacheTest, ReadOnlyLookupsDoNotChangeEvictionOrder) {
  ASSERT_TRUE(cache_->CreateNamespace("small", SmallConfig(2)).ok());
  auto stage = [&](const std::string& ep, int axis) {
    ASSERT_TRUE(StageAs(*cache_, "small", kFp, ep, {Entry(0, axis, 1.f)}).ok());
    ASSERT_TRUE(CommitAs(*cache_, "small", ep, "").ok());
  };
  stage("a", 1);
  stage("b", 2);
  LookupOptions ro;
  ro.read_only = true;
  ASSERT_TRUE(cache_->Lookup("small", kFp, AxisKey(1), ro)->hit);
  stage("c", 3);  // LRU still evicts 1: the read-only hit did not count
  EXPECT_FALSE(cache_->Lookup("small", kFp, AxisKey(1), ro)->hit);
}

TEST_F(CacheTest, ReadOnlyNamespaceRefusesWrites) {
  NamespaceUpdate u;
  u.read_only = true;
  ASSERT_TRUE(cache_->UpdateNamespace(kNs, u).ok());
  EXPECT_EQ(StageAs(*cache_, kNs, kFp, "ep", {Entry(0, 1, 1.f)}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(CacheTest, LoweringCapacityEvicts) {
  for (int i = 0; i < 5; ++i) {
    StageAndCommit("ep" + std::to_string(i), {Entry(0, i, 1.f)});
  }
  NamespaceUpdate u;
  u.capacity = 3;
  ASSERT_TRUE(cache_->UpdateNamespace(kNs, u).ok());
  EXPECT_EQ(cache_->GetStats(kNs)->entries, 3);
  EXPECT_FALSE(Find(0).hit);  // LRU: the two oldest left
  EXPECT_FALSE(Find(1).hit);
  EXPECT_TRUE(Find(4).hit);
}

TEST_F(CacheTest, PendingBuffersExpireAfterTtl) {
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "slow", {Entry(0, 1, 1.f)}).ok());
  clock_.Advance(absl::Seconds(30));
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "fresh", {Entry(0, 2, 1.f)}).ok());
  clock_.Advance(absl::Seconds(31));
  auto expired = cache_->ExpirePending();
  ASSERT_TRUE(expired.ok());
  EXPECT_EQ(*expired, 1);
  EXPECT_EQ(CommitAs(*cache_, kNs, "slow", "").status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(cache_->GetEpisode(kNs, "slow")->state, EpisodeState::kExpired);
  EXPECT_EQ(cache_->GetEpisode(kNs, "fresh")->state, EpisodeState::kPending);
  EXPECT_TRUE(CommitAs(*cache_, kNs, "fresh", "").ok());
  EXPECT_EQ(cache_->GetStats(kNs)->expired, 1);
}

TEST_F(CacheTest, EpisodeLimitIsResourceExhausted) {
  NamespaceConfig c = SmallConfig();
  c.max_episode_entries = 2;
  ASSERT_TRUE(cache_->CreateNamespace("lim", c).ok());
  ASSERT_TRUE(
      StageAs(*cache_, "lim", kFp, "ep", {Entry(0, 1, 1.f), Entry(1, 2, 1.f)})
          .ok());
  EXPECT_EQ(StageAs(*cache_, "lim", kFp, "ep", {Entry(2, 3, 1.f)}).status().code(),
            absl::StatusCode::kResourceExhausted);
}

TEST_F(CacheTest, CommittedStateSurvivesReopen) {
  StageAndCommit("ep1", {Entry(0, 1, 1.f), Entry(1, 2, 2.f)});
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep2", {Entry(0, 3, 3.f)}).ok());
  ASSERT_TRUE(AbortAs(*cache_, kNs, "ep2", "").ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep3", {Entry(0, 4, 4.f)}).ok());
  const EntryId id1 = Find(1).entry_id;
  Reopen();
  LookupResult r = Find(1);
  EXPECT_TRUE(r.hit);
  EXPECT_EQ(r.entry_id, id1);
  EXPECT_EQ(Find(2).value, Value(2.f));
  EXPECT_FALSE(Find(3).hit);  // aborted
  EXPECT_FALSE(Find(4).hit);  // pending buffers are not durable
  EXPECT_TRUE(CommitAs(*cache_, kNs, "ep1", "")->replayed);
  EXPECT_EQ(CommitAs(*cache_, kNs, "ep2", "").status().code(),
            absl::StatusCode::kFailedPrecondition);
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->commits, 1);
  EXPECT_EQ(stats->aborts, 1);
  EXPECT_EQ(stats->entries, 2);
  // Ids are never reused after a restart.
  StageAndCommit("ep4", {Entry(0, 5, 5.f)});
  EXPECT_GT(Find(5).entry_id, id1 + 1);
}

TEST_F(CacheTest, CheckpointRestoresEvictionOrderAcrossRestart) {
  ASSERT_TRUE(cache_->CreateNamespace("lfu", SmallConfig(2, PolicyKind::kLfu))
                  .ok());
  auto stage = [&](const std::string& ep, int axis) {
    ASSERT_TRUE(StageAs(*cache_, "lfu", kFp, ep, {Entry(0, axis, 1.f)}).ok());
    ASSERT_TRUE(CommitAs(*cache_, "lfu", ep, "").ok());
  };
  stage("a", 1);
  stage("b", 2);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(cache_->Lookup("lfu", kFp, AxisKey(1), {})->hit);
  }
  ASSERT_TRUE(cache_->Checkpoint().ok());
  Reopen();
  stage("c", 3);  // LFU evicts 2 (one access) and keeps 1 (four)
  EXPECT_TRUE(cache_->Lookup("lfu", kFp, AxisKey(1), {})->hit);
  EXPECT_FALSE(cache_->Lookup("lfu", kFp, AxisKey(2), {})->hit);
  EXPECT_EQ(cache_->GetStats("lfu")->hits, 4);
}

TEST_F(CacheTest, StatsCountHitsAndMeanSimilarity) {
  StageAndCommit("ep", {Entry(0, 1, 1.f)});
  Find(1);
  Find(1);
  Find(5);
  auto s = cache_->GetStats(kNs);
  EXPECT_EQ(s->hits, 2);
  EXPECT_EQ(s->misses, 1);
  EXPECT_NEAR(s->hit_rate(), 2.0 / 3, 1e-9);
  EXPECT_NEAR(s->mean_hit_similarity(), 1.0, 1e-6);
}

TEST_F(CacheTest, DropNamespaceRemovesEverything) {
  StageAndCommit("ep", {Entry(0, 1, 1.f)});
  auto dropped = cache_->DropNamespace(kNs);
  ASSERT_TRUE(dropped.ok());
  EXPECT_EQ(*dropped, 1);
  EXPECT_EQ(cache_->GetNamespace(kNs).status().code(),
            absl::StatusCode::kNotFound);
  Reopen();
  EXPECT_TRUE(cache_->ListNamespaces()->empty());
}

TEST_F(CacheTest, LookupBatchMatchesSingleLookups) {
  StageAndCommit("ep", {Entry(0, 1, 1.f), Entry(1, 2, 2.f)});
  std::vector<float> keys = AxisKey(1);
  std::vector<float> k2 = AxisKey(2), k3 = AxisKey(3);
  keys.insert(keys.end(), k2.begin(), k2.end());
  keys.insert(keys.end(), k3.begin(), k3.end());
  auto r = cache_->LookupBatch(kNs, kFp, keys, {});
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 3u);
  EXPECT_TRUE((*r)[0].hit);
  EXPECT_EQ((*r)[1].value, Value(2.f));
  EXPECT_FALSE((*r)[2].hit);
}

TEST_F(CacheTest, ConcurrentEpisodesCommitWithoutLossOrDuplicates) {
  constexpr int kThreads = 4, kEpisodes = 25;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int e = 0; e < kEpisodes; ++e) {
        const std::string ep = "t" + std::to_string(t) + "e" +
                               std::to_string(e);
        std::vector<StagedEntry> entries;
        for (int s = 0; s < 3; ++s) entries.push_back(Entry(s, s, 1.f));
        ASSERT_TRUE(StageAs(*cache_, kNs, kFp, ep, entries).ok());
        if (e % 2 == 0) {
          ASSERT_TRUE(CommitAs(*cache_, kNs, ep, "").ok());
        } else {
          ASSERT_TRUE(AbortAs(*cache_, kNs, ep, "").ok());
        }
        cache_->Lookup(kNs, kFp, AxisKey(e), {}).IgnoreError();
      }
    });
  }
  for (auto& th : threads) th.join();
  auto s = cache_->GetStats(kNs);
  const int commits = kThreads * ((kEpisodes + 1) / 2);
  EXPECT_EQ(s->commits, commits);
  EXPECT_EQ(s->aborts, kThreads * kEpisodes - commits);
  EXPECT_EQ(s->committed_entries_total, 3 * commits);
  EXPECT_EQ(s->entries, std::min<int64_t>(100, 3 * commits));
  EXPECT_EQ(s->pending_entries, 0);
}

}  // namespace
}  // namespace actioncache::cache
