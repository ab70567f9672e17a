// PolicyEngine over a fake, analytic model and the embedded cache:
// commit-on-success hits, warm starts, N_hit = 0, bypass, read-only,
// fallback when the cache fails, batching and input validation.
#include "actioncache/engine/policy_engine.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <thread>

#include "actioncache/cache/local_cache.h"

namespace actioncache::engine {
namespace {

constexpr char kNs[] = "engine-test";

// state [4] -> key_source = state repeated 16 times (D = 64);
// velocity = -x + mean(state) + tau. H = 2, A = 2, N = 10.
class FakeModel final : public ModelBackend {
 public:
  FakeModel() {
    info_.model_name = "fake";
    info_.action_horizon = 2;
    info_.action_dim = 2;
    info_.num_steps = 10;
    info_.observation_spec = {{"state", DType::kFloat32, {4}}};
    info_.key_source_dim = 64;
    info_.device = "cpu";
  }
  const ModelInfo& info() const override { return info_; }

  struct Encoded : EncodedBatch {
    std::vector<std::vector<float>> states;
    int batch_size() const override { return static_cast<int>(states.size()); }
  };

  absl::StatusOr<std::unique_ptr<EncodedBatch>> Encode(
      absl::Span<const Observation* const> batch) override {
    ++encode_calls;
    max_batch = std::max<int>(max_batch, batch.size());
    auto e = std::make_unique<Encoded>();
    for (const Observation* o : batch) {
      std::vector<float> s(4);
      std::memcpy(s.data(), o->tensors.at("state").data.data(), 16);
      e->states.push_back(s);
    }
    return e;
  }
  absl::StatusOr<std::vector<float>> ProjectKeys(
      const EncodedBatch& e, const KeyProjection& p) override {
    const auto& states = static_cast<const Encoded&>(e).states;
    std::vector<float> keys(states.size() * p.params().key_dim);
    for (size_t i = 0; i < states.size(); ++i) {
      std::vector<float> h(64);
      for (int j = 0; j < 64; ++j) h[j] = states[i][j % 4];
      p.Project(h.data(), &keys[i * p.params().key_dim]);
    }
    return keys;
  }
  absl::Status Velocity(const EncodedBatch& e, absl::Span<const int> rows,
                        absl::Span<const float> x, absl::Span<const float> tau,
                        absl::Span<float> v) override {
    const auto& states = static_cast<const Encoded&>(e).states;
    for (size_t r = 0; r < rows.size(); ++r) {
      const auto& s = states[rows[r]];
      const float mean = (s[0] + s[1] + s[2] + s[3]) / 4;
      for (int j = 0; j < 4; ++j) v[r * 4 + j] = -x[r * 4 + j] + mean + tau[r];
    }
    return absl::OkStatus();
  }
  // Waits (at most 10 s) for the lookup it runs beside to finish.
  void PrefetchHead(const absl::Notification& done) override {
    ++prefetches;
    const absl::Time give_up = absl::Now() + absl::Seconds(10);
    while (!done.HasBeenNotified() && absl::Now() < give_up) {
      absl::SleepFor(absl::Microseconds(50));
    }
    prefetched_until_done += done.HasBeenNotified();
  }

  std::atomic<int> encode_calls{0};
  std::atomic<int> prefetches{0}, prefetched_until_done{0};
  std::atomic<int> max_batch{0};

