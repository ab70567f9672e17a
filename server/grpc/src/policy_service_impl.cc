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
  rpc::EncodeFloat32(out.actions, {m.action_horizon, m.action_dim},
                     resp->mutable_actions());
  v1::CacheDecision* c = resp->mutable_cache();
  c->set_hit(out.cache.hit);
  c->set_similarity(out.cache.similarity);
  c->set_entry_id(out.cache.entry_id);
  c->set_nfe(out.cache.nfe);
  c->set_staged(out.cache.staged);
  c->set_fallback(out.cache.fallback);
  c->set_t_hit(out.cache.t_hit);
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
                                     cache::Cache* cache,
                                     const engine::ModelInfo& model)
    : options_(options),
      engine_(engine),
      cache_(cache),
      model_(model),
      episodes_(&clock_, options.episode_idle_ttl,
                options.adopt_unknown_episodes),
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

grpc::ServerUnaryReactor* PolicyServiceImpl::StartEpisode(
    grpc::CallbackServerContext* ctx, const v1::StartEpisodeRequest* req,
    v1::StartEpisodeResponse* resp) {
  auto* reactor = ctx->DefaultReactor();
  absl::Status s = CheckServing(ctx);
  if (s.ok()) s = ValidateId("episode_id", req->episode_id());
  if (s.ok()) s = ValidateOptionalId("robot_id", req->robot_id());
  if (s.ok() && req->task().size() > kMaxIdLength) {
    s = absl::InvalidArgumentError("task is longer than 128 characters");
  }
  if (s.ok()) s = episodes_.Start(req->episode_id(), req->robot_id(), req->task());
  if (s.ok()) {
    resp->set_model_name(model_.model_name);
    resp->set_key_space_fingerprint(engine_->fingerprint());
  }
  reactor->Finish(rpc::ToGrpcStatus(s));
  return reactor;
}

grpc::ServerUnaryReactor* PolicyServiceImpl::Predict(
    grpc::CallbackServerContext* ctx, const v1::PredictRequest* req,
    v1::PredictResponse* resp) {
  auto* reactor = ctx->DefaultReactor();
  absl::Status s = CheckServing(ctx);
  if (s.ok()) s = ValidateId("episode_id", req->episode_id());
  if (s.ok()) s = episodes_.Touch(req->episode_id());
  absl::StatusOr<engine::Observation> obs =
      s.ok() ? DecodeObservation(req->observation()) : s;
  if (!obs.ok()) {
    reactor->Finish(rpc::ToGrpcStatus(obs.status()));
    return reactor;
  }
  engine::PredictInput in;
  in.episode_id = req->episode_id();
  in.step = req->step();
  in.observation = std::move(*obs);
  in.options = FromProto(req->options());
  in.deadline = absl::FromChrono(ctx->deadline());
  engine_->Predict(std::move(in), [this, reactor, resp, episode =
                                       req->episode_id()](
                                      absl::StatusOr<engine::PredictOutput> r) {
    if (r.ok()) {
      ToProto(*r, model_, resp);
      episodes_.RecordStep(episode, r->cache.hit);
    }
    reactor->Finish(rpc::ToGrpcStatus(r.status()));
  });
  return reactor;
}

absl::Status PolicyServiceImpl::End(const v1::EndEpisodeRequest& req,
                                    v1::EndEpisodeResponse* resp) {
  RETURN_IF_ERROR(ValidateId("episode_id", req.episode_id()));
  RETURN_IF_ERROR(ValidateOptionalId("request_id", req.request_id()));
  const v1::EpisodeOutcome outcome = req.outcome();
  if (outcome == v1::EPISODE_OUTCOME_UNSPECIFIED || outcome < 0 ||
      outcome > v1::EPISODE_OUTCOME_ABORTED) {
    return absl::InvalidArgumentError("outcome must be set");
  }
  absl::StatusOr<EpisodeRecord> record =
      episodes_.End(req.episode_id(), req.robot_id());
  if (record.ok()) engine_->EpisodeEnded(req.episode_id());
  const bool known = record.ok();
  if (!known && record.status().code() != absl::StatusCode::kNotFound) {
    return record.status();
  }
  if (known) {
    resp->set_steps(record->steps);
    resp->set_hits(record->hits);
  }
  if (!cache_) return known ? absl::OkStatus() : record.status();
  // Entries this episode staged must reach the cache before its outcome.
  engine_->FlushStaging();
  const std::string& ns = engine_->options().cache_namespace;
  absl::Status s;
  if (outcome == v1::EPISODE_OUTCOME_SUCCESS) {
    absl::StatusOr<cache::CommitResult> c =
        cache_->Commit(ns, req.episode_id(), req.request_id());
    if (c.ok()) resp->set_cache_entries(c->entry_ids.size());
    s = c.status();
  } else {
    absl::StatusOr<cache::AbortResult> a =
        cache_->Abort(ns, req.episode_id(), req.request_id());
    if (a.ok()) resp->set_cache_entries(a->discarded);
    s = a.status();
  }
  // Nothing staged (every step hit, or bypassed): nothing to commit.
  if (s.code() == absl::StatusCode::kNotFound) {
    return known ? absl::OkStatus() : record.status();
  }
  if (s.code() == absl::StatusCode::kUnavailable ||
      s.code() == absl::StatusCode::kDeadlineExceeded) {
    resp->set_cache_unavailable(true);
    return absl::OkStatus();
  }
  return s;
}

grpc::ServerUnaryReactor* PolicyServiceImpl::EndEpisode(
    grpc::CallbackServerContext* ctx, const v1::EndEpisodeRequest* req,
    v1::EndEpisodeResponse* resp) {
  auto* reactor = ctx->DefaultReactor();
  if (absl::Status s = CheckServing(ctx); !s.ok()) {
    reactor->Finish(rpc::ToGrpcStatus(s));
    return reactor;
  }
  pool_.Schedule([this, reactor, req, resp] {
    reactor->Finish(rpc::ToGrpcStatus(End(*req, resp)));
  });
  return reactor;
}

grpc::ServerUnaryReactor* PolicyServiceImpl::GetPolicyInfo(
    grpc::CallbackServerContext* ctx, const v1::GetPolicyInfoRequest*,
    v1::PolicyInfo* resp) {
  const engine::EngineOptions& o = engine_->options();
  resp->set_model_name(model_.model_name);
  resp->set_action_horizon(model_.action_horizon);
  resp->set_action_dim(model_.action_dim);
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
  resp->set_cache_namespace(cache_ ? o.cache_namespace : "");
  resp->set_key_space_fingerprint(engine_->fingerprint());
  resp->set_key_source_dim(model_.key_source_dim);
  resp->set_key_dim(o.key_dim);
  resp->set_projection_density(o.density);
  resp->set_default_t_hit(o.default_t_hit);
  resp->set_default_n_hit(o.default_n_hit);
  resp->set_device(model_.device);
  resp->set_max_batch_size(o.max_batch);
  auto* reactor = ctx->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

}  // namespace actioncache::policy_grpc
