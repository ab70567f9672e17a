// A near cache (client/near_cache.h) against the real cache_service on
// 127.0.0.1: it starts from a snapshot, sees commits, purges and episodes
// through the change stream, answers lookups itself, reports them back,
// keeps serving while the service is stopped or killed, continues from its
// sequence after a pause and from a new snapshot after a restart.
// Every wait is a bounded poll; nothing here asserts a duration.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <functional>
#include <optional>
#include <thread>

#include "actioncache/client/near_cache.h"
#include "actioncache/client/server_process.h"
#include "cache_service_process.h"
#include "support/cache_episodes.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "near";
constexpr char kFp[] = "fp-near";
constexpr int kDim = 8;

std::vector<float> AxisKey(int i) {
  std::vector<float> k(kDim, 0.0f);
  k[i % kDim] = 1.0f;
  return k;
}

// Polls `done` every 20 ms for up to `limit`.
bool Eventually(const std::function<bool()>& done,
                absl::Duration limit = absl::Seconds(15)) {
  const absl::Time end = absl::Now() + limit;
  while (absl::Now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

class NearCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    port_ = client::PickFreePort();
    ASSERT_TRUE(service_.Start(port_).ok());
    central_ = service_.Client();
    cache::NamespaceConfig config;
    config.key_space_fingerprint = kFp;
    config.key_dim = kDim;
    config.value_shape = {2};
    config.capacity = 100;
    config.default_t_hit = 0.9f;
    ASSERT_TRUE(central_->CreateNamespace(kNs, config).ok());
  }

  // Reconnects after 100-200 ms, or after `backoff` where given.
  std::unique_ptr<client::NearCache> Near(
      std::optional<absl::Duration> backoff = std::nullopt) {
    client::NearCacheOptions o;
    o.remote.channel.target = service_.target();
    o.ns = kNs;
    o.report_interval = absl::Milliseconds(20);
    o.reconnect_min = backoff.value_or(absl::Milliseconds(100));
    o.reconnect_max = backoff.value_or(absl::Milliseconds(200));
    return client::NewNearCache(o);
  }

  // Commits one step on `axis` for a new episode of arm-1.
  cache::EntryId Commit(const std::string& episode, int axis) {
    EXPECT_TRUE(StageAs(*central_, kNs, kFp, episode,
                        {{0, AxisKey(axis), {float(axis), 1}}})
                    .ok());
    auto r = CommitAs(*central_, kNs, episode, episode);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() && !r->entry_ids.empty() ? r->entry_ids[0] : 0;
  }

  bool Hits(cache::Cache& c, int axis) {
    auto r = c.Lookup(kNs, kFp, AxisKey(axis), {});
    return r.ok() && r->hit;
  }

  std::string dir_ = MakeTempDir("near_cache_");
  CacheServiceProcess service_{dir_};
  int port_ = 0;
  std::unique_ptr<cache::Cache> central_;
};

TEST_F(NearCacheTest, FollowsCommitsAndPurgesAndAnswersLocally) {
  const cache::EntryId first = Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  auto hit = near->Lookup(kNs, kFp, AxisKey(1), {});
  ASSERT_TRUE(hit.ok()) << hit.status();
  EXPECT_TRUE(hit->hit);
  EXPECT_EQ(hit->entry_id, first);
  EXPECT_EQ(hit->value, (std::vector<float>{1, 1}));
  EXPECT_EQ(near->status().lookups_local, 1);

  Commit("ep-2", 2);
  EXPECT_TRUE(Eventually([&] { return Hits(*near, 2); }));
  cache::PurgeFilter purge;
  purge.episode_id = "ep-1";
  ASSERT_TRUE(central_->Purge(kNs, purge).ok());
  EXPECT_TRUE(Eventually([&] { return !Hits(*near, 1); }));
  // The same answers as the service's own, for hits and misses alike.
  for (int axis = 0; axis < kDim; ++axis) {
    auto a = near->Lookup(kNs, kFp, AxisKey(axis), {});
    auto b = central_->Lookup(kNs, kFp, AxisKey(axis), {});
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->hit, b->hit) << axis;
    EXPECT_EQ(a->entry_id, b->entry_id) << axis;
    EXPECT_FLOAT_EQ(a->similarity, b->similarity) << axis;
  }
  EXPECT_EQ(near->status().snapshots, 1);
}