 private:
  ModelInfo info_;
};

// A cache whose every call fails as an unreachable service would.
class DownCache final : public cache::Cache {
 public:
  template <typename T>
  absl::StatusOr<T> Down() {
    return absl::UnavailableError("cache service unreachable");
  }
  absl::StatusOr<cache::NamespaceInfo> CreateNamespace(
      absl::string_view, const cache::NamespaceConfig&) override {
    return Down<cache::NamespaceInfo>();
  }
  absl::StatusOr<cache::NamespaceInfo> GetNamespace(absl::string_view) override {
    return Down<cache::NamespaceInfo>();
  }
  absl::StatusOr<std::vector<cache::NamespaceInfo>> ListNamespaces() override {
    return Down<std::vector<cache::NamespaceInfo>>();
  }
  absl::StatusOr<cache::NamespaceInfo> UpdateNamespace(
      absl::string_view, const cache::NamespaceUpdate&) override {
    return Down<cache::NamespaceInfo>();
  }
  absl::StatusOr<int64_t> DropNamespace(absl::string_view) override {
    return Down<int64_t>();
  }
  absl::StatusOr<cache::LookupResult> Lookup(absl::string_view,
                                             absl::string_view,
                                             absl::Span<const float>,
                                             const cache::LookupOptions&) override {
    return Down<cache::LookupResult>();
  }
  absl::StatusOr<std::vector<cache::LookupResult>> LookupBatch(
      absl::string_view, absl::string_view, absl::Span<const float>,
      const cache::LookupOptions&) override {
    return Down<std::vector<cache::LookupResult>>();
  }
  absl::StatusOr<cache::EpisodeInfo> OpenEpisode(
      absl::string_view, const cache::EpisodeStart&) override {
    return Down<cache::EpisodeInfo>();
  }
  absl::StatusOr<int64_t> Stage(absl::string_view, absl::string_view,
                                const cache::EpisodeRef&,
                                std::vector<cache::StagedEntry>) override {
    return Down<int64_t>();
  }
  absl::StatusOr<cache::CommitResult> Commit(
      absl::string_view, const cache::CommitRequest&) override {
    return Down<cache::CommitResult>();
  }
  absl::StatusOr<cache::AbortResult> Abort(absl::string_view,
                                           const cache::EpisodeRef&,
                                           absl::string_view) override {
    return Down<cache::AbortResult>();
  }
  absl::StatusOr<cache::EpisodeInfo> GetEpisode(absl::string_view,
                                                absl::string_view) override {
    return Down<cache::EpisodeInfo>();
  }
  absl::StatusOr<cache::NamespaceStats> GetStats(absl::string_view) override {
    return Down<cache::NamespaceStats>();
  }
  absl::StatusOr<cache::EntryProvenance> GetEntry(absl::string_view,
                                                  cache::EntryId) override {
    return Down<cache::EntryProvenance>();
  }
  absl::StatusOr<std::vector<cache::RobotStats>> ListRobotStats(
      absl::string_view) override {
    return Down<std::vector<cache::RobotStats>>();
  }
  absl::StatusOr<std::vector<cache::EntryId>> Purge(
      absl::string_view, const cache::PurgeFilter&) override {
    return Down<std::vector<cache::EntryId>>();
  }
};

PredictInput Input(std::string episode, std::vector<float> state,
                   uint64_t seed = 7) {
  PredictInput in;
  in.episode_id = std::move(episode);
  in.robot_id = "arm-1";
  HostTensor t{DType::kFloat32, {4}, {}};
  t.data.assign(reinterpret_cast<const char*>(state.data()), 16);
  in.observation.tensors["state"] = std::move(t);
  in.options.noise_seed = seed;
  return in;
}

class PolicyEngineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cache::CacheOptions co;
    co.db_path = ":memory:";
    co.sync_full = false;
    cache_ = std::move(*cache::OpenLocalCache(co));
  }
  std::unique_ptr<PolicyEngine> Engine(EngineOptions o = {},
                                       cache::Cache* cache = nullptr) {
    o.cache_namespace = kNs;
    o.key_dim = 32;
    o.density = 0.25;
    auto e = PolicyEngine::Create(o, &model_, cache ? cache : cache_.get());
    EXPECT_TRUE(e.ok()) << e.status();
    return e.ok() ? std::move(*e) : nullptr;
  }

  FakeModel model_;
  std::unique_ptr<cache::LocalCache> cache_;
};

// Ends `episode` of robot arm-1 as a success naming `steps`.
absl::StatusOr<EpisodeEndResult> Succeed(PolicyEngine& engine,
                                         const std::string& episode,
                                         std::vector<int64_t> steps = {0}) {
  return engine.EndEpisode(
      EpisodeEnd{episode, "arm-1", "end-" + episode, true, std::move(steps)});
}

