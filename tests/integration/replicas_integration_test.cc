// Three policy_server replicas sharing one cache_service, all real
// binaries on loopback, with a client that sends each call of each episode
// to another replica (round-robin per call, as a load balancer without
// affinity would). Checks:
//   - after success every staged entry is visible, after failure none;
//   - a retried EndEpisode, with the same request_id, through another
//     replica, commits once;
//   - a replica killed with SIGKILL in the middle of an episode leaves the
//     episode finishable through another one, and nothing partial is ever
//     visible.
// Each test runs with the replicas' lookups remote and again with near
// caches: a near replica sees an episode opened elsewhere (its lookup goes
// to the service until then) and a commit a moment after it is
// acknowledged, so there visibility is polled for.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "actioncache/client/policy_client.h"
#include "actioncache/common/splitmix64.h"
#include "cache_service_process.h"
#include "python_test_policy.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "replicas";
constexpr int kReplicas = 3;

v1::Observation Obs(int episode, int step) {
  // Every (episode, step) its own scene, so no call hits another's entry:
  // random pixels, as the policy's key is mostly the first 60 of them.
  SplitMix64 rng(episode * 1000 + step + 1);
  std::string pixels(192, '\0');
  for (char& p : pixels) p = static_cast<char>(rng.Next() >> 56);
  return PythonPolicyObservation(
      {0.37f * episode, 0.11f * step, -0.5f, 0.25f + 0.01f * episode * step},
      pixels);
}

// One episode as the robot sees it: the steps it was told were staged.
struct RobotEpisode {
  std::string id, robot;
  std::vector<int64_t> staged;
};

class ReplicasTest : public ::testing::TestWithParam<const char*> {
 protected:
  bool NearMode() const { return std::string(GetParam()) == "near"; }

  void SetUp() override {
    dir_ = MakeTempDir("replicas_it_");
    cache_ = std::make_unique<CacheServiceProcess>(dir_);
    ASSERT_TRUE(cache_->Start(PickFreePort()).ok()) << cache_->log_path();
    for (int i = 0; i < kReplicas; ++i) {
      replicas_.push_back(std::make_unique<ServerProcess>(
          AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService", dir_,
          absl::StrCat("policy_server_", i),
          Flags()));
      ASSERT_TRUE(replicas_.back()->Start().ok()) << replicas_.back()->log_path();
      client::PolicyClientOptions o;
      o.channel.target = replicas_.back()->target();
      clients_.push_back(std::make_unique<client::PolicyClient>(o));
    }
    cache_client_ = cache_->Client();
  }

  std::vector<std::string> Flags() const {
    std::vector<std::string> f =
        PythonPolicyServerFlags(AC_PYTHON_POLICY, cache_->target(), kNs);
    f.push_back(absl::StrCat("--cache_mode=", GetParam()));
    return f;
  }

  client::PolicyClient& Replica(int call) { return *clients_[call % kReplicas]; }

  // Whether scene (episode, step) hits through replica `call`, read-only.
  // Near replicas see a commit a moment after its acknowledgement, so
  // there an expected hit is polled for (every 20 ms, 5 s at most).
  bool Hits(int episode, int step, int call, bool expect_hit) {
    for (int attempt = 0;; ++attempt) {
      v1::PredictOptions ro;
      ro.set_read_only_cache(true);
      auto r = Replica(call).Predict(absl::StrCat("probe-", episode), step,
                                     Obs(episode, step), ro);
      EXPECT_TRUE(r.ok()) << r.status();
      if (!r.ok()) return false;
      const bool hit = r->cache().hit();
      if (hit || !expect_hit || !NearMode() || attempt == 250) return hit;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // Predict for `step`, through replica `call`; records a staged step.
  void Predict(RobotEpisode& e, int episode, int step, int call) {
    v1::PredictRequest req;
    req.set_episode_id(e.id);
    req.set_robot_id(e.robot);
    req.set_step(step);
    *req.mutable_observation() = Obs(episode, step);
    auto r = Replica(call).Predict(req);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->cache().fallback());
    if (r->cache().staged()) e.staged.push_back(step);
  }

  absl::StatusOr<v1::EndEpisodeResponse> End(const RobotEpisode& e,
                                             bool success, int call,
                                             const std::string& request_id) {
    v1::EndEpisodeRequest req;
    req.set_episode_id(e.id);
    req.set_robot_id(e.robot);
    req.set_outcome(success ? v1::EPISODE_OUTCOME_SUCCESS
                            : v1::EPISODE_OUTCOME_FAILURE);
    req.set_request_id(request_id);
    req.mutable_staged_steps()->Assign(e.staged.begin(), e.staged.end());
    return Replica(call).EndEpisode(req);
  }

  cache::EpisodeInfo Episode(const std::string& id) {
    auto info = cache_client_->GetEpisode(kNs, id);
    EXPECT_TRUE(info.ok()) << info.status();
    return info.ok() ? *info : cache::EpisodeInfo{};
  }

  std::string dir_;
  std::unique_ptr<CacheServiceProcess> cache_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
  std::vector<std::unique_ptr<client::PolicyClient>> clients_;
  std::unique_ptr<cache::Cache> cache_client_;
};

TEST_P(ReplicasTest, AnyReplicaServesAnyCallOfAnEpisode) {
  constexpr int kEpisodes = 12, kSteps = 5;
  int staged = 0, committed = 0, discarded = 0, lost = 0, visible_failed = 0;
  int call = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    RobotEpisode ep{absl::StrCat("ep-", e), absl::StrCat("arm-", e % 4), {}};
    ASSERT_TRUE(Replica(call++).StartEpisode(ep.id, ep.robot, "press").ok());
    for (int s = 0; s < kSteps; ++s) Predict(ep, e, s, call++);
    ASSERT_EQ(ep.staged.size(), static_cast<size_t>(kSteps));  // all misses
    const bool success = e % 3 != 2;
    auto end = End(ep, success, call++, "end-" + ep.id);
    ASSERT_TRUE(end.ok()) << end.status();
    if (NearMode()) {
      // Near replicas report their lookups every --near_report_ms: steps
      // answered on another replica may not be counted yet.
      EXPECT_LE(end->steps(), kSteps);
    } else {
      EXPECT_EQ(end->steps(), kSteps);  // counted by the cache, every replica
    }
    EXPECT_EQ(end->hits(), 0);
    const cache::EpisodeInfo info = Episode(ep.id);
    staged += kSteps;
    if (success) {
      EXPECT_EQ(info.state, cache::EpisodeState::kCommitted);
      committed += info.entries;
      lost += kSteps - info.entries;
    } else {
      EXPECT_EQ(info.state, cache::EpisodeState::kAborted);
      discarded += end->cache_entries();
    }
    // Every committed step now hits from any replica; a failed one never.
    for (int s = 0; s < kSteps; ++s) {
      const bool hit = Hits(e, s, call++, success);
      if (success) {
        EXPECT_TRUE(hit) << ep.id << " step " << s;
      } else if (hit) {
        ++visible_failed;
      }
    }
  }
  std::printf("replicas=%d episodes=%d staged=%d committed=%d discarded=%d "
              "lost=%d visible_after_failure=%d\n",
              kReplicas, kEpisodes, staged, committed, discarded, lost,
              visible_failed);
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(visible_failed, 0);
  EXPECT_EQ(cache_client_->GetStats(kNs)->entries, committed);
}

