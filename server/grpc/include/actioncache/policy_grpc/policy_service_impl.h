// actioncache.v1.PolicyService over a PolicyEngine: the RPC edge of the
// policy server. Decodes and checks the wire format, hands every call to
// the engine (which talks to the cache: episodes live there, so any
// replica serves any call), and converts absl::Status once
// (rpc::ToGrpcStatus). It keeps no per-episode state.
//
// Thread-safety: all methods are safe to call concurrently.
#ifndef ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_
#define ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_

#include <atomic>
#include <functional>
#include <memory>

#include "actioncache/common/thread_pool.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/policy_grpc/predict_metrics.h"
#include "actioncache/rpc/auth.h"
#include "actioncache/v1/policy_service.grpc.pb.h"

namespace actioncache::policy_grpc {

struct PolicyServiceOptions {
  // Workers for StartEpisode and EndEpisode, which wait on the cache
  // service (EndEpisode on its durable commit and on stages in flight).
  int io_threads = 8;
  // Who may call (rpc/auth.h): robots (and admins). A robot's identity is
  // its robot id: a request naming another robot is PERMISSION_DENIED,
  // one naming none acts for the caller. Not owned; null: auth off.
  const rpc::Authenticator* auth = nullptr;
  // Predict metrics (predict_metrics.h); not owned, null: none.
  PredictMetrics* metrics = nullptr;
};

// Most staged_steps one EndEpisode may name.
inline constexpr int kMaxStagedSteps = 1 << 16;

class PolicyServiceImpl final : public v1::PolicyService::CallbackService {
 public:
  // `engine` is not owned; `has_cache` says whether it runs with a cache.
  PolicyServiceImpl(const PolicyServiceOptions& options,
                    engine::PolicyEngine* engine, bool has_cache,
                    const engine::ModelInfo& model);

  void StartDraining() { draining_.store(true); }

  grpc::ServerUnaryReactor* StartEpisode(
      grpc::CallbackServerContext* ctx, const v1::StartEpisodeRequest* req,
      v1::StartEpisodeResponse* resp) override;
  grpc::ServerUnaryReactor* Predict(grpc::CallbackServerContext* ctx,
                                    const v1::PredictRequest* req,
                                    v1::PredictResponse* resp) override;
  grpc::ServerUnaryReactor* EndEpisode(grpc::CallbackServerContext* ctx,
                                       const v1::EndEpisodeRequest* req,
                                       v1::EndEpisodeResponse* resp) override;
  grpc::ServerUnaryReactor* GetPolicyInfo(
      grpc::CallbackServerContext* ctx, const v1::GetPolicyInfoRequest* req,
      v1::PolicyInfo* resp) override;

 private:
  absl::Status CheckServing(grpc::CallbackServerContext* ctx) const;
  // The robot a call acts for: the authenticated robot's identity (the
  // request may only repeat it), or the request's robot_id.
  absl::StatusOr<std::string> RobotOf(grpc::CallbackServerContext* ctx,
                                      const std::string& robot_id) const;
  // Runs `fn` on pool_ and finishes the call with its status.
  grpc::ServerUnaryReactor* Offload(grpc::CallbackServerContext* ctx,
                                    std::function<absl::Status()> fn);
  absl::Status Start(const v1::StartEpisodeRequest& req,
                     const std::string& robot, v1::StartEpisodeResponse* resp);
  absl::Status End(const v1::EndEpisodeRequest& req, const std::string& robot,
                   v1::EndEpisodeResponse* resp);

  const rpc::Authenticator* const auth_;
  PredictMetrics* const metrics_;
  engine::PolicyEngine* const engine_;
  const bool has_cache_;
  const engine::ModelInfo model_;
  std::atomic<bool> draining_{false};
  ThreadPool pool_;
};

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_