TEST_F(PolicyEngineTest, MissStagesAndHitsAfterCommitWithTheSameChunk) {
  auto engine = Engine();
  ASSERT_TRUE(engine->StartEpisode("ep-1", "arm-1", "press").ok());
  auto miss = engine->PredictSync(Input("ep-1", {1, 2, 3, 4}));
  ASSERT_TRUE(miss.ok()) << miss.status();
  EXPECT_FALSE(miss->cache.hit);
  EXPECT_EQ(miss->cache.nfe, 10);
  EXPECT_TRUE(miss->cache.staged);
  engine->FlushStaging();
  // Pending entries stay invisible until the episode succeeds.
  auto still_miss = engine->PredictSync(Input("ep-2", {1, 2, 3, 4}));
  EXPECT_FALSE(still_miss->cache.hit);
  auto end = Succeed(*engine, "ep-1");
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->cache_entries, 1);
  EXPECT_EQ(end->counts.steps, 1);  // the cache saw its one lookup
  EXPECT_EQ(end->counts.hits, 0);
  auto hit = engine->PredictSync(Input("ep-3", {1, 2, 3, 4}));
  ASSERT_TRUE(hit.ok());
  EXPECT_TRUE(hit->cache.hit);
  EXPECT_NEAR(hit->cache.similarity, 1.0f, 1e-5);
  EXPECT_EQ(hit->cache.nfe, 1);
  EXPECT_FALSE(hit->cache.staged);
  // Same noise seed: the warm start from the captured step-9 chunk repeats
  // the miss's last step exactly.
  EXPECT_EQ(hit->actions, miss->actions);
}

TEST_F(PolicyEngineTest, NHitZeroReturnsTheCachedFinalChunk) {
  EngineOptions o;
  o.n_hit_levels = {0, 1};
  o.default_n_hit = 1;
  auto engine = Engine(o);
  ASSERT_TRUE(engine->StartEpisode("ep-1", "arm-1", "").ok());
  auto miss = engine->PredictSync(Input("ep-1", {0.5, 0, 0, 0}));
  ASSERT_TRUE(miss.ok());
  ASSERT_TRUE(Succeed(*engine, "ep-1").ok());
  PredictInput in = Input("ep-2", {0.5, 0, 0, 0}, /*seed=*/99);
  in.options.n_hit = 0;
  auto hit = engine->PredictSync(std::move(in));
  ASSERT_TRUE(hit.ok());
  EXPECT_TRUE(hit->cache.hit);
  EXPECT_EQ(hit->cache.nfe, 0);
  EXPECT_EQ(hit->actions, miss->actions);
}

TEST_F(PolicyEngineTest, ADefaultNHitThatIsNoCachedLevelIsRefused) {
  EngineOptions o;
  o.cache_namespace = kNs;
  o.key_dim = 32;
  o.density = 0.25;
  o.default_n_hit = 0;  // levels {1}
  EXPECT_EQ(PolicyEngine::Create(o, &model_, cache_.get()).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Without a cache there are no levels to match.
  EXPECT_TRUE(PolicyEngine::Create(o, &model_, nullptr).ok());
}

TEST_F(PolicyEngineTest, FewerStepsRunTheBaseNfeBaseline) {
  EngineOptions o;
  o.num_steps = 1;
  auto engine = Engine(o);
  EXPECT_EQ(engine->num_steps(), 1);
  PredictInput in = Input("ep", {1, 2, 3, 4});
  in.options.bypass_cache = true;
  auto r = engine->PredictSync(std::move(in));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->cache.nfe, 1);
  PredictInput again = Input("ep", {1, 2, 3, 4});
  again.options.bypass_cache = true;
  auto ten = Engine()->PredictSync(std::move(again));
  ASSERT_TRUE(ten.ok());
  EXPECT_EQ(ten->cache.nfe, 10);
  EXPECT_NE(ten->actions, r->actions);
}

