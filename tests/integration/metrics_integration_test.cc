// Prometheus metrics of both services, scraped over HTTP from the real
// binaries on loopback (--metrics_listen): after an episode with a miss,
// a commit, a hit and a refused Predict, the counters say so.
#include <gtest/gtest.h>
#include <httplib.h>

#include <regex>

#include "absl/strings/str_cat.h"
#include "actioncache/client/policy_client.h"
#include "cache_service_process.h"
#include "python_test_policy.h"

namespace actioncache::testing {
namespace {

// The metrics page at 127.0.0.1:port, or "" when it cannot be read.
std::string Scrape(int port) {
  httplib::Client http("127.0.0.1", port);
  http.set_connection_timeout(5);
  auto r = http.Get("/metrics");
  return r && r->status == 200 ? r->body : "";
}

// The value of the sample `series` (name and labels exactly as exposed),
// or -1 when the page has none.
double Sample(const std::string& page, const std::string& series) {
  const size_t at = page.find("\n" + series + " ");
  if (at == std::string::npos) return -1;
  return std::stod(page.substr(at + series.size() + 2));
}

class MetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("metrics_it_");
    cache_metrics_ = PickFreePort();
    cache_ = std::make_unique<CacheServiceProcess>(
        dir_, std::vector<std::string>{
                  absl::StrCat("--metrics_listen=127.0.0.1:", cache_metrics_)});
    cache_port_ = PickFreePort();
    ASSERT_TRUE(cache_->Start(cache_port_).ok()) << cache_->log_path();
    policy_metrics_ = PickFreePort();
    std::vector<std::string> flags = PythonPolicyServerFlags(
        AC_PYTHON_POLICY, absl::StrCat("127.0.0.1:", cache_port_), "metrics");
    flags.push_back(absl::StrCat("--metrics_listen=127.0.0.1:", policy_metrics_));
    policy_ = std::make_unique<ServerProcess>(
        AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService", dir_, "policy",
        flags);
    ASSERT_TRUE(policy_->Start().ok()) << policy_->log_path();
  }

  std::string dir_;
  int cache_port_ = 0, cache_metrics_ = 0, policy_metrics_ = 0;
  std::unique_ptr<CacheServiceProcess> cache_;
  std::unique_ptr<ServerProcess> policy_;
};

TEST_F(MetricsTest, CountersMoveWithTheTraffic) {
  client::PolicyClientOptions o;
  o.channel.target = policy_->target();
  client::PolicyClient c(o);
  const v1::Observation scene =
      PythonPolicyObservation({0.1f, 0.2f, 0.3f, 0.4f}, std::string(192, 'x'));
  ASSERT_TRUE(c.StartEpisode("m-1", "arm-1", "press").ok());
  ASSERT_TRUE(c.Predict("m-1", 0, scene).ok());
  ASSERT_TRUE(c.EndEpisode("m-1", "arm-1", v1::EPISODE_OUTCOME_SUCCESS).ok());
  auto hit = c.Predict("m-2", 0, scene);
  ASSERT_TRUE(hit.ok());
  ASSERT_TRUE(hit->cache().hit());
  v1::Observation bad = scene;
  bad.mutable_tensors()->erase("camera");
  EXPECT_FALSE(c.Predict("m-2", 1, bad).ok());

  const std::string policy = Scrape(policy_metrics_);
  ASSERT_FALSE(policy.empty());
  EXPECT_EQ(Sample(policy, "actioncache_predict_total{path=\"miss\"}"), 1);
  EXPECT_EQ(Sample(policy, "actioncache_predict_total{path=\"hit\"}"), 1);
  EXPECT_EQ(Sample(policy, "actioncache_predict_nfe_count"), 2);
  EXPECT_EQ(Sample(policy, "actioncache_predict_hit_similarity_count"), 1);
  EXPECT_EQ(Sample(policy,
                   "actioncache_predict_stage_seconds_count{stage=\"encode\"}"),
            2);
  const std::string predict = "method=\"/actioncache.v1.PolicyService/Predict\"";
  EXPECT_EQ(Sample(policy, "actioncache_rpc_requests_total{code=\"OK\"," +
                               predict + "}"),
            2);
  EXPECT_EQ(Sample(policy, "actioncache_rpc_requests_total{code=\""
                           "INVALID_ARGUMENT\"," + predict + "}"),
            1);
  EXPECT_EQ(Sample(policy, "actioncache_rpc_duration_seconds_count{" +
                               predict + "}"),
            3);

  const std::string cache = Scrape(cache_metrics_);
  ASSERT_FALSE(cache.empty());
  EXPECT_EQ(Sample(cache, "actioncache_cache_entries{namespace=\"metrics\"}"), 1);
  EXPECT_EQ(Sample(cache, "actioncache_cache_commits_total{namespace=\"metrics\"}"),
            1);
  EXPECT_EQ(Sample(cache, "actioncache_cache_lookups_total{namespace=\"metrics\","
                          "result=\"hit\"}"),
            1);
  EXPECT_GT(Sample(cache, "actioncache_cache_capacity{namespace=\"metrics\"}"), 0);
  EXPECT_EQ(Sample(cache, "actioncache_store_write_seconds_count{op=\"commit\"}"),
            1);
  EXPECT_GT(Sample(cache, "actioncache_store_write_seconds_sum{op=\"commit\"}"),
            0);
  EXPECT_EQ(Sample(cache, "actioncache_store_write_failures_total{op=\"commit\"}"),
            0);
  EXPECT_EQ(Sample(cache, "actioncache_rpc_requests_total{code=\"OK\",method=\""
                          "/actioncache.v1.CacheService/Commit\"}"),
            1);
}

}  // namespace
}  // namespace actioncache::testing
