// Trace replay: known evictions on a hand-made trace, and Belady's
// reference never below the online policies when keys match exactly.
#include "actioncache/eval/trace_replay.h"

#include <gtest/gtest.h>

#include "actioncache/common/splitmix64.h"

namespace actioncache::eval {
namespace {

constexpr int kDim = 64;

std::vector<float> Axis(int i) {
  std::vector<float> v(kDim, 0.0f);
  v[i % kDim] = 1.0f;
  return v;
}

TraceEvent Look(int i) { return {TraceEvent::kLookup, {Axis(i)}}; }
TraceEvent Commit(int i) { return {TraceEvent::kCommit, {Axis(i)}}; }

ReplayOptions With(cache::PolicyKind p, int64_t capacity = 2) {
  ReplayOptions o;
  o.capacity = capacity;
  o.t_hit = 0.9f;
  o.policy = p;
  return o;
}

TEST(TraceReplayTest, HandMadeTraceHasTheKnownEvictions) {
  // A, B committed; A hit twice; C committed (evicts one); then A and B.
  const std::vector<TraceEvent> trace = {Commit(0), Commit(1), Look(0),
                                         Look(0),   Commit(2), Look(0),
                                         Look(1)};
  // LRU and LFU keep A (recent and frequent) and evict B.
  for (auto p : {cache::PolicyKind::kLru, cache::PolicyKind::kLfu}) {
    const ReplayResult r = Replay(trace, kDim, With(p));
    EXPECT_EQ(r.lookups, 4);
    EXPECT_EQ(r.hits, 3) << cache::PolicyName(p);  // A, A, A; B evicted
    EXPECT_EQ(r.evictions, 1);
  }
  // FIFO evicts A, the oldest, despite its hits.
  const ReplayResult fifo = Replay(trace, kDim, With(cache::PolicyKind::kFifo));
  EXPECT_EQ(fifo.hits, 3);  // A, A, then B; the last A misses
  const std::vector<TraceEvent> probe = {Commit(0), Commit(1), Look(0),
                                         Commit(2), Look(0)};
  EXPECT_EQ(Replay(probe, kDim, With(cache::PolicyKind::kFifo)).hits, 1);
  EXPECT_EQ(Replay(probe, kDim, With(cache::PolicyKind::kLru)).hits, 2);
}

TEST(TraceReplayTest, ThresholdDecidesHits) {
  std::vector<float> near = Axis(0);
  near[1] = 0.5f;  // cosine 0.894 to axis 0
  const std::vector<TraceEvent> trace = {Commit(0),
                                         {TraceEvent::kLookup, {near}}};
  ReplayOptions o = With(cache::PolicyKind::kLru);
  o.t_hit = 0.85f;
  EXPECT_EQ(Replay(trace, kDim, o).hits, 1);
  o.t_hit = 0.95f;
  EXPECT_EQ(Replay(trace, kDim, o).hits, 0);
  o.t_hit = 0.85f;
  EXPECT_NEAR(Replay(trace, kDim, o).mean_hit_similarity(), 0.894, 1e-3);
}

// Skewed traffic over 40 items, capacity 8: a miss is followed by the
// item's commit, as after a successful episode.
std::vector<TraceEvent> SkewedTrace() {
  SplitMix64 rng(3);
  std::vector<TraceEvent> trace;
  for (int i = 0; i < 2000; ++i) {
    const int item = static_cast<int>(rng.Uniform(rng.Uniform(40) + 1));
    trace.push_back(Look(item));
    trace.push_back(Commit(item));
  }
  return trace;
}

TEST(TraceReplayTest, BeladyIsAnUpperReferenceForExactMatches) {
  const std::vector<TraceEvent> trace = SkewedTrace();
  ReplayOptions b = With(cache::PolicyKind::kLru, 8);
  b.policy = std::nullopt;
  const double belady = Replay(trace, kDim, b).hit_rate();
  for (auto p : {cache::PolicyKind::kLru, cache::PolicyKind::kLfu,
                 cache::PolicyKind::kFifo, cache::PolicyKind::kRandom}) {
    const double online = Replay(trace, kDim, With(p, 8)).hit_rate();
    EXPECT_GE(belady, online) << cache::PolicyName(p);
    EXPECT_GT(online, 0.05) << cache::PolicyName(p);
  }
  EXPECT_LT(belady, 1.0);
}

}  // namespace
}  // namespace actioncache::eval