TEST_F(PolicyEngineTest, BypassAndReadOnlyNeverStage) {
  auto engine = Engine();
  ASSERT_TRUE(engine->StartEpisode("ep-1", "arm-1", "").ok());
  ASSERT_TRUE(engine->StartEpisode("ep-2", "arm-1", "").ok());
  PredictInput bypass = Input("ep-1", {1, 1, 1, 1});
  bypass.options.bypass_cache = true;
  auto a = engine->PredictSync(std::move(bypass));
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->cache.similarity, -1.0f);
  EXPECT_FALSE(a->cache.staged);
  PredictInput ro = Input("ep-2", {1, 1, 1, 1});
  ro.options.read_only_cache = true;
  auto b = engine->PredictSync(std::move(ro));
  ASSERT_TRUE(b.ok());
  EXPECT_FALSE(b->cache.staged);
  engine->FlushStaging();
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 0);
}

TEST_F(PolicyEngineTest, KeepsTheHeadWarmUntilTheLookupReturns) {
  EngineOptions on;
  on.prefetch_head = true;
  auto engine = Engine(on);
  PredictInput bypass = Input("ep-1", {1, 2, 3, 4});
  bypass.options.bypass_cache = true;
  ASSERT_TRUE(engine->PredictSync(std::move(bypass)).ok());
  EXPECT_EQ(model_.prefetches, 0);  // no lookup to wait on
  PredictInput ro = Input("ep-2", {1, 2, 3, 4});
  ro.options.read_only_cache = true;
  auto looked = engine->PredictSync(std::move(ro));
  ASSERT_TRUE(looked.ok()) << looked.status();
  // The lookup ran beside the prefetch, which stopped when it returned.
  EXPECT_EQ(model_.prefetches, 1);
  EXPECT_EQ(model_.prefetched_until_done, 1);
  PredictInput again = Input("ep-3", {1, 2, 3, 4});
  again.options.read_only_cache = true;
  auto plain = Engine()->PredictSync(std::move(again));  // off by default
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_EQ(model_.prefetches, 1);
  EXPECT_EQ(plain->actions, looked->actions);
  EXPECT_EQ(plain->cache.similarity, looked->cache.similarity);
}

TEST_F(PolicyEngineTest, FallsBackToFullNfeWhenTheCacheIsDown) {
  DownCache down;
  auto engine = Engine({}, &down);
  auto r = engine->PredictSync(Input("ep-1", {1, 2, 3, 4}));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->cache.fallback);
  EXPECT_FALSE(r->cache.hit);
  EXPECT_EQ(r->cache.nfe, 10);
  EXPECT_FALSE(r->cache.staged);
  EXPECT_EQ(engine->stats().fallbacks, 1);
  // Episodes go on without the cache, and say so.
  auto start = engine->StartEpisode("ep-1", "arm-1", "");
  ASSERT_TRUE(start.ok()) << start.status();
  EXPECT_TRUE(start->cache_unavailable);
  auto end = Succeed(*engine, "ep-1");
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_TRUE(end->cache_unavailable);
}

TEST_F(PolicyEngineTest, AnyEngineOnTheCacheServesAnyCallOfAnEpisode) {
  auto a = Engine();
  auto b = Engine();  // a second replica on the same cache
  ASSERT_TRUE(a->StartEpisode("ep-1", "arm-1", "press").ok());
  auto miss = b->PredictSync(Input("ep-1", {1, 2, 3, 4}));
  ASSERT_TRUE(miss.ok());
  ASSERT_TRUE(miss->cache.staged);
  b->FlushStaging();
  // a never saw the Predict; the cache knows the episode and its step.
  auto end = Succeed(*a, "ep-1");
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->cache_entries, 1);
  EXPECT_EQ(end->counts.steps, 1);
  auto hit = a->PredictSync(Input("ep-2", {1, 2, 3, 4}));
  ASSERT_TRUE(hit.ok());
  EXPECT_TRUE(hit->cache.hit);
}

