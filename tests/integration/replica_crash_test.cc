// Crash test of the multi-replica deployment: robots run episodes through
// two policy_server replicas sharing one cache_service, each call to
// either replica, while one replica is killed with SIGKILL and restarted,
// several times. A robot whose call fails sends it to the other replica,
// as a load balancer would. Afterwards, for every episode:
//   lost       acknowledged commits missing a staged entry   must be 0
//   partial    committed episodes with other entries than
//              the steps the robot was told were staged      must be 0
//   stuck      episodes neither committed, aborted nor
//              expired once the pending TTL has passed       must be 0
// An EndEpisode answered ABORTED (a killed replica never sent a stage it
// had promised) applied nothing; the robot then aborts the episode or
// leaves it to expire.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/client/policy_client.h"
#include "actioncache/common/splitmix64.h"
#include "cache_service_process.h"
#include "python_test_policy.h"

namespace actioncache::testing {
namespace {

constexpr char kNs[] = "replica-crash";
// Robots run episodes until the kills are over (at least kMinEpisodes,
// at most kMaxEpisodes each, so the test ends by itself).
constexpr int kRobots = 4, kMinEpisodes = 5, kMaxEpisodes = 300, kSteps = 4,
              kKills = 3;

v1::Observation Obs(const std::string& episode, int step) {
  SplitMix64 rng(std::hash<std::string>()(episode) * 31 + step);
  std::string pixels(192, '\0');
  for (char& p : pixels) p = static_cast<char>(rng.Next() >> 56);
  return PythonPolicyObservation({0.1f * step, 0.5f, -0.5f, 0.25f}, pixels);
}

// What one robot knows of one episode.
struct Log {
  std::string id, robot;
  std::vector<int64_t> staged;
  enum { kOpen, kCommitted, kAborted, kLeftToExpire } fate = kOpen;
  int64_t committed = 0;
  bool refused = false;  // EndEpisode(SUCCESS) answered ABORTED
};

class ReplicaCrashTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("replica_crash_");
    cache_ = std::make_unique<CacheServiceProcess>(
        dir_, std::vector<std::string>{"--stage_wait_ms=500", "--pending_ttl_s=2"});
    ASSERT_TRUE(cache_->Start().ok()) << cache_->log_path();
    for (int i = 0; i < 2; ++i) {
      ports_[i] = PickFreePort();
      replicas_[i] = std::make_unique<ServerProcess>(
          AC_POLICY_SERVER_BIN, "actioncache.v1.PolicyService", dir_,
          absl::StrCat("policy_server_", i),
          PythonPolicyServerFlags(AC_PYTHON_POLICY, cache_->target(), kNs));
      ASSERT_TRUE(replicas_[i]->Start(ports_[i]).ok());
      client::PolicyClientOptions o;
      o.channel.target = replicas_[i]->target();
      o.max_attempts = 1;
      o.predict_timeout = absl::Seconds(5);
      clients_[i] = std::make_unique<client::PolicyClient>(o);
    }
  }

  // Sends `call` to replica `first`, then to the other one if it failed.
  template <typename Call>
  auto Failover(int first, Call call) {
    auto r = call(*clients_[first % 2]);
    if (r.ok() || absl::IsAborted(r.status()) ||
        absl::IsPermissionDenied(r.status())) {
      return r;
    }
    ++failovers_;
    return call(*clients_[(first + 1) % 2]);
  }

  void RunRobot(int robot, const std::atomic<bool>& kills_done,
                std::vector<Log>& logs) {
    SplitMix64 rng(robot + 1);
    int call = robot;
    for (int e = 0; e < kMaxEpisodes && !(kills_done.load() && e >= kMinEpisodes);
         ++e) {
      Log log;
      log.id = absl::StrCat("r", robot, "-e", e);
      log.robot = absl::StrCat("arm-", robot);
      auto started = Failover(call++, [&](client::PolicyClient& c) {
        return c.StartEpisode(log.id, log.robot, "press");
      });
      if (!started.ok()) continue;
      for (int s = 0; s < kSteps; ++s) {
        v1::PredictRequest req;
        req.set_episode_id(log.id);
        req.set_robot_id(log.robot);
        req.set_step(s);
        *req.mutable_observation() = Obs(log.id, s);
        auto r = Failover(call++, [&](client::PolicyClient& c) {
          return c.Predict(req);
        });
        if (r.ok() && r->cache().staged()) log.staged.push_back(s);
      }
      End(log, rng.Uniform(3) != 0, call++);
      logs.push_back(std::move(log));
    }
  }