TEST_F(NearCacheTest, KnowsWhichEpisodesAreOpenAndReportsItsLookups) {
  const cache::EntryId id = Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  ASSERT_TRUE(central_->OpenEpisode(kNs, {"ep-run", "arm-1", "t", kFp}).ok());
  cache::LookupOptions tagged;
  tagged.steps = {{"ep-run", "arm-1", 0}, {"ep-run", "arm-2", 1}};
  std::vector<float> keys = AxisKey(1);
  const std::vector<float> miss = AxisKey(5);
  keys.insert(keys.end(), miss.begin(), miss.end());
  std::vector<cache::LookupResult> r;
  // Until the stream brings the episode the service answers; then the
  // replica does.
  ASSERT_TRUE(Eventually([&] {
    const int64_t local = near->status().lookups_local;
    auto got = near->LookupBatch(kNs, kFp, keys, tagged);
    if (got.ok()) r = *got;
    return got.ok() && r[0].episode_open &&
           near->status().lookups_local == local + 2;
  }));
  EXPECT_TRUE(r[0].hit);
  EXPECT_EQ(r[0].entry_id, id);
  EXPECT_FALSE(r[1].episode_open);  // not arm-2's episode
  // The service counts the replica's lookups as its own.
  EXPECT_TRUE(Eventually([&] {
    auto ep = central_->GetEpisode(kNs, "ep-run");
    return ep.ok() && ep->counts.steps == 1 && ep->counts.hits == 1;
  }));
  EXPECT_TRUE(Eventually([&] {
    auto stats = central_->GetStats(kNs);
    return stats.ok() && stats->hits >= 1 && stats->misses >= 1;
  }));
  // Counted once the report's answer is back, after the service applied it.
  EXPECT_TRUE(Eventually([&] { return near->status().reports_sent > 0; }));
}

TEST_F(NearCacheTest, AnEpisodeOpenedThroughItIsOpenAtOnce) {
  Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  ASSERT_TRUE(near->OpenEpisode(kNs, {"ep-here", "arm-1", "t", kFp}).ok());
  cache::LookupOptions tagged;
  tagged.steps = {{"ep-here", "arm-1", 0}};
  auto r = near->LookupBatch(kNs, kFp, AxisKey(1), tagged);  // no wait
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE((*r)[0].episode_open);
  EXPECT_TRUE((*r)[0].hit);
}

// An episode opened through another policy server, which the replica has
// not seen (here: it is cut off from the stream, waiting out a long
// backoff): the step's lookup goes to the service, which says the episode
// is open, so the step is staged and counted.
TEST_F(NearCacheTest, AnEpisodeItHasNotSeenOpenIsAskedOfTheService) {
  Commit("ep-1", 1);
  auto near = Near(/*backoff=*/absl::Seconds(60));
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  ASSERT_TRUE(service_.Stop(SIGKILL).ok());
  ASSERT_TRUE(Eventually([&] { return !near->status().connected; }));
  ASSERT_TRUE(service_.Start(port_).ok());
  ASSERT_TRUE(Eventually([&] {
    return central_->OpenEpisode(kNs, {"ep-elsewhere", "arm-1", "t", kFp}).ok();
  }));
  ASSERT_FALSE(near->status().connected);  // it cannot have seen the episode
  cache::LookupOptions tagged;
  tagged.steps = {{"ep-elsewhere", "arm-1", 0}};
  auto r = near->LookupBatch(kNs, kFp, AxisKey(1), tagged);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE((*r)[0].episode_open);
  EXPECT_TRUE((*r)[0].hit);
  EXPECT_EQ(near->status().lookups_unknown_episode, 1);
  auto ep = central_->GetEpisode(kNs, "ep-elsewhere");
  ASSERT_TRUE(ep.ok()) << ep.status();
  EXPECT_EQ(ep->counts.steps, 1);  // counted by the service, once
  // A lookup without steps stays local meanwhile.
  const int64_t local = near->status().lookups_local;
  EXPECT_TRUE(Hits(*near, 1));
  EXPECT_EQ(near->status().lookups_local, local + 1);
}

