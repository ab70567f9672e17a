// cache_service end to end: the real binary on a loopback port, driven
// through RemoteCache and raw stubs.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "absl/strings/str_cat.h"
#include "actioncache/cache/trace.h"
#include "actioncache/client/channel.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/rpc/tensor_codec.h"
#include "actioncache/v1/cache_service.grpc.pb.h"
#include "cache_service_process.h"
#include "support/cache_episodes.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "fleet";
constexpr char kFp[] = "fp-test";
constexpr int kDim = 32;

cache::NamespaceConfig Config(int64_t capacity = 10000) {
  cache::NamespaceConfig c;
  c.key_space_fingerprint = kFp;
  c.key_dim = kDim;
  c.value_shape = {4, 2};
  c.tau_levels = {0.9f};
  c.capacity = capacity;
  c.default_t_hit = 0.95f;
  return c;
}

std::vector<float> RandomKey(SplitMix64& rng) {
  std::vector<float> k(kDim);
  for (float& x : k) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return k;
}

cache::StagedEntry Entry(SplitMix64& rng, int64_t step) {
  return cache::StagedEntry{step, RandomKey(rng), std::vector<float>(8, step)};
}

class CacheServiceIntegrationTest : public ::testing::Test {
 protected:
  void SetUp() override { StartService({}); }
  void StartService(std::vector<std::string> flags) {
    dir_ = MakeTempDir("cache_service_it_");
    service_ = std::make_unique<CacheServiceProcess>(dir_, std::move(flags));
    ASSERT_TRUE(service_->Start().ok()) << service_->log_path();
    cache_ = service_->Client();
    ASSERT_TRUE(cache_->CreateNamespace(kNs, Config()).ok());
  }
  std::unique_ptr<v1::CacheService::Stub> Stub() {
    client::ChannelOptions o;
    o.target = service_->target();
    return v1::CacheService::NewStub(client::MakeChannel(o));
  }
  v1::LookupRequest RawLookup(const std::vector<float>& key) {
    v1::LookupRequest req;
    req.set_namespace_name(kNs);
    req.set_key_space_fingerprint(kFp);
    rpc::EncodeFloat32(key, {static_cast<int64_t>(key.size())},
                       req.mutable_key());
    return req;
  }
  grpc::StatusCode Call(const v1::LookupRequest& req) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::LookupResponse resp;
    return Stub()->Lookup(&ctx, req, &resp).error_code();
  }

  std::string dir_;
  std::unique_ptr<CacheServiceProcess> service_;
  std::unique_ptr<cache::Cache> cache_;
  SplitMix64 rng_{42};
};

TEST_F(CacheServiceIntegrationTest, EpisodeMissesThenHitsAfterCommit) {
  cache::StagedEntry e = Entry(rng_, 3);
  auto miss = cache_->Lookup(kNs, kFp, e.key, {});
  ASSERT_TRUE(miss.ok()) << miss.status();
  EXPECT_FALSE(miss->hit);
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-1", {e}).ok());
  EXPECT_FALSE(cache_->Lookup(kNs, kFp, e.key, {})->hit);  // still pending
  auto commit = CommitAs(*cache_, kNs, "ep-1", "req-1");
  ASSERT_TRUE(commit.ok()) << commit.status();
  auto hit = cache_->Lookup(kNs, kFp, e.key, {});
  ASSERT_TRUE(hit.ok());
  EXPECT_TRUE(hit->hit);
  EXPECT_EQ(hit->entry_id, commit->entry_ids[0]);
  EXPECT_EQ(hit->value, e.value);
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->entries, 1);
  EXPECT_EQ(stats->hits, 1);
  EXPECT_EQ(stats->misses, 2);
}

