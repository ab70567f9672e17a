// Identity and authorization with the real binaries on loopback:
// cache_service and policy_server with TLS and client certificates
// (generated at run time by scripts/make_dev_certs.sh with the openssl
// CLI), and with bearer tokens over plaintext loopback. Robots reach
// PolicyService only, as themselves; policy servers reach the cache's
// data calls; only admins change or drop namespaces; callers without a
// credential get UNAUTHENTICATED. And a server refuses to listen beyond
// loopback without credentials unless told to.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "actioncache/client/near_cache.h"
#include "actioncache/client/policy_client.h"
#include "actioncache/rpc/auth.h"
#include "cache_service_process.h"
#include "python_test_policy.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "auth-it";

v1::Observation Obs(int step) {
  return PythonPolicyObservation({0.1f * step, 1.0f, -0.5f, 0.25f},
                                 std::string(192, static_cast<char>(step)));
}

std::vector<std::string> PolicyFlags(const std::string& cache_target) {
  return PythonPolicyServerFlags(AC_PYTHON_POLICY, cache_target, kNs, "0.995");
}

class AuthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("auth_it_");
    const std::string cmd = absl::StrCat("bash ", AC_SOURCE_DIR,
                                         "/scripts/make_dev_certs.sh ", dir_,
                                         " > ", dir_, "/certs.log 2>&1");
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir_ << "/certs.log";
  }

  // TLS credentials of client `name` ("" for none: server-only TLS).
  client::ChannelOptions Tls(const std::string& name) const {
    client::ChannelOptions o;
    client::CredentialFiles f;
    f.tls_ca = dir_ + "/ca.pem";
    if (!name.empty()) {
      f.tls_cert = dir_ + "/" + name + ".pem";
      f.tls_key = dir_ + "/" + name + ".key";
    }
    EXPECT_TRUE(client::LoadCredentialFiles(f, &o).ok());
    o.tls_server_name = "localhost";
    return o;
  }

  std::vector<std::string> ServerTlsFlags() const {
    return {absl::StrCat("--tls_cert=", dir_, "/server.pem"),
            absl::StrCat("--tls_key=", dir_, "/server.key"),
            absl::StrCat("--tls_client_ca=", dir_, "/ca.pem")};
  }

  client::PolicyClient Robot(const ServerProcess& p, client::ChannelOptions o) {
    client::PolicyClientOptions po;
    po.channel = std::move(o);
    po.channel.target = p.target();
    return client::PolicyClient(po);
  }

  std::unique_ptr<cache::Cache> CacheAs(const ServerProcess& p,
                                        client::ChannelOptions o) {
    client::RemoteCacheOptions ro;
    ro.channel = std::move(o);
    ro.channel.target = p.target();
    ro.lookup_timeout = absl::Seconds(5);
    return client::NewRemoteCache(ro);
  }

  std::string dir_;
};

