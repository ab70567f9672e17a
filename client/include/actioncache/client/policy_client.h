// A C++ client of actioncache.v1.PolicyService for robot loops:
//
//   PolicyClientOptions o;
//   o.channel.target = "gpu-host:50051";
//   PolicyClient policy(o);
//   policy.StartEpisode("arm3-ep17", "arm3", "press_button");
//   for (step...) {
//     ASSIGN_OR_RETURN(v1::PredictResponse r, policy.Predict("arm3-ep17", step, obs));
//     ... execute r.actions() ...
//   }
//   policy.EndEpisode("arm3-ep17", "arm3", v1::EPISODE_OUTCOME_SUCCESS);
//
// The client remembers, per episode it started, the robot (sent with each
// Predict) and the steps whose answers said cache.staged (sent with
// EndEpisode, so exactly those commit). A loop that spreads one episode's
// calls over several clients passes the requests itself (the overloads
// taking a v1 request), as the server keeps no episode state either.
//
// Every call has a deadline. StartEpisode, EndEpisode and GetPolicyInfo
// are idempotent and retried on UNAVAILABLE (EndEpisode with one request
// id across attempts); Predict is not retried by default: a late action
// chunk is worth less than a fresh call with a new observation.
//
// Thread-safety: safe to use from many threads.
#ifndef ACTIONCACHE_CLIENT_POLICY_CLIENT_H_
#define ACTIONCACHE_CLIENT_POLICY_CLIENT_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/synchronization/mutex.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/client/channel.h"
#include "actioncache/v1/policy_service.grpc.pb.h"

namespace actioncache::client {

struct PolicyClientOptions {
  ChannelOptions channel;
  absl::Duration predict_timeout = absl::Seconds(2);
  absl::Duration timeout = absl::Seconds(10);
  int max_attempts = 3;  // for the idempotent calls
};

class PolicyClient {
 public:
  explicit PolicyClient(const PolicyClientOptions& options);

  absl::StatusOr<v1::StartEpisodeResponse> StartEpisode(
      const std::string& episode_id, const std::string& robot_id,
      const std::string& task);
  absl::StatusOr<v1::PredictResponse> Predict(
      const std::string& episode_id, int64_t step,
      const v1::Observation& observation,
      const v1::PredictOptions& options = {});
  // `request_id` defaults to a fresh one, reused across retries.
  absl::StatusOr<v1::EndEpisodeResponse> EndEpisode(
      const std::string& episode_id, const std::string& robot_id,
      v1::EpisodeOutcome outcome, std::string request_id = "");
  absl::StatusOr<v1::PolicyInfo> GetPolicyInfo();

  // The requests as given: nothing remembered or filled in.
  absl::StatusOr<v1::PredictResponse> Predict(const v1::PredictRequest& req);
  absl::StatusOr<v1::EndEpisodeResponse> EndEpisode(
      const v1::EndEpisodeRequest& req);

  // A fresh request id for EndEpisode: the episode's id and a random part.
  static std::string NewRequestId(const std::string& episode_id);

 private:
  struct Open {
    std::string robot_id;
    std::vector<int64_t> staged_steps;
  };

  const PolicyClientOptions options_;
  std::unique_ptr<v1::PolicyService::Stub> stub_;
  absl::Mutex mu_;
  absl::flat_hash_map<std::string, Open> open_ ABSL_GUARDED_BY(mu_);
};

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_POLICY_CLIENT_H_
