// The pi0-shaped reference VLA end to end: exported by
// models/reference_vla/export_reference_vla.py at build time, served by
// the real policy_server (SentencePiece tokenization in the server) on
// the real cache_service, both on loopback. A miss answers what eager
// PyTorch computes for the same noise, at the robot's 6 of 32 padded
// dims; a successful episode commits; the same scene then hits at
// N_hit 1 and 0.
#include <gtest/gtest.h>

#include <fstream>

#include "absl/strings/str_cat.h"
#include "actioncache/client/policy_client.h"
#include "cache_service_process.h"
#include "support/reference_vla_checks.h"

namespace actioncache::testing {
namespace {

constexpr float kTolerance = 1e-4f;  // as reference_vla_test

std::string Model(const std::string& name) {
  return absl::StrCat(AC_TEST_MODELS, "/", name, ".pt");
}

v1::Observation Obs(const VlaCheck& c) {
  v1::Observation o;
  o.set_instruction(c.instruction);
  v1::Tensor& img = (*o.mutable_tensors())["observation.images.base"];
  img.set_dtype(v1::DTYPE_UINT8);
  for (int d : {32, 32, 3}) img.add_shape(d);
  img.set_data(CheckImage(c.image_seed, 32));
  v1::Tensor& s = (*o.mutable_tensors())["observation.state"];
  s.set_dtype(v1::DTYPE_FLOAT32);
  s.add_shape(6);
  s.set_data(c.state.data(), c.state.size() * 4);
  return o;
}

std::vector<float> Actions(const v1::PredictResponse& r) {
  std::vector<float> a(r.actions().data().size() / 4);
  std::memcpy(a.data(), r.actions().data().data(), a.size() * 4);
  return a;
}

class ReferenceVlaServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::ifstream(Model("reference_vla"))) {
      GTEST_SKIP() << "built without SentencePiece";
    }
    dir_ = MakeTempDir("reference_vla_it_");
    cache_ = std::make_unique<CacheServiceProcess>(dir_);
    cache_port_ = PickFreePort();
    ASSERT_TRUE(cache_->Start(cache_port_).ok()) << cache_->log_path();
    checks_ = ReadVlaChecks(
        absl::StrCat(AC_TEST_MODELS, "/reference_vla_check.tsv"));
    ASSERT_EQ(checks_.size(), 4u);
  }

  std::unique_ptr<ServerProcess> Serve(const std::string& model) {
    auto p = std::make_unique<ServerProcess>(
        AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService", dir_, model,
        std::vector<std::string>{
            "--model=" + Model(model),
            absl::StrCat("--cache=127.0.0.1:", cache_port_),
            "--cache_namespace=" + model, "--key_dim=64", "--density=0.05",
            "--t_hit=0.99", "--n_hit_levels=0,1", "--max_queue_delay_us=0",
            "--lookup_timeout_ms=500"});
    EXPECT_TRUE(p->Start().ok()) << p->log_path();
    return p;
  }

  client::PolicyClient Client(const ServerProcess& p) {
    client::PolicyClientOptions o;
    o.channel.target = p.target();
    return client::PolicyClient(o);
  }

  v1::PredictOptions Seeded(const VlaCheck& c) {
    v1::PredictOptions o;
    o.set_noise_seed(c.noise_seed);
    return o;
  }

  std::string dir_;
  int cache_port_ = 0;
  std::unique_ptr<CacheServiceProcess> cache_;
  std::vector<VlaCheck> checks_;
};

TEST_F(ReferenceVlaServerTest, PolicyInfoStatesTheContract) {
  auto server = Serve("reference_vla");
  client::PolicyClient c = Client(*server);
  auto info = c.GetPolicyInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->model_name(), "reference_vla");
  EXPECT_EQ(info->action_dim(), 6);
  EXPECT_EQ(info->model_action_dim(), 32);
  EXPECT_EQ(info->prompt_length(), 16);
  EXPECT_TRUE(info->state_in_key());
  EXPECT_EQ(info->key_source_dim(), 32 * 128 + 6);
  EXPECT_EQ(info->time_convention(), "noise_at_1");
}