  void End(Log& log, bool success, int call) {
    v1::EndEpisodeRequest req;
    req.set_episode_id(log.id);
    req.set_robot_id(log.robot);
    req.set_request_id("end-" + log.id);
    req.set_outcome(success ? v1::EPISODE_OUTCOME_SUCCESS
                            : v1::EPISODE_OUTCOME_FAILURE);
    req.mutable_staged_steps()->Assign(log.staged.begin(), log.staged.end());
    auto r = Failover(call, [&](client::PolicyClient& c) {
      return c.EndEpisode(req);
    });
    if (r.ok() && !r->cache_unavailable()) {
      log.fate = success ? Log::kCommitted : Log::kAborted;
      log.committed = success ? r->cache_entries() : 0;
      return;
    }
    if (!absl::IsAborted(r.status())) return;  // fate unknown: stays kOpen
    log.refused = true;
    // A promised stage never arrived: abort every other such episode, and
    // leave the rest to expire.
    if (call % 2 == 0) {
      req.set_outcome(v1::EPISODE_OUTCOME_FAILURE);
      req.set_request_id("abort-" + log.id);
      auto a = Failover(call + 1, [&](client::PolicyClient& c) {
        return c.EndEpisode(req);
      });
      log.fate = a.ok() ? Log::kAborted : Log::kOpen;
    } else {
      log.fate = Log::kLeftToExpire;
    }
  }

  std::string dir_;
  std::unique_ptr<CacheServiceProcess> cache_;
  int ports_[2] = {0, 0};
  std::unique_ptr<ServerProcess> replicas_[2];
  std::unique_ptr<client::PolicyClient> clients_[2];
  std::atomic<int> failovers_{0};
};

TEST_F(ReplicaCrashTest, KilledReplicasLoseNoAcknowledgedCommit) {
  std::vector<std::vector<Log>> logs(kRobots);
  std::atomic<bool> kills_done{false};
  std::atomic<int> kills{0};
  std::thread killer([&] {
    for (int k = 0; k < kKills; ++k) {
      absl::SleepFor(absl::Milliseconds(300));
      ASSERT_TRUE(replicas_[1]->Stop(SIGKILL).ok());
      ++kills;
      absl::SleepFor(absl::Milliseconds(200));
      ASSERT_TRUE(replicas_[1]->Start(ports_[1]).ok());
    }
    kills_done.store(true);
  });
  std::vector<std::thread> robots;
  for (int r = 0; r < kRobots; ++r) {
    robots.emplace_back([&, r] { RunRobot(r, kills_done, logs[r]); });
  }
  killer.join();
  for (auto& t : robots) t.join();

  absl::SleepFor(absl::Seconds(4));  // past the 2 s pending TTL
  std::unique_ptr<cache::Cache> cache = cache_->Client();
  int episodes = 0, told = 0, committed = 0, lost = 0, partial = 0,
      aborted_unapplied = 0, expired = 0, stuck = 0, unknown = 0, refused = 0;
  int64_t visible = 0;
  for (const std::vector<Log>& robot : logs) {
    for (const Log& log : robot) {
      ++episodes;
      auto info = cache->GetEpisode(kNs, log.id);
      ASSERT_TRUE(info.ok()) << log.id << ": " << info.status();
      const bool is_committed = info->state == cache::EpisodeState::kCommitted;
      if (is_committed) {
        visible += info->entries;
        // Exactly the steps named at the end, or none at all.
        if (info->entries != static_cast<int64_t>(log.staged.size())) ++partial;
      }
      if (log.fate == Log::kCommitted) {
        told += static_cast<int>(log.staged.size());
        committed += static_cast<int>(log.committed);
        if (!is_committed || log.committed != info->entries) {
          lost += static_cast<int>(log.staged.size());
        }
      }
      if (log.fate == Log::kAborted && !is_committed) ++aborted_unapplied;
      if (info->state == cache::EpisodeState::kExpired) ++expired;
      if (info->state == cache::EpisodeState::kPending) ++stuck;
      if (log.fate == Log::kOpen) ++unknown;
      refused += log.refused;
    }
  }
  std::printf("robots=%d replicas=2 kills=%d failovers=%d episodes=%d "
              "acknowledged entries=%d committed=%d lost=%d partial=%d "
              "refused=%d aborted=%d expired=%d unknown_fate=%d stuck=%d\n",
              kRobots, kills.load(), failovers_.load(), episodes, told,
              committed, lost, partial, refused, aborted_unapplied, expired,
              unknown, stuck);
  EXPECT_GT(kills.load(), 0);
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(partial, 0);
  EXPECT_EQ(stuck, 0);
  EXPECT_EQ(cache->GetStats(kNs)->entries, visible);
  EXPECT_GT(committed, 0);
}

}  // namespace
}  // namespace actioncache::testing
