#include "actioncache/policy_grpc/policy_service_impl.h"

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "actioncache/policy_grpc/observation_codec.h"
#include "actioncache/rpc/status.h"
#include "actioncache/rpc/tensor_codec.h"

namespace actioncache::policy_grpc {
namespace {

engine::PredictOptions FromProto(const v1::PredictOptions& p) {
  engine::PredictOptions o;
  o.bypass_cache = p.bypass_cache();
  o.read_only_cache = p.read_only_cache();
  if (p.has_t_hit()) o.t_hit = p.t_hit();
  if (p.has_n_hit()) o.n_hit = p.n_hit();
  if (p.has_noise_seed()) o.noise_seed = p.noise_seed();
  return o;
}

void ToProto(const engine::PredictOutput& out, const engine::ModelInfo& m,
             v1::PredictResponse* resp) {
  rpc::EncodeFloat32(out.actions, {m.action_horizon, m.robot_action_dim()},
                     resp->mutable_actions());
  v1::CacheDecision* c = resp->mutable_cache();
  c->set_hit(out.cache.hit);
  c->set_similarity(out.cache.similarity);
  c->set_entry_id(out.cache.entry_id);
  c->set_nfe(out.cache.nfe);
  c->set_staged(out.cache.staged);
  c->set_fallback(out.cache.fallback);
  c->set_t_hit(out.cache.t_hit);
  c->set_replica_staleness_ms(
      absl::ToInt64Milliseconds(out.cache.replica_staleness));
  v1::Timing* t = resp->mutable_timing();
  t->set_encode_us(out.timing.encode_us);
  t->set_key_projection_us(out.timing.key_projection_us);
  t->set_lookup_us(out.timing.lookup_us);
  t->set_action_head_us(out.timing.action_head_us);
  t->set_queue_us(out.timing.queue_us);
  t->set_total_us(out.timing.total_us);
  t->set_batch_size(out.timing.batch_size);
}

}  // namespace

PolicyServiceImpl::PolicyServiceImpl(const PolicyServiceOptions& options,
                                     engine::PolicyEngine* engine,
                                     bool has_cache,
                                     const engine::ModelInfo& model)
    : auth_(options.auth),
      metrics_(options.metrics),
      engine_(engine),
      has_cache_(has_cache),
      model_(model),
      pool_(std::max(1, options.io_threads)) {}

absl::Status PolicyServiceImpl::CheckServing(
    grpc::CallbackServerContext* ctx) const {
  if (draining_.load()) {
    return absl::UnavailableError("policy server is shutting down");
  }
  if (ctx->deadline() < std::chrono::system_clock::now()) {
    return absl::DeadlineExceededError("deadline passed before the call ran");
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> PolicyServiceImpl::RobotOf(
    grpc::CallbackServerContext* ctx, const std::string& robot_id) const {
  RETURN_IF_ERROR(ValidateOptionalId("robot_id", robot_id));
  if (!auth_) return robot_id;
  ASSIGN_OR_RETURN(rpc::Caller caller, auth_->Authorize(*ctx, {rpc::Role::kRobot}));
  if (!caller.authenticated() || *caller.role != rpc::Role::kRobot) {
    return robot_id;  // auth off, or an admin acting for any robot
  }
  if (!robot_id.empty() && robot_id != caller.identity) {
    return absl::PermissionDeniedError(absl::StrCat(
        "robot '", caller.identity, "' may not act as robot '", robot_id, "'"));
  }
  return caller.identity;
}

absl::Status PolicyServiceImpl::Start(const v1::StartEpisodeRequest& req,
                                      const std::string& robot,
                                      v1::StartEpisodeResponse* resp) {
  RETURN_IF_ERROR(ValidateId("episode_id", req.episode_id()));
  if (req.task().size() > kMaxIdLength) {
    return absl::InvalidArgumentError("task is longer than 128 characters");
  }
  ASSIGN_OR_RETURN(
      engine::EpisodeStartResult r,
      engine_->StartEpisode(req.episode_id(), robot, req.task()));
  resp->set_model_name(model_.model_name);
  resp->set_key_space_fingerprint(engine_->fingerprint());
  resp->set_cache_unavailable(r.cache_unavailable);
  return absl::OkStatus();
}

grpc::ServerUnaryReactor* PolicyServiceImpl::StartEpisode(
    grpc::CallbackServerContext* ctx, const v1::StartEpisodeRequest* req,
    v1::StartEpisodeResponse* resp) {
  // Registering with the cache service is an RPC: off gRPC's threads.
  absl::StatusOr<std::string> robot = RobotOf(ctx, req->robot_id());
  return Offload(ctx, [this, req, resp, robot = std::move(robot)] {
    return robot.ok() ? Start(*req, *robot, resp) : robot.status();
  });
}

grpc::ServerUnaryReactor* PolicyServiceImpl::Predict(
    grpc::CallbackServerContext* ctx, const v1::PredictRequest* req,
    v1::PredictResponse* resp) {
  auto* reactor = ctx->DefaultReactor();
  absl::Status s = CheckServing(ctx);
  absl::StatusOr<std::string> robot =
      s.ok() ? RobotOf(ctx, req->robot_id()) : s;
  if (!robot.ok()) s = robot.status();
  if (s.ok()) s = ValidateId("episode_id", req->episode_id());
  absl::StatusOr<engine::Observation> obs =
      s.ok() ? DecodeObservation(req->observation()) : s;
  if (!obs.ok()) {
    reactor->Finish(rpc::ToGrpcStatus(obs.status()));
    return reactor;
  }
  engine::PredictInput in;
  in.episode_id = req->episode_id();
  in.robot_id = *robot;
  in.step = req->step();
  in.observation = std::move(*obs);
  in.options = FromProto(req->options());
  in.deadline = absl::FromChrono(ctx->deadline());
  const bool looked_up = has_cache_ && !in.options.bypass_cache;
  engine_->Predict(std::move(in), [this, reactor, resp, looked_up](
                                      absl::StatusOr<engine::PredictOutput> r) {
    if (r.ok()) ToProto(*r, model_, resp);
    if (r.ok() && metrics_) metrics_->Record(*r, looked_up);
    reactor->Finish(rpc::ToGrpcStatus(r.status()));
  });
  return reactor;
}

absl::Status PolicyServiceImpl::End(const v1::EndEpisodeRequest& req,
                                    const std::string& robot,
                                    v1::EndEpisodeResponse* resp) {
  RETURN_IF_ERROR(ValidateId("episode_id", req.episode_id()));
  RETURN_IF_ERROR(ValidateOptionalId("request_id", req.request_id()));
  const v1::EpisodeOutcome outcome = req.outcome();
  if (outcome == v1::EPISODE_OUTCOME_UNSPECIFIED || outcome < 0 ||
      outcome > v1::EPISODE_OUTCOME_ABORTED) {
    return absl::InvalidArgumentError("outcome must be set");
  }
  if (req.staged_steps_size() > kMaxStagedSteps) {
    return absl::InvalidArgumentError(
        absl::StrCat("at most ", kMaxStagedSteps, " staged_steps"));
  }
  engine::EpisodeEnd end;
  end.episode_id = req.episode_id();
  end.robot_id = robot;
  end.request_id = req.request_id();
  end.success = outcome == v1::EPISODE_OUTCOME_SUCCESS;
  end.staged_steps.assign(req.staged_steps().begin(), req.staged_steps().end());
  ASSIGN_OR_RETURN(engine::EpisodeEndResult r, engine_->EndEpisode(end));
  resp->set_cache_entries(r.cache_entries);
  resp->set_steps(r.counts.steps);
  resp->set_hits(r.counts.hits);
  resp->set_cache_unavailable(r.cache_unavailable);
  return absl::OkStatus();
}

grpc::ServerUnaryReactor* PolicyServiceImpl::EndEpisode(
    grpc::CallbackServerContext* ctx, const v1::EndEpisodeRequest* req,
    v1::EndEpisodeResponse* resp) {
  // Waits on the cache's durable commit: off gRPC's threads.
  absl::StatusOr<std::string> robot = RobotOf(ctx, req->robot_id());
  return Offload(ctx, [this, req, resp, robot = std::move(robot)] {
    return robot.ok() ? End(*req, *robot, resp) : robot.status();
  });
}

grpc::ServerUnaryReactor* PolicyServiceImpl::Offload(
    grpc::CallbackServerContext* ctx, std::function<absl::Status()> fn) {
  auto* reactor = ctx->DefaultReactor();
  if (absl::Status s = CheckServing(ctx); !s.ok()) {
    reactor->Finish(rpc::ToGrpcStatus(s));
    return reactor;
  }
  pool_.Schedule([reactor, fn = std::move(fn)] {
    reactor->Finish(rpc::ToGrpcStatus(fn()));
  });
  return reactor;
}

grpc::ServerUnaryReactor* PolicyServiceImpl::GetPolicyInfo(
    grpc::CallbackServerContext* ctx, const v1::GetPolicyInfoRequest*,
    v1::PolicyInfo* resp) {
  if (absl::StatusOr<std::string> allowed = RobotOf(ctx, ""); !allowed.ok()) {
    auto* reactor = ctx->DefaultReactor();
    reactor->Finish(rpc::ToGrpcStatus(allowed.status()));
    return reactor;
  }
  const engine::EngineOptions& o = engine_->options();
  resp->set_model_name(model_.model_name);
  resp->set_action_horizon(model_.action_horizon);
  resp->set_action_dim(model_.robot_action_dim());
  resp->set_model_action_dim(model_.action_dim);
  resp->set_prompt_length(model_.prompt_length);
  resp->set_state_in_key(model_.key_ignores.empty());
  for (const std::string& name : model_.key_ignores) {
    resp->add_key_ignores(name);
  }
  resp->set_num_steps(engine_->num_steps());
  resp->set_time_convention(
      std::string(engine::TimeConventionName(model_.time_convention)));
  for (const engine::TensorSpec& spec : model_.observation_spec) {
    v1::TensorSpec* out = resp->add_observation_spec();
    out->set_name(spec.name);
    out->set_dtype(ToProto(spec.dtype));
    out->mutable_shape()->Assign(spec.shape.begin(), spec.shape.end());
    out->set_is_image(spec.is_image());
  }
  resp->set_cache_namespace(has_cache_ ? o.cache_namespace : "");
  resp->set_key_space_fingerprint(engine_->fingerprint());
  resp->set_key_source_dim(model_.key_source_dim);
  resp->set_key_dim(o.key_dim);
  resp->set_projection_density(o.density);
  resp->set_default_t_hit(o.default_t_hit);
  resp->set_default_n_hit(o.default_n_hit);
  resp->mutable_n_hit_levels()->Assign(o.n_hit_levels.begin(),
                                       o.n_hit_levels.end());
  resp->set_device(model_.device);
  resp->set_max_batch_size(o.max_batch);
  auto* reactor = ctx->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

}  // namespace actioncache::policy_grpc