TEST_F(CacheServiceIntegrationTest, MalformedTensorsGetInvalidArgument) {
  const std::vector<float> key = RandomKey(rng_);
  v1::LookupRequest bad_dtype = RawLookup(key);
  bad_dtype.mutable_key()->set_dtype(v1::DTYPE_FLOAT64);
  EXPECT_EQ(Call(bad_dtype), grpc::StatusCode::INVALID_ARGUMENT);
  v1::LookupRequest short_data = RawLookup(key);
  short_data.mutable_key()->mutable_data()->pop_back();
  EXPECT_EQ(Call(short_data), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Call(RawLookup(std::vector<float>(kDim + 1, 1.f))),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Call(RawLookup(std::vector<float>(kDim, 0.f))),
            grpc::StatusCode::INVALID_ARGUMENT);
  std::vector<float> nan_key = key;
  nan_key[0] = std::nanf("");
  EXPECT_EQ(Call(RawLookup(nan_key)), grpc::StatusCode::INVALID_ARGUMENT);
  v1::LookupRequest bad_t = RawLookup(key);
  bad_t.mutable_options()->set_t_hit(0.0f);
  EXPECT_EQ(Call(bad_t), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(CacheServiceIntegrationTest, StageChecksValueShapeAndDtype) {
  ASSERT_TRUE(cache_->OpenEpisode(kNs, {"ep-shape", "", "", kFp}).ok());
  auto stage = [&](v1::DType dtype, std::vector<int64_t> shape, size_t bytes) {
    v1::StageRequest req;
    req.set_namespace_name(kNs);
    req.set_key_space_fingerprint(kFp);
    req.set_episode_id("ep-shape");
    v1::StagedEntry* e = req.add_entries();
    const std::vector<float> key = RandomKey(rng_);
    rpc::EncodeFloat32(key, {kDim}, e->mutable_key());
    e->mutable_value()->set_dtype(dtype);
    e->mutable_value()->mutable_shape()->Assign(shape.begin(), shape.end());
    e->mutable_value()->set_data(std::string(bytes, '\0'));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::StageResponse resp;
    return Stub()->Stage(&ctx, req, &resp).error_code();
  };
  // The namespace's values are float32 [1, 4, 2] (one tau level).
  EXPECT_EQ(stage(v1::DTYPE_FLOAT32, {1, 4, 2}, 32), grpc::StatusCode::OK);
  EXPECT_EQ(stage(v1::DTYPE_FLOAT32, {1, 2, 4}, 32),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(stage(v1::DTYPE_FLOAT32, {8}, 32),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(stage(v1::DTYPE_FLOAT16, {1, 4, 2}, 16),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(stage(v1::DTYPE_UNSPECIFIED, {1, 4, 2}, 32),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(cache_->GetStats(kNs)->pending_entries, 1);
}

TEST_F(CacheServiceIntegrationTest, StateErrorsGetTheirCodes) {
  const std::vector<float> key = RandomKey(rng_);
  v1::LookupRequest unknown_ns = RawLookup(key);
  unknown_ns.set_namespace_name("nope");
  EXPECT_EQ(Call(unknown_ns), grpc::StatusCode::NOT_FOUND);
  v1::LookupRequest wrong_fp = RawLookup(key);
  wrong_fp.set_key_space_fingerprint("other-model");
  EXPECT_EQ(Call(wrong_fp), grpc::StatusCode::FAILED_PRECONDITION);

  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-a", {Entry(rng_, 0)}).ok());
  ASSERT_TRUE(AbortAs(*cache_, kNs, "ep-a", "").ok());
  EXPECT_EQ(CommitAs(*cache_, kNs, "ep-a", "").status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(CommitAs(*cache_, kNs, "never-staged", "").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(
      StageAs(*cache_, kNs, kFp, std::string(200, 'x'), {Entry(rng_, 0)})
          .status()
          .code(),
      absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(cache_->CreateNamespace(kNs, Config(5)).status().code(),
            absl::StatusCode::kAlreadyExists);
  // None of the refused calls changed the namespace.
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->entries, 0);
  EXPECT_EQ(stats->pending_entries, 0);
}

TEST_F(CacheServiceIntegrationTest, RepeatedCommitReplaysFirstAnswer) {
  ASSERT_TRUE(
      StageAs(*cache_, kNs, kFp, "ep", {Entry(rng_, 0), Entry(rng_, 1)}).ok());
  auto first = CommitAs(*cache_, kNs, "ep", "r");
  auto second = CommitAs(*cache_, kNs, "ep", "r");
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_FALSE(first->replayed);
  EXPECT_TRUE(second->replayed);
  EXPECT_EQ(first->entry_ids, second->entry_ids);
  EXPECT_EQ(cache_->GetStats(kNs)->entries, 2);
}

TEST_F(CacheServiceIntegrationTest, EpisodesBelongToTheirRobotAcrossClients) {
  std::unique_ptr<cache::Cache> other = service_->Client();
  ASSERT_TRUE(cache_->OpenEpisode(kNs, {"ep", "arm-1", "press", kFp}).ok());
  ASSERT_TRUE(other->Stage(kNs, kFp, {"ep", "arm-1"}, {Entry(rng_, 0)}).ok());
  EXPECT_EQ(other->Stage(kNs, kFp, {"ep", "arm-2"}, {Entry(rng_, 1)})
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(other->OpenEpisode(kNs, {"ep", "arm-2", "", kFp}).status().code(),
            absl::StatusCode::kAlreadyExists);
  // A stage still on its way from another client is waited for.
  cache::StagedEntry late = Entry(rng_, 1);
  std::thread stager([&] {
    absl::SleepFor(absl::Milliseconds(100));
    EXPECT_TRUE(other->Stage(kNs, kFp, {"ep", "arm-1"}, {late}).ok());
  });
  cache::CommitRequest commit{"ep", "arm-1", "c1", std::vector<int64_t>{0, 1}};
  EXPECT_EQ(cache_->Commit(kNs, cache::CommitRequest{"ep", "arm-2", "c0"})
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
  auto r = cache_->Commit(kNs, commit);
  stager.join();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->entry_ids.size(), 2u);
  // One that never comes: ABORTED after the service's stage wait.
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-2", {Entry(rng_, 0)}).ok());
  auto missing = cache_->Commit(
      kNs, cache::CommitRequest{"ep-2", kRobot, "c2", std::vector<int64_t>{0, 5}});
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kAborted);
  EXPECT_EQ(cache_->GetEpisode(kNs, "ep-2")->state,
            cache::EpisodeState::kPending);
}

TEST_F(CacheServiceIntegrationTest, ManyConcurrentClientsStageAndCommit) {
  constexpr int kClients = 8, kEpisodes = 12, kSteps = 4;
  std::atomic<int> failures{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      std::unique_ptr<cache::Cache> cache = service_->Client();
      SplitMix64 rng(1000 + c);
      for (int e = 0; e < kEpisodes; ++e) {
        const std::string ep = absl::StrCat("c", c, "-e", e);
        for (int s = 0; s < kSteps; ++s) {
          cache::StagedEntry entry = Entry(rng, s);
          if (!cache->Lookup(kNs, kFp, entry.key, {}).ok() ||
              !StageAs(*cache, kNs, kFp, ep, {entry}).ok()) {
            ++failures;
          }
        }
        const bool ok = e % 3 != 0 ? CommitAs(*cache, kNs, ep, ep).ok()
                                   : AbortAs(*cache, kNs, ep, ep).ok();
        if (!ok) ++failures;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(failures.load(), 0);
  auto stats = cache_->GetStats(kNs);
  ASSERT_TRUE(stats.ok());
  const int commits = kClients * (kEpisodes - (kEpisodes + 2) / 3);
  EXPECT_EQ(stats->commits, commits);
  EXPECT_EQ(stats->aborts, kClients * kEpisodes - commits);
  EXPECT_EQ(stats->entries, commits * kSteps);
  EXPECT_EQ(stats->pending_entries, 0);
}

TEST_F(CacheServiceIntegrationTest, SigtermDrainsAndCommitsSurviveRestart) {
  cache::StagedEntry e = Entry(rng_, 0);
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep", {e}).ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep", "").ok());
  auto code = service_->Stop(SIGTERM);
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(*code, 0);
  ASSERT_TRUE(service_->Start().ok());
  cache_ = service_->Client();
  auto r = cache_->Lookup(kNs, kFp, e.key, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->hit);
  EXPECT_EQ(r->value, e.value);
}

TEST_F(CacheServiceIntegrationTest, APurgeSurvivesKillNine) {
  cache::StagedEntry bad = Entry(rng_, 0), good = Entry(rng_, 1);
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-bad", {bad}, "arm-bad").ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep-bad", "", "arm-bad").ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-good", {good}, "arm-good").ok());
  auto kept = CommitAs(*cache_, kNs, "ep-good", "", "arm-good");
  ASSERT_TRUE(kept.ok());
  cache::PurgeFilter f;
  f.robot_id = "arm-bad";
  auto purged = cache_->Purge(kNs, f);
  ASSERT_TRUE(purged.ok()) << purged.status();
  ASSERT_EQ(purged->size(), 1u);
  ASSERT_TRUE(service_->Stop(SIGKILL).ok());  // acknowledged: must stick
  ASSERT_TRUE(service_->Start().ok());
  cache_ = service_->Client();
  cache::LookupOptions exact;
  exact.t_hit = 0.9999f;
  EXPECT_FALSE(cache_->Lookup(kNs, kFp, bad.key, exact)->hit);
  EXPECT_TRUE(cache_->Lookup(kNs, kFp, good.key, exact)->hit);
  EXPECT_TRUE(absl::IsNotFound(cache_->GetEntry(kNs, (*purged)[0]).status()));
  auto entry = cache_->GetEntry(kNs, kept->entry_ids[0]);
  ASSERT_TRUE(entry.ok()) << entry.status();
  EXPECT_EQ(entry->robot_id, "arm-good");
  EXPECT_EQ(entry->episode_id, "ep-good");
  EXPECT_EQ(entry->key_space_fingerprint, kFp);
  auto stats = cache_->GetStats(kNs);
  EXPECT_EQ(stats->purged, 1);
  EXPECT_EQ(stats->entries, 1);
  auto robots = cache_->ListRobotStats(kNs);
  ASSERT_TRUE(robots.ok() && robots->size() == 2u);
  EXPECT_EQ((*robots)[0].robot_id, "arm-bad");
  EXPECT_EQ((*robots)[0].purged, 1);
  EXPECT_EQ((*robots)[0].entries, 0);
}

TEST_F(CacheServiceIntegrationTest, LookupBatchAnswersInOrder) {
  cache::StagedEntry a = Entry(rng_, 0), b = Entry(rng_, 1);
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep", {a, b}).ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep", "").ok());
  std::vector<float> keys = b.key;
  const std::vector<float> miss = RandomKey(rng_);
  keys.insert(keys.end(), miss.begin(), miss.end());
  keys.insert(keys.end(), a.key.begin(), a.key.end());
  auto r = cache_->LookupBatch(kNs, kFp, keys, {});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].value, b.value);
  EXPECT_FALSE((*r)[1].hit);
  EXPECT_EQ((*r)[2].value, a.value);
}

class TracingServiceTest : public CacheServiceIntegrationTest {
 protected:
  void SetUp() override {
    trace_path_ = MakeTempDir("cache_service_trace_") + "/cache.trace";
    StartService({"--trace_out=" + trace_path_});
  }
  std::string trace_path_;
};

TEST_F(TracingServiceTest, TraceHoldsTheTrafficAfterSigterm) {
  cache::StagedEntry e = Entry(rng_, 0);
  ASSERT_FALSE(cache_->Lookup(kNs, kFp, e.key, {})->hit);
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-t", {e}).ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep-t", "").ok());
  ASSERT_TRUE(cache_->Lookup(kNs, kFp, e.key, {})->hit);
  auto code = service_->Stop(SIGTERM);
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(*code, 0);
  auto records = cache::ReadTrace(trace_path_);
  ASSERT_TRUE(records.ok()) << records.status();
  ASSERT_EQ(records->size(), 3u);
  EXPECT_EQ((*records)[0].kind, cache::TraceRecordKind::kLookup);
  EXPECT_FALSE((*records)[0].hit);
  EXPECT_EQ((*records)[0].key, e.key);
  EXPECT_EQ((*records)[1].kind, cache::TraceRecordKind::kCommit);
  EXPECT_EQ((*records)[1].ns, kNs);
  EXPECT_EQ((*records)[1].episode_id, "ep-t");
  EXPECT_EQ((*records)[1].keys, std::vector<std::vector<float>>{e.key});
  EXPECT_TRUE((*records)[2].hit);
  EXPECT_EQ((*records)[2].sequence, 3u);
}

TEST(CacheServicePortTest, SecondServerOnTheSamePortFailsToStart) {
  const std::string dir = MakeTempDir("port_clash_");
  const int port = PickFreePort();
  CacheServiceProcess first(dir + "/a");
  CacheServiceProcess second(dir + "/b");
  ASSERT_EQ(0, system(("mkdir -p " + dir + "/a " + dir + "/b").c_str()));
  ASSERT_TRUE(first.Start(port).ok());
  // gRPC's default SO_REUSEPORT would let the second one share the port.
  EXPECT_FALSE(second.Start(port).ok());
  auto code = first.Stop(SIGTERM);
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(*code, 0);
}

class SmallMessageLimitTest : public CacheServiceIntegrationTest {
 protected:
  void SetUp() override { StartService({"--max_message_bytes=4096"}); }
};

TEST_F(SmallMessageLimitTest, OversizedMessageIsResourceExhausted) {
  v1::LookupRequest req = RawLookup(std::vector<float>(2048, 1.f));
  EXPECT_EQ(Call(req), grpc::StatusCode::RESOURCE_EXHAUSTED);
}

}  // namespace
}  // namespace actioncache::testing
