// policy_server and cache_service end to end, both real binaries on
// loopback, serving the Python-authored test policy (analytic, D = 64):
// misses then hits after a successful episode, failed episodes leave the
// cache unchanged, two servers share one cache, and Predict keeps
// answering while the cache service is down, then hits again.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "actioncache/client/policy_client.h"
#include "actioncache/policy_grpc/jpeg.h"
#include "cache_service_process.h"
#include "python_test_policy.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "policy-it";

v1::Observation Obs(int step, float variant = 0) {
  return PythonPolicyObservation({0.1f * step, 1.0f + variant, -0.5f, 0.25f},
                                 std::string(192, static_cast<char>(10 * step)));
}

class PolicyServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("policy_it_");
    cache_ = std::make_unique<CacheServiceProcess>(dir_);
    cache_port_ = PickFreePort();
    ASSERT_TRUE(cache_->Start(cache_port_).ok()) << cache_->log_path();
    policy_ = StartPolicy("policy_server");
  }

  std::unique_ptr<ServerProcess> StartPolicy(const std::string& name) {
    auto p = std::make_unique<ServerProcess>(
        AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService", dir_, name,
        std::vector<std::string>{
            absl::StrCat("--model=", AC_PYTHON_POLICY),
            absl::StrCat("--cache=127.0.0.1:", cache_port_),
            absl::StrCat("--cache_namespace=", kNs), "--key_dim=32",
            "--density=0.25", "--t_hit=0.995", "--max_queue_delay_us=0",
            "--lookup_timeout_ms=200"});
    EXPECT_TRUE(p->Start().ok()) << p->log_path();
    return p;
  }

  client::PolicyClient Client(const ServerProcess& p) {
    client::PolicyClientOptions o;
    o.channel.target = p.target();
    return client::PolicyClient(o);
  }

  // Runs `steps` Predicts of one episode; returns the responses.
  std::vector<v1::PredictResponse> RunEpisode(client::PolicyClient& c,
                                              const std::string& ep, int steps,
                                              v1::EpisodeOutcome outcome,
                                              int64_t* cache_entries = nullptr) {
    EXPECT_TRUE(c.StartEpisode(ep, "arm-1", "press_button").ok());
    std::vector<v1::PredictResponse> out;
    for (int s = 0; s < steps; ++s) {
      auto r = c.Predict(ep, s, Obs(s));
      EXPECT_TRUE(r.ok()) << r.status();
      if (r.ok()) out.push_back(*r);
    }
    auto end = c.EndEpisode(ep, "arm-1", outcome);
    EXPECT_TRUE(end.ok()) << end.status();
    if (end.ok() && cache_entries) *cache_entries = end->cache_entries();
    return out;
  }

  std::string dir_;
  int cache_port_ = 0;
  std::unique_ptr<CacheServiceProcess> cache_;
  std::unique_ptr<ServerProcess> policy_;
};

TEST_F(PolicyServerTest, MissesThenHitsAfterASuccessfulEpisode) {
  client::PolicyClient c = Client(*policy_);
  auto info = c.GetPolicyInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->model_name(), "python-test-policy");
  EXPECT_EQ(info->key_source_dim(), 64);
  int64_t committed = 0;
  auto first = RunEpisode(c, "ep-1", 5, v1::EPISODE_OUTCOME_SUCCESS, &committed);
  ASSERT_EQ(first.size(), 5u);
  for (const auto& r : first) {
    EXPECT_FALSE(r.cache().hit());
    EXPECT_EQ(r.cache().nfe(), 10);
    EXPECT_TRUE(r.cache().staged());
    EXPECT_EQ(r.actions().shape_size(), 2);
  }
  EXPECT_EQ(committed, 5);
  auto second = RunEpisode(c, "ep-2", 5, v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_EQ(second.size(), 5u);
  for (const auto& r : second) {
    EXPECT_TRUE(r.cache().hit());
    EXPECT_EQ(r.cache().nfe(), 1);
    EXPECT_GT(r.cache().similarity(), 0.995f);
    EXPECT_GT(r.timing().total_us(), 0);
  }
  auto stats = cache_->Client()->GetStats(kNs);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->entries, 5);
  EXPECT_EQ(stats->commits, 2);  // the second, all hits, committed nothing
}

TEST_F(PolicyServerTest, FailedEpisodeLeavesTheCacheUnchanged) {
  client::PolicyClient c = Client(*policy_);
  int64_t discarded = 0;
  RunEpisode(c, "ep-fail", 4, v1::EPISODE_OUTCOME_FAILURE, &discarded);
  EXPECT_EQ(discarded, 4);
  auto stats = cache_->Client()->GetStats(kNs);
  EXPECT_EQ(stats->entries, 0);
  EXPECT_EQ(stats->aborts, 1);
  auto again = RunEpisode(c, "ep-next", 4, v1::EPISODE_OUTCOME_ABORTED);
  for (const auto& r : again) EXPECT_FALSE(r.cache().hit());
}

