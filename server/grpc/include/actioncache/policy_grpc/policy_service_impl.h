// actioncache.v1.PolicyService over a PolicyEngine: the RPC edge of the
// policy server. Decodes and checks the wire format, keeps the episode
// table, forwards EndEpisode to the cache (commit on success, abort
// otherwise), and converts absl::Status once (rpc::ToGrpcStatus).
//
// Thread-safety: all methods are safe to call concurrently.
#ifndef ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_
#define ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_

#include <atomic>
#include <memory>

#include "actioncache/cache/cache.h"
#include "actioncache/common/thread_pool.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/policy_grpc/episode_table.h"
#include "actioncache/v1/policy_service.grpc.pb.h"

namespace actioncache::policy_grpc {

struct PolicyServiceOptions {
  // See EpisodeTable.
  bool adopt_unknown_episodes = false;
  absl::Duration episode_idle_ttl = absl::Hours(1);
  // Workers for EndEpisode, which waits on the cache's durable commit.
  int io_threads = 4;
};

class PolicyServiceImpl final : public v1::PolicyService::CallbackService {
 public:
  // `engine` and `cache` (may be null) are not owned.
  PolicyServiceImpl(const PolicyServiceOptions& options,
                    engine::PolicyEngine* engine, cache::Cache* cache,
                    const engine::ModelInfo& model);

  void StartDraining() { draining_.store(true); }
  EpisodeTable& episodes() { return episodes_; }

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
  absl::Status End(const v1::EndEpisodeRequest& req,
                   v1::EndEpisodeResponse* resp);

  const PolicyServiceOptions options_;
  engine::PolicyEngine* const engine_;
  cache::Cache* const cache_;
  const engine::ModelInfo model_;
  RealClock clock_;
  EpisodeTable episodes_;
  std::atomic<bool> draining_{false};
  ThreadPool pool_;
};

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_POLICY_SERVICE_IMPL_H_
