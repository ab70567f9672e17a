#include "actioncache/client/policy_client.h"


#include "absl/strings/str_cat.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/rpc/status.h"
#include "retry.h"

namespace actioncache::client {
namespace {

RetryPolicy Policy(int attempts, absl::Duration timeout) {
  RetryPolicy p;
  p.attempts = attempts;
  p.timeout = timeout;
  return p;
}

}  // namespace

PolicyClient::PolicyClient(const PolicyClientOptions& options)
    : options_(options),
      stub_(v1::PolicyService::NewStub(MakeChannel(options.channel))) {}

absl::StatusOr<v1::StartEpisodeResponse> PolicyClient::StartEpisode(
    const std::string& episode_id, const std::string& robot_id,
    const std::string& task) {
  v1::StartEpisodeRequest req;
  req.set_episode_id(episode_id);
  req.set_robot_id(robot_id);
  req.set_task(task);
  v1::StartEpisodeResponse resp;
  absl::Status s = CallWithRetries(
      Policy(options_.max_attempts, options_.timeout), [&](grpc::ClientContext* c) {
        return stub_->StartEpisode(c, req, &resp);
      });
  if (!s.ok()) return s;
  absl::MutexLock lock(&mu_);
  open_[episode_id].robot_id = robot_id;
  return resp;
}

absl::StatusOr<v1::PredictResponse> PolicyClient::Predict(
    const std::string& episode_id, int64_t step,
    const v1::Observation& observation, const v1::PredictOptions& options) {
  v1::PredictRequest req;
  req.set_episode_id(episode_id);
  req.set_step(step);
  *req.mutable_observation() = observation;
  *req.mutable_options() = options;
  {
    absl::MutexLock lock(&mu_);
    if (auto it = open_.find(episode_id); it != open_.end()) {
      req.set_robot_id(it->second.robot_id);
    }
  }
  absl::StatusOr<v1::PredictResponse> resp = Predict(req);
  if (resp.ok() && resp->cache().staged()) {
    absl::MutexLock lock(&mu_);
    open_[episode_id].staged_steps.push_back(step);
  }
  return resp;
}

absl::StatusOr<v1::PredictResponse> PolicyClient::Predict(
    const v1::PredictRequest& req) {
  v1::PredictResponse resp;
  absl::Status s = CallWithRetries(Policy(1, options_.predict_timeout),
                                   [&](grpc::ClientContext* c) {
                                     return stub_->Predict(c, req, &resp);
                                   });
  if (!s.ok()) return s;
  return resp;
}

std::string PolicyClient::NewRequestId(const std::string& episode_id) {
  std::string id = absl::StrCat(
      episode_id, "-end-", SplitMix64::Mix(absl::ToUnixNanos(absl::Now())));
  id.resize(std::min<size_t>(id.size(), 128));
  return id;
}

absl::StatusOr<v1::EndEpisodeResponse> PolicyClient::EndEpisode(
    const std::string& episode_id, const std::string& robot_id,
    v1::EpisodeOutcome outcome, std::string request_id) {
  v1::EndEpisodeRequest req;
  req.set_episode_id(episode_id);
  req.set_robot_id(robot_id);
  req.set_outcome(outcome);
  req.set_request_id(request_id.empty() ? NewRequestId(episode_id)
                                        : request_id);
  {
    absl::MutexLock lock(&mu_);
    if (auto it = open_.find(episode_id); it != open_.end()) {
      req.mutable_staged_steps()->Assign(it->second.staged_steps.begin(),
                                         it->second.staged_steps.end());
    }
  }
  absl::StatusOr<v1::EndEpisodeResponse> resp = EndEpisode(req);
  // Kept after a failure, so that a retry names the same steps.
  if (resp.ok()) {
    absl::MutexLock lock(&mu_);
    open_.erase(episode_id);
  }
  return resp;
}

absl::StatusOr<v1::EndEpisodeResponse> PolicyClient::EndEpisode(
    const v1::EndEpisodeRequest& req) {
  v1::EndEpisodeResponse resp;
  absl::Status s = CallWithRetries(
      Policy(options_.max_attempts, options_.timeout), [&](grpc::ClientContext* c) {
        return stub_->EndEpisode(c, req, &resp);
      });
  if (!s.ok()) return s;
  return resp;
}

absl::StatusOr<v1::PolicyInfo> PolicyClient::GetPolicyInfo() {
  v1::PolicyInfo resp;
  absl::Status s = CallWithRetries(
      Policy(options_.max_attempts, options_.timeout), [&](grpc::ClientContext* c) {
        return stub_->GetPolicyInfo(c, v1::GetPolicyInfoRequest(), &resp);
      });
  if (!s.ok()) return s;
  return resp;
}

}  // namespace actioncache::client