TEST_F(PolicyServerTest, TwoServersShareOneCache) {
  std::unique_ptr<ServerProcess> second = StartPolicy("policy_server_2");
  client::PolicyClient a = Client(*policy_);
  client::PolicyClient b = Client(*second);
  RunEpisode(a, "ep-a", 3, v1::EPISODE_OUTCOME_SUCCESS);
  auto on_b = RunEpisode(b, "ep-b", 3, v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_EQ(on_b.size(), 3u);
  for (const auto& r : on_b) EXPECT_TRUE(r.cache().hit());
  auto ia = a.GetPolicyInfo(), ib = b.GetPolicyInfo();
  EXPECT_EQ(ia->key_space_fingerprint(), ib->key_space_fingerprint());
}

TEST_F(PolicyServerTest, PredictSurvivesTheCacheGoingDownAndComingBack) {
  client::PolicyClient c = Client(*policy_);
  RunEpisode(c, "ep-1", 3, v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_TRUE(cache_->Stop(SIGKILL).ok());
  ASSERT_TRUE(c.StartEpisode("ep-down", "arm-1", "").ok());
  for (int s = 0; s < 3; ++s) {
    auto r = c.Predict("ep-down", s, Obs(s));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->cache().fallback());
    EXPECT_EQ(r->cache().nfe(), 10);
  }
  auto end = c.EndEpisode("ep-down", "arm-1", v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_TRUE(end.ok()) << end.status();
  ASSERT_TRUE(cache_->Start(cache_port_).ok());
  // The server reconnects by itself and hits the entries committed before
  // the crash.
  bool hit = false;
  ASSERT_TRUE(c.StartEpisode("ep-back", "arm-1", "").ok());
  for (int attempt = 0; attempt < 50 && !hit; ++attempt) {
    auto r = c.Predict("ep-back", 0, Obs(0));
    ASSERT_TRUE(r.ok());
    hit = r->cache().hit();
    if (!hit) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(hit);
}

TEST_F(PolicyServerTest, CameraFramesMayArriveAsJpeg) {
  client::PolicyClient c = Client(*policy_);
  ASSERT_TRUE(c.StartEpisode("ep-jpeg", "arm-1", "").ok());
  v1::Observation o = Obs(2);
  engine::HostTensor frame{engine::DType::kUInt8, {8, 8, 3},
                           std::string(192, static_cast<char>(20))};
  o.mutable_tensors()->erase("camera");
  (*o.mutable_jpeg_images())["camera"] = *policy_grpc::EncodeJpeg(frame);
  auto r = c.Predict("ep-jpeg", 0, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->cache().nfe(), 10);
  (*o.mutable_jpeg_images())["camera"] = "not a jpeg";
  EXPECT_EQ(c.Predict("ep-jpeg", 1, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(PolicyServerTest, AModelReadingTokensGetsThemFromTheServer) {
  const std::string model = absl::StrCat(AC_TEST_MODELS, "/token_policy.pt");
  if (!std::ifstream(model)) GTEST_SKIP() << "built without SentencePiece";
  ServerProcess tokens(AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService",
                       dir_, "token_server",
                       PythonPolicyServerFlags(
                           model, absl::StrCat("127.0.0.1:", cache_port_),
                           "tokens", "0.999"));
  ASSERT_TRUE(tokens.Start().ok()) << tokens.log_path();
  client::PolicyClient c = Client(tokens);
  auto obs = [](const std::string& instruction) {
    v1::Observation o = PythonPolicyObservation({1, 2, 3, 4}, "");
    o.mutable_tensors()->erase("camera");
    o.set_instruction(instruction);
    return o;
  };
  ASSERT_TRUE(c.StartEpisode("tok-1", "arm-1", "press").ok());
  auto miss = c.Predict("tok-1", 0, obs("press the red button"));
  ASSERT_TRUE(miss.ok()) << miss.status();
  EXPECT_TRUE(miss->cache().staged());
  auto end = c.EndEpisode("tok-1", "arm-1", v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->cache_entries(), 1);
  ASSERT_TRUE(c.StartEpisode("tok-2", "arm-1", "press").ok());
  auto hit = c.Predict("tok-2", 0, obs("press the red button"));
  ASSERT_TRUE(hit.ok());
  EXPECT_TRUE(hit->cache().hit());
  auto other = c.Predict("tok-2", 1, obs("open the drawer"));
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other->cache().hit());  // other tokens, another key
}

TEST_F(PolicyServerTest, BadRequestsGetPreciseCodes) {
  client::PolicyClient c = Client(*policy_);
  // An episode the cache does not know is served, and nothing is staged.
  auto unknown = c.Predict("never-started", 0, Obs(0));
  ASSERT_TRUE(unknown.ok()) << unknown.status();
  EXPECT_FALSE(unknown->cache().staged());
  ASSERT_TRUE(c.StartEpisode("ep", "arm-1", "").ok());
  v1::Observation wrong = Obs(0);
  (*wrong.mutable_tensors())["state"].set_shape(0, 5);
  EXPECT_EQ(c.Predict("ep", 0, wrong).status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::Observation missing = Obs(0);
  missing.mutable_tensors()->erase("camera");
  EXPECT_EQ(c.Predict("ep", 0, missing).status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::PredictOptions bad_level;
  bad_level.set_n_hit(4);
  EXPECT_EQ(c.Predict("ep", 0, Obs(0), bad_level).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c.StartEpisode("ep", "arm-2", "").status().code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(c.EndEpisode("ep", "arm-2", v1::EPISODE_OUTCOME_SUCCESS)
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(c.EndEpisode("ep", "arm-1", v1::EPISODE_OUTCOME_FAILURE).ok());
}

}  // namespace
}  // namespace actioncache::testing