TEST_P(ReplicasTest, ARetriedEndEpisodeThroughAnotherReplicaCommitsOnce) {
  RobotEpisode ep{"ep-retry", "arm-1", {}};
  ASSERT_TRUE(Replica(0).StartEpisode(ep.id, ep.robot, "").ok());
  for (int s = 0; s < 3; ++s) Predict(ep, 1, s, s);
  auto first = End(ep, true, 1, "same-request");
  auto again = End(ep, true, 2, "same-request");
  ASSERT_TRUE(first.ok() && again.ok()) << again.status();
  EXPECT_EQ(first->cache_entries(), 3);
  EXPECT_EQ(again->cache_entries(), 3);
  auto stats = cache_client_->GetStats(kNs);
  EXPECT_EQ(stats->commits, 1);
  EXPECT_EQ(stats->entries, 3);
  // Another robot can neither end nor replay it, through any replica.
  RobotEpisode intruder{"ep-retry", "arm-2", {0, 1, 2}};
  EXPECT_EQ(End(intruder, true, 0, "x").status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(End(intruder, false, 1, "y").status().code(),
            absl::StatusCode::kPermissionDenied);
}

TEST_P(ReplicasTest, AReplicaKilledMidEpisodeLeavesItFinishable) {
  RobotEpisode ep{"ep-kill", "arm-3", {}};
  ASSERT_TRUE(Replica(0).StartEpisode(ep.id, ep.robot, "").ok());
  Predict(ep, 2, 0, 0);
  Predict(ep, 2, 1, 1);
  // Replica 1 answered step 1; whether its stage left before the kill is
  // up to the race, and the outcome must be whole either way.
  ASSERT_TRUE(replicas_[1]->Stop(SIGKILL).ok());
  Predict(ep, 2, 2, 2);
  Predict(ep, 2, 3, 0);
  auto end = End(ep, true, 2, "end-kill");
  const cache::EpisodeInfo info = Episode(ep.id);
  int visible = 0;
  for (int s = 0; s < 4; ++s) visible += Hits(2, s, 0, end.ok());
  if (end.ok()) {
    EXPECT_EQ(info.state, cache::EpisodeState::kCommitted);
    EXPECT_EQ(end->cache_entries(), 4);
    EXPECT_EQ(visible, 4);
  } else {
    // The killed replica's stage never came: nothing applied, the episode
    // still open, and ending it through a live replica works.
    EXPECT_EQ(end.status().code(), absl::StatusCode::kAborted) << end.status();
    EXPECT_EQ(info.state, cache::EpisodeState::kPending);
    EXPECT_EQ(visible, 0);
    ASSERT_TRUE(End(ep, false, 0, "end-kill-abort").ok());
    EXPECT_EQ(Episode(ep.id).state, cache::EpisodeState::kAborted);
  }
  std::printf("killed replica: end %s, %d of 4 steps visible\n",
              end.ok() ? "committed" : "aborted (stage lost)", visible);
}

INSTANTIATE_TEST_SUITE_P(CacheMode, ReplicasTest,
                         ::testing::Values("remote", "near"));

}  // namespace
}  // namespace actioncache::testing