TEST_F(ReferenceVlaServerTest, MissMatchesEagerThenCommitsThenHits) {
  auto server = Serve("reference_vla");
  client::PolicyClient c = Client(*server);
  const VlaCheck& scene = checks_[0];
  ASSERT_TRUE(c.StartEpisode("vla-1", "arm-1", "press").ok());
  auto miss = c.Predict("vla-1", 0, Obs(scene), Seeded(scene));
  ASSERT_TRUE(miss.ok()) << miss.status();
  EXPECT_FALSE(miss->cache().hit());
  EXPECT_EQ(miss->cache().nfe(), 10);
  EXPECT_TRUE(miss->cache().staged());
  ASSERT_EQ(miss->actions().shape_size(), 2);
  EXPECT_EQ(miss->actions().shape(0), 10);
  EXPECT_EQ(miss->actions().shape(1), 6);
  EXPECT_LT(MaxAbsDiff(Actions(*miss), scene.actions), kTolerance);
  auto end = c.EndEpisode("vla-1", "arm-1", v1::EPISODE_OUTCOME_SUCCESS);
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(end->cache_entries(), 1);

  ASSERT_TRUE(c.StartEpisode("vla-2", "arm-2", "press").ok());
  auto one = c.Predict("vla-2", 0, Obs(scene));  // N_hit = 1
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_TRUE(one->cache().hit());
  EXPECT_EQ(one->cache().nfe(), 1);
  EXPECT_GT(one->cache().similarity(), 0.9999f);
  // The last step from the cached 32-wide x_{N-1}, under the same
  // condition: the miss's own last step.
  EXPECT_LT(MaxAbsDiff(Actions(*one), Actions(*miss)), 1e-5f);
  v1::PredictOptions zero;
  zero.set_n_hit(0);
  auto none = c.Predict("vla-2", 1, Obs(scene), zero);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_TRUE(none->cache().hit());
  EXPECT_EQ(none->cache().nfe(), 0);
  EXPECT_EQ(Actions(*none), Actions(*miss));  // the cached chunk itself
  // Another prompt is another prefix, so another key.
  auto other = c.Predict("vla-2", 2, Obs(checks_[1]));
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other->cache().hit());
}

// pi0's prefix never sees the state: exported without state_in_key, two
// poses of one scene get one key.
TEST_F(ReferenceVlaServerTest, AKeyWithoutTheStateCannotTellPosesApart) {
  VlaCheck moved = checks_[0];
  moved.state = checks_[3].state;  // same prompt and picture, other pose
  for (const std::string model : {"reference_vla", "reference_vla_nostate"}) {
    auto server = Serve(model);
    client::PolicyClient c = Client(*server);
    ASSERT_TRUE(c.StartEpisode(model + "-1", "arm-1", "press").ok());
    ASSERT_TRUE(c.Predict(model + "-1", 0, Obs(checks_[0])).ok());
    ASSERT_TRUE(
        c.EndEpisode(model + "-1", "arm-1", v1::EPISODE_OUTCOME_SUCCESS).ok());
    auto r = c.Predict(model + "-2", 0, Obs(moved));
    ASSERT_TRUE(r.ok()) << r.status();
    auto info = c.GetPolicyInfo();
    ASSERT_TRUE(info.ok());
    if (model == "reference_vla") {
      EXPECT_LT(r->cache().similarity(), 0.9999f);
      EXPECT_TRUE(info->key_ignores().empty());
    } else {
      EXPECT_GT(r->cache().similarity(), 0.99999f);
      EXPECT_TRUE(r->cache().hit());
      ASSERT_EQ(info->key_ignores_size(), 1);
      EXPECT_EQ(info->key_ignores(0), "observation.state");
      EXPECT_FALSE(info->state_in_key());
    }
  }
}

}  // namespace
}  // namespace actioncache::testing