TEST_F(PolicyEngineTest, OnlyTheOwnerStagesAndEndsItsEpisode) {
  auto engine = Engine();
  ASSERT_TRUE(engine->StartEpisode("ep-1", "arm-1", "").ok());
  EXPECT_EQ(engine->StartEpisode("ep-1", "arm-2", "").status().code(),
            absl::StatusCode::kAlreadyExists);
  PredictInput other = Input("ep-1", {1, 2, 3, 4});
  other.robot_id = "arm-2";
  auto r = engine->PredictSync(std::move(other));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->cache.staged);  // served, but not another robot's chunk
  engine->FlushStaging();
  EXPECT_EQ(engine->stats().stage_failures, 0);
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 0);
  auto end = engine->EndEpisode(EpisodeEnd{"ep-1", "arm-2", "x", false, {}});
  EXPECT_EQ(end.status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(engine->EndEpisode(EpisodeEnd{"ep-1", "arm-1", "y", false, {}})
                  .ok());
}

TEST_F(PolicyEngineTest, ADroppedNamespaceIsCreatedAgainWithoutARestart) {
  auto engine = Engine();
  ASSERT_TRUE(engine->PredictSync(Input("ep-0", {1, 2, 3, 4})).ok());
  ASSERT_TRUE(cache_->DropNamespace(kNs).ok());
  // The first lookup after the drop finds no namespace and falls back...
  auto during = engine->PredictSync(Input("ep-0", {1, 2, 3, 4}));
  ASSERT_TRUE(during.ok());
  EXPECT_TRUE(during->cache.fallback);
  // ...and the next call binds a new one.
  auto after = engine->PredictSync(Input("ep-0", {1, 2, 3, 4}));
  ASSERT_TRUE(after.ok());
  EXPECT_FALSE(after->cache.fallback);
  EXPECT_TRUE(cache_->GetNamespace(kNs).ok());
  ASSERT_TRUE(cache_->DropNamespace(kNs).ok());
  // StartEpisode rebinds at once.
  auto start = engine->StartEpisode("ep-1", "arm-1", "");
  ASSERT_TRUE(start.ok()) << start.status();
  EXPECT_FALSE(start->cache_unavailable);
  EXPECT_EQ(cache_->GetEpisode(kNs, "ep-1")->robot_id, "arm-1");
}

// Runs one Predict per robot, all at once; returns the largest batch seen.
int OneRound(PolicyEngine& engine, int robots, float round) {
  std::vector<std::thread> threads;
  std::atomic<int> max_seen{0};
  for (int i = 0; i < robots; ++i) {
    threads.emplace_back([&, i] {
      auto r = engine.PredictSync(
          Input("ep-" + std::to_string(i), {float(i), 1, 2, round}));
      ASSERT_TRUE(r.ok());
      int b = r->timing.batch_size;
      int prev = max_seen.load();
      while (b > prev && !max_seen.compare_exchange_weak(prev, b)) {
      }
    });
  }
  for (auto& t : threads) t.join();
  return max_seen.load();
}

TEST_F(PolicyEngineTest, ConcurrentCallsShareBatches) {
  EngineOptions o;
  o.max_batch = 8;
  o.max_queue_delay = absl::Milliseconds(300);
  auto engine = Engine(o);
  OneRound(*engine, 8, 0);  // the robots become known as active
  // Now each round's calls wait for each other and share one batch.
  EXPECT_EQ(OneRound(*engine, 8, 1), 8);
  EXPECT_EQ(model_.max_batch.load(), 8);
}

TEST_F(PolicyEngineTest, ALoneRobotIsNotHeldForABatch) {
  EngineOptions o;
  o.max_batch = 8;
  // A batch that waited out its delay would never close: each call
  // returns only because a lone robot's batch closes at once.
  o.max_queue_delay = absl::Hours(24);
  auto engine = Engine(o);
  for (int step = 0; step < 3; ++step) {
    auto r = engine->PredictSync(Input("solo", {1, 2, 3, float(step)}));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->timing.batch_size, 1);
  }
}