TEST_F(AuthTest, MutualTlsGivesEachRoleItsCalls) {
  CacheServiceProcess cache(dir_, ServerTlsFlags());
  cache.set_health_credentials(Tls(""));
  ASSERT_TRUE(cache.Start().ok()) << cache.log_path();
  std::vector<std::string> flags = PolicyFlags(cache.target());
  for (const std::string& f : ServerTlsFlags()) flags.push_back(f);
  for (const std::string& f :
       {absl::StrCat("--cache_tls_ca=", dir_, "/ca.pem"),
        absl::StrCat("--cache_tls_cert=", dir_, "/policy-server.pem"),
        absl::StrCat("--cache_tls_key=", dir_, "/policy-server.key"),
        std::string("--cache_tls_server_name=localhost")}) {
    flags.push_back(f);
  }
  ServerProcess policy(AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService",
                       dir_, "policy_server", flags);
  policy.set_health_credentials(Tls(""));
  ASSERT_TRUE(policy.Start().ok()) << policy.log_path();

  // A robot with its certificate runs an episode; the cache commits it.
  client::PolicyClient arm1 = Robot(policy, Tls("arm-1"));
  ASSERT_TRUE(arm1.StartEpisode("ep-1", "arm-1", "press").ok());
  auto r = arm1.Predict("ep-1", 0, Obs(0));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->cache().fallback());  // the policy server reached the cache
  EXPECT_TRUE(r->cache().staged());
  // It may not act as another robot, and another may not end its episode.
  v1::PredictRequest as_other;
  as_other.set_episode_id("ep-1");
  as_other.set_robot_id("arm-2");
  *as_other.mutable_observation() = Obs(1);
  EXPECT_EQ(arm1.Predict(as_other).status().code(),
            absl::StatusCode::kPermissionDenied);
  client::PolicyClient arm2 = Robot(policy, Tls("arm-2"));
  EXPECT_EQ(arm2.EndEpisode("ep-1", "", v1::EPISODE_OUTCOME_ABORTED)
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
  auto end = arm1.EndEpisode("ep-1", "arm-1", v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->cache_entries(), 1);

  // TLS without a client certificate: UNAUTHENTICATED on both servers;
  // plaintext to a TLS port: no connection at all.
  client::PolicyClient anonymous = Robot(policy, Tls(""));
  EXPECT_EQ(anonymous.Predict("ep-2", 0, Obs(0)).status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(CacheAs(cache, Tls(""))->GetStats(kNs).status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(CacheAs(cache, {})->GetStats(kNs).status().code(),
            absl::StatusCode::kUnavailable);

  // Roles at the cache: robots have no data calls; policy servers may not
  // drop; admins may.
  std::unique_ptr<cache::Cache> robot_cache = CacheAs(cache, Tls("arm-1"));
  EXPECT_EQ(robot_cache->GetStats(kNs).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(robot_cache->Abort(kNs, {"ep-1", "arm-1"}, "").status().code(),
            absl::StatusCode::kPermissionDenied);
  std::unique_ptr<cache::Cache> server_cache =
      CacheAs(cache, Tls("policy-server"));
  EXPECT_EQ(server_cache->GetStats(kNs)->entries, 1);
  EXPECT_EQ(server_cache->DropNamespace(kNs).status().code(),
            absl::StatusCode::kPermissionDenied);
  cache::NamespaceUpdate update;
  update.default_t_hit = 0.9f;
  EXPECT_EQ(server_cache->UpdateNamespace(kNs, update).status().code(),
            absl::StatusCode::kPermissionDenied);
  cache::PurgeFilter arm1_entries;
  arm1_entries.robot_id = "arm-1";
  EXPECT_EQ(server_cache->Purge(kNs, arm1_entries).status().code(),
            absl::StatusCode::kPermissionDenied);
  std::unique_ptr<cache::Cache> admin = CacheAs(cache, Tls("admin"));
  EXPECT_EQ(admin->ListRobotStats(kNs)->at(0).robot_id, "arm-1");
  EXPECT_EQ(admin->Purge(kNs, arm1_entries)->size(), 1u);
  EXPECT_EQ(*admin->DropNamespace(kNs), 0);
}

TEST_F(AuthTest, BearerTokensOverPlaintextLoopback) {
  const std::string tokens = dir_ + "/tokens";
  std::ofstream(tokens) << "# token identity role\n"
                        << "robot-token-0123456789 arm-1 robot\n"
                        << "server-token-0123456789 policy-0 policy_server\n"
                        << "admin-token-0123456789 ops admin\n";
  std::ofstream(dir_ + "/server.token") << "server-token-0123456789\n";
  CacheServiceProcess cache(dir_, {absl::StrCat("--token_file=", tokens)});
  ASSERT_TRUE(cache.Start().ok()) << cache.log_path();
  std::vector<std::string> flags = PolicyFlags(cache.target());
  flags.push_back(absl::StrCat("--token_file=", tokens));
  flags.push_back(absl::StrCat("--cache_bearer_token_file=", dir_, "/server.token"));
  ServerProcess policy(AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService",
                       dir_, "policy_server", flags);
  ASSERT_TRUE(policy.Start().ok()) << policy.log_path();

  client::ChannelOptions robot;
  robot.bearer_token = "robot-token-0123456789";
  client::PolicyClient arm1 = Robot(policy, robot);
  ASSERT_TRUE(arm1.StartEpisode("ep", "", "press").ok());  // acts as arm-1
  auto r = arm1.Predict("ep", 0, Obs(0));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->cache().staged());
  EXPECT_EQ(arm1.EndEpisode("ep", "arm-1", v1::EPISODE_OUTCOME_SUCCESS)
                ->cache_entries(),
            1);

  client::ChannelOptions wrong;
  wrong.bearer_token = "not-a-token-0123456789";
  EXPECT_EQ(Robot(policy, wrong).Predict("ep2", 0, Obs(0)).status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(Robot(policy, {}).StartEpisode("ep2", "arm-1", "").status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(CacheAs(cache, robot)->GetStats(kNs).status().code(),
            absl::StatusCode::kPermissionDenied);
  client::ChannelOptions admin;
  admin.bearer_token = "admin-token-0123456789";
  auto stats = CacheAs(cache, admin)->GetStats(kNs);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_EQ(stats->entries, 1);
  auto info = CacheAs(cache, admin)->GetEpisode(kNs, "ep");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->robot_id, "arm-1");  // the token's identity, not the request's

  // Read replicas are policy servers' and admins': a robot may neither
  // follow a namespace nor report lookups.
  EXPECT_EQ(CacheAs(cache, robot)->ReportLookups(kNs, "any", {}).code(),
            absl::StatusCode::kPermissionDenied);
  client::ChannelOptions server;
  server.bearer_token = "server-token-0123456789";
  for (const client::ChannelOptions& who : {robot, server}) {
    client::NearCacheOptions n;
    n.remote.channel = who;
    n.remote.channel.target = cache.target();
    n.ns = kNs;
    auto near = client::NewNearCache(n);
    const bool is_server = who.bearer_token == server.bearer_token;
    for (int i = 0; i < 500; ++i) {  // bounded: 10 s
      const client::ReplicaStatus st = near->status();
      if (st.synced || st.reconnects >= 2) break;
      absl::SleepFor(absl::Milliseconds(20));
    }
    EXPECT_EQ(near->status().synced, is_server) << who.bearer_token;
  }
}

TEST_F(AuthTest, OnlyAdminsCreateNamespacesWhenAsked) {
  const std::string tokens = dir_ + "/tokens";
  std::ofstream(tokens) << "server-token-0123456789 policy-0 policy_server\n"
                        << "admin-token-0123456789 ops admin\n";
  cache::NamespaceConfig config;
  config.key_space_fingerprint = "fp";
  config.key_dim = 4;
  config.value_shape = {1, 1};
  client::ChannelOptions server, admin;
  server.bearer_token = "server-token-0123456789";
  admin.bearer_token = "admin-token-0123456789";
  {
    CacheServiceProcess open(dir_, {absl::StrCat("--token_file=", tokens)});
    ASSERT_TRUE(open.Start().ok());
    EXPECT_TRUE(CacheAs(open, server)->CreateNamespace("a", config).ok());
  }
  CacheServiceProcess strict(dir_, {absl::StrCat("--token_file=", tokens),
                                    "--admin_creates_namespaces"});
  ASSERT_TRUE(strict.Start().ok());
  EXPECT_EQ(CacheAs(strict, server)->CreateNamespace("b", config).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(CacheAs(strict, admin)->CreateNamespace("b", config).ok());
  EXPECT_TRUE(CacheAs(strict, server)->GetNamespace("b").ok());
}

TEST_F(AuthTest, NoListeningBeyondLoopbackWithoutCredentials) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
      {AC_CACHE_SERVICE_BIN,
       {"--listen=0.0.0.0:0", absl::StrCat("--db_path=", dir_, "/x.db")}},
      {AC_POLICY_SERVER_BIN,
       {"--listen=0.0.0.0:0", absl::StrCat("--model=", AC_PYTHON_POLICY),
        "--cache=none", "--density=0.25"}}};
  int i = 0;
  for (const auto& [binary, args] : runs) {
    const std::string log_path = absl::StrCat(dir_, "/refused-", i++, ".log");
    auto p = Subprocess::Start(binary, args, log_path);
    ASSERT_TRUE(p.ok());
    // It exits on its own, before listening (signal 0 sends nothing).
    auto code = p->Stop(0, absl::Seconds(30));
    ASSERT_TRUE(code.ok()) << code.status();
    EXPECT_EQ(*code, 1) << binary;
    std::ifstream log(log_path);
    std::string text((std::istreambuf_iterator<char>(log)), {});
    EXPECT_NE(text.find("refusing to listen on 0.0.0.0:0"), std::string::npos)
        << text;
  }
}

TEST(AuthOptionsTest, LoopbackAddressesAndFileChecks) {
  EXPECT_TRUE(rpc::IsLoopbackAddress("127.0.0.1:50051"));
  EXPECT_TRUE(rpc::IsLoopbackAddress("127.3.4.5:1"));
  EXPECT_TRUE(rpc::IsLoopbackAddress("localhost:50051"));
  EXPECT_TRUE(rpc::IsLoopbackAddress("[::1]:50051"));
  EXPECT_FALSE(rpc::IsLoopbackAddress("0.0.0.0:50051"));
  EXPECT_FALSE(rpc::IsLoopbackAddress("[::]:50051"));
  EXPECT_FALSE(rpc::IsLoopbackAddress("10.0.0.7:50051"));
  auto off = rpc::Authenticator::Create({});
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE((*off)->enabled());
  EXPECT_EQ((*off)->CheckListen("0.0.0.0:1").code(),
            absl::StatusCode::kFailedPrecondition);
  rpc::AuthOptions allowed;
  allowed.allow_insecure_remote = true;
  EXPECT_TRUE((*rpc::Authenticator::Create(allowed))->CheckListen("0.0.0.0:1").ok());
  rpc::AuthOptions ca_only;
  ca_only.tls_client_ca_file = "/nonexistent/ca.pem";
  EXPECT_EQ(rpc::Authenticator::Create(ca_only).status().code(),
            absl::StatusCode::kInvalidArgument);
  const std::string bad = ::testing::TempDir() + "/bad_tokens";
  std::ofstream(bad) << "short arm-1 robot\n";
  rpc::AuthOptions tokens;
  tokens.token_file = bad;
  EXPECT_EQ(rpc::Authenticator::Create(tokens).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace actioncache::testing