// A robot predicting under an episode id that was never opened: the
// service is asked once, then the replica answers (not open) itself.
TEST_F(NearCacheTest, AnEpisodeTheServiceSaysIsNotOpenIsAskedOnce) {
  Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  cache::LookupOptions tagged;
  tagged.steps = {{"ep-never-opened", "arm-1", 0}};
  for (int i = 0; i < 3; ++i) {
    auto r = near->LookupBatch(kNs, kFp, AxisKey(1), tagged);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE((*r)[0].episode_open);
    EXPECT_TRUE((*r)[0].hit);
  }
  const client::ReplicaStatus s = near->status();
  EXPECT_EQ(s.lookups_unknown_episode, 1);
  EXPECT_EQ(s.lookups_local, 2);
  // Opened later (elsewhere): the stream's news replaces the service's.
  ASSERT_TRUE(central_->OpenEpisode(kNs, {"ep-never-opened", "arm-1", "t", kFp}).ok());
  EXPECT_TRUE(Eventually([&] {
    auto r = near->LookupBatch(kNs, kFp, AxisKey(1), tagged);
    return r.ok() && (*r)[0].episode_open;
  }));
}

TEST_F(NearCacheTest, ServesThroughAPauseAndContinuesFromItsSequence) {
  Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  const uint64_t epoch = near->status().epoch;
  ASSERT_TRUE(service_.Signal(SIGSTOP).ok());
  // Still answering, from what it has, and saying it is stale.
  EXPECT_TRUE(Eventually([&] {
    auto r = near->Lookup(kNs, kFp, AxisKey(1), {});
    return r.ok() && r->hit && r->replica_staleness > absl::ZeroDuration();
  }));
  EXPECT_GT(near->status().staleness, absl::ZeroDuration());
  // The silent stream is cut, so the replica reconnects once it can.
  EXPECT_TRUE(Eventually([&] { return !near->status().connected; }));
  ASSERT_TRUE(service_.Signal(SIGCONT).ok());
  Commit("ep-2", 2);
  EXPECT_TRUE(Eventually([&] { return Hits(*near, 2); }));
  EXPECT_TRUE(Eventually([&] {
    return near->status().staleness == absl::ZeroDuration();
  }));
  const client::ReplicaStatus s = near->status();
  EXPECT_EQ(s.epoch, epoch);
  EXPECT_EQ(s.snapshots, 1);  // continued, no new snapshot
  EXPECT_GE(s.reconnects, 1);
}

TEST_F(NearCacheTest, ServesThroughAKillAndResyncsAfterTheRestart) {
  Commit("ep-1", 1);
  auto near = Near();
  ASSERT_TRUE(Eventually([&] { return near->status().synced; }));
  const uint64_t epoch = near->status().epoch;
  ASSERT_TRUE(service_.Stop(SIGKILL).ok());
  EXPECT_TRUE(Eventually([&] { return !near->status().connected; }));
  EXPECT_TRUE(Hits(*near, 1));  // from what it has
  ASSERT_TRUE(service_.Start(port_).ok());
  Commit("ep-2", 2);
  EXPECT_TRUE(Eventually([&] { return Hits(*near, 2); }));
  const client::ReplicaStatus s = near->status();
  EXPECT_NE(s.epoch, epoch);  // a new epoch, from a new snapshot
  EXPECT_EQ(s.snapshots, 2);
  EXPECT_EQ(s.entries, 2);
}

TEST_F(NearCacheTest, OtherNamespacesAndCallsGoToTheService) {
  auto near = Near();
  auto other = near->Lookup("elsewhere", kFp, AxisKey(1), {});
  EXPECT_TRUE(absl::IsNotFound(other.status())) << other.status();
  auto wrong = near->Lookup(kNs, "fp-other", AxisKey(1), {});
  EXPECT_TRUE(absl::IsFailedPrecondition(wrong.status())) << wrong.status();
  ASSERT_TRUE(StageAs(*near, kNs, kFp, "ep-via-near", {{0, AxisKey(3), {3, 3}}}).ok());
  ASSERT_TRUE(CommitAs(*near, kNs, "ep-via-near", "r").ok());
  EXPECT_TRUE(Hits(*central_, 3));
}

}  // namespace
}  // namespace actioncache::testing