TEST_F(PolicyEngineTest, BadInputNeverReachesTheModel) {
  auto engine = Engine();
  PredictInput wrong = Input("ep", {1, 2, 3, 4});
  wrong.observation.tensors["state"].shape = {2, 2};
  EXPECT_EQ(engine->PredictSync(std::move(wrong)).status().code(),
            absl::StatusCode::kInvalidArgument);
  PredictInput nan = Input("ep", {1, std::nanf(""), 3, 4});
  EXPECT_EQ(engine->PredictSync(std::move(nan)).status().code(),
            absl::StatusCode::kInvalidArgument);
  PredictInput level = Input("ep", {1, 2, 3, 4});
  level.options.n_hit = 3;  // not a cached level
  EXPECT_EQ(engine->PredictSync(std::move(level)).status().code(),
            absl::StatusCode::kInvalidArgument);
  PredictInput t_hit = Input("ep", {1, 2, 3, 4});
  t_hit.options.t_hit = 0.0f;
  EXPECT_EQ(engine->PredictSync(std::move(t_hit)).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(model_.encode_calls.load(), 0);
}

TEST_F(PolicyEngineTest, ARowWithANonFiniteKeyFailsAloneInItsBatch) {
  EngineOptions o;
  o.max_batch = 2;
  o.max_queue_delay = absl::Milliseconds(300);
  auto engine = Engine(o);
  ASSERT_TRUE(engine->StartEpisode("ep-0", "arm-1", "").ok());
  ASSERT_TRUE(engine->PredictSync(Input("ep-0", {1, 2, 3, 4})).ok());
  ASSERT_TRUE(Succeed(*engine, "ep-0").ok());
  // A finite but huge state overflows its key; the other row still hits.
  // Tried until the two calls share a batch (threads may start apart).
  absl::StatusOr<PredictOutput> huge, good;
  for (int attempt = 0; attempt < 5; ++attempt) {
    OneRound(*engine, 2, 0);  // both robots are known as active
    std::thread a([&] {
      huge = engine->PredictSync(Input("ep-0", {3e38f, 3e38f, 3e38f, 3e38f}));
    });
    std::thread b([&] { good = engine->PredictSync(Input("ep-1", {1, 2, 3, 4})); });
    a.join();
    b.join();
    if (good.ok() && good->timing.batch_size == 2) break;
  }
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument)
      << huge.status();
  ASSERT_TRUE(good.ok()) << good.status();
  EXPECT_EQ(good->timing.batch_size, 2);
  EXPECT_TRUE(good->cache.hit);
  EXPECT_FALSE(good->cache.fallback);
  EXPECT_EQ(good->cache.nfe, 1);
}

TEST_F(PolicyEngineTest, AnAllZeroKeyIsAMissWithoutTheCache) {
  auto engine = Engine();
  ASSERT_TRUE(engine->StartEpisode("ep-0", "arm-1", "").ok());
  auto zero = engine->PredictSync(Input("ep-0", {0, 0, 0, 0}));
  ASSERT_TRUE(zero.ok()) << zero.status();
  EXPECT_FALSE(zero->cache.hit);
  EXPECT_FALSE(zero->cache.fallback);
  EXPECT_FALSE(zero->cache.staged);
  EXPECT_EQ(zero->cache.nfe, 10);
}

TEST_F(PolicyEngineTest, OtherKeySpaceInTheNamespaceIsRefused) {
  cache::NamespaceConfig other;
  other.key_space_fingerprint = "someone-else";
  other.key_dim = 32;
  other.value_shape = {2, 2};
  ASSERT_TRUE(cache_->CreateNamespace(kNs, other).ok());
  auto engine = Engine();
  auto r = engine->PredictSync(Input("ep", {1, 2, 3, 4}));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  PredictInput bypass = Input("ep", {1, 2, 3, 4});
  bypass.options.bypass_cache = true;
  EXPECT_TRUE(engine->PredictSync(std::move(bypass)).ok());
}

}  // namespace
}  // namespace actioncache::engine
