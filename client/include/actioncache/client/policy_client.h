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

 private:
  const PolicyClientOptions options_;
  std::unique_ptr<v1::PolicyService::Stub> stub_;
};

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_POLICY_CLIENT_H_
