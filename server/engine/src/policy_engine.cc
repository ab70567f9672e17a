#include "actioncache/engine/policy_engine.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/notification.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/thread_pool.h"
#include "actioncache/engine/fingerprint.h"
#include "batch_queue.h"
#include "cache_binding.h"
#include "episode_calls.h"

namespace actioncache::engine {
namespace {

int64_t Micros(absl::Duration d) { return absl::ToInt64Microseconds(d); }

struct Pending {
  PredictInput in;
  PolicyEngine::Callback done;
  absl::Time received;
  int n_hit = 0;
  int level = -1;  // cache level serving n_hit; -1 when bypassing
};

// What the cache phase decided for one row of a batch.
struct RowPlan {
  absl::Status error;      // the row fails with this (set: no sampling)
  bool use_cache = false;  // looked up (successfully)
  cache::LookupResult lookup;
  std::vector<float> key;
};

// A row whose key the cache would refuse leaves the lookup alone, so it
// cannot fail its batch's: a non-finite key (an input far outside the
// model's range overflowed the embedding or the projection) fails the row;
// an all-zero key is a miss served without the cache.
void CheckRowKey(RowPlan& plan) {
  const auto& k = plan.key;
  if (!std::all_of(k.begin(), k.end(), [](float x) { return std::isfinite(x); })) {
    plan.use_cache = false;
    plan.error = absl::InvalidArgumentError(
        "the observation's cache key is not finite: an input is far outside "
        "the model's range");
  } else if (std::all_of(k.begin(), k.end(), [](float x) { return x == 0; })) {
    plan.use_cache = false;
  }
}

// Also notes when the last velocity call ended: a row's action-head time
// runs to the call that finished it, not to when earlier rows of the same
// iteration had been answered.
class SamplerAdapter final : public VelocityFn {
 public:
  SamplerAdapter(ModelBackend& m, const EncodedBatch& e)
      : m_(m), e_(e), last_end_(absl::Now()) {}
  absl::Status Velocity(absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override {
    absl::Status s = m_.Velocity(e_, rows, x, tau, v);
    last_end_ = absl::Now();
    return s;
  }
  absl::Time last_end() const { return last_end_; }

 private:
  ModelBackend& m_;
  const EncodedBatch& e_;
  absl::Time last_end_;
};

// Thread-safety: Predict from any thread; batches run on worker_ only
// (a batch's lookup on looker_, while worker_ waits for it);
// staging on stager_; counters guarded by stats_mu_.
class PolicyEngineImpl final : public PolicyEngine {
 public:
  PolicyEngineImpl(const EngineOptions& o, ModelBackend* model,
                   cache::Cache* cache, std::unique_ptr<KeyProjection> proj,
                   std::string fingerprint)
      : options_(o),
        model_(*model),
        num_steps_(o.num_steps > 0 ? o.num_steps : model->info().num_steps),
        projection_(std::move(proj)),
        fingerprint_(std::move(fingerprint)),
        queue_(std::max(1, o.max_batch), o.max_queue_delay,
               std::max(1, o.max_queue)) {
    if (cache) {
      ModelInfo info = model_.info();
      info.num_steps = num_steps_;
      binding_ = std::make_unique<CacheBinding>(o, info, fingerprint_, cache);
      if (o.prefetch_head) looker_ = std::make_unique<ThreadPool>(1);
    }
    stager_ = std::make_unique<ThreadPool>(1);
    absl::Notification warm;
    worker_ = std::thread([this, &warm] {
      // A model failing here fails its Predicts too, with their Status.
      model_.WarmUpThread().IgnoreError();
      warm.Notify();
      Work();
    });
    warm.WaitForNotification();
  }

  ~PolicyEngineImpl() override {
    for (Pending& p : queue_.Close()) {
      p.done(absl::UnavailableError("policy engine is shutting down"));
    }
    worker_.join();
    FlushStaging();
    stager_.reset();
  }

  void Predict(PredictInput input, Callback done) override {
    Pending p{std::move(input), std::move(done), absl::Now()};
    if (absl::Status s = Admit(p); !s.ok()) return p.done(s);
    NoteActive(p.in.episode_id, p.received);
    if (!queue_.Push(p)) {
      return p.done(absl::ResourceExhaustedError(
          "policy server queue is full; retry later"));
    }
  }

  absl::StatusOr<EpisodeStartResult> StartEpisode(
      const std::string& episode_id, const std::string& robot_id,
      const std::string& task) override {
    if (!binding_) return EpisodeStartResult{};
    return OpenEpisodeInCache(*binding_, episode_id, robot_id, task);
  }

  absl::StatusOr<EpisodeEndResult> EndEpisode(const EpisodeEnd& end) override {
    {
      absl::MutexLock lock(&active_mu_);
      last_seen_.erase(end.episode_id);
      queue_.SetExpected(last_seen_.size());
    }
    if (!binding_) return EpisodeEndResult{};
    // This server's stages reach the cache first; the cache waits for
    // other servers' itself.
    FlushStaging();
    return EndEpisodeInCache(*binding_, end, options_.stage_wait);
  }

  const std::string& fingerprint() const override { return fingerprint_; }
  int num_steps() const override { return num_steps_; }
  const EngineOptions& options() const override { return options_; }
  EngineStats stats() const override {
    absl::MutexLock lock(&stats_mu_);
    return stats_;
  }
  void FlushStaging() override {
    absl::MutexLock lock(&stats_mu_);
    stats_mu_.Await(absl::Condition(
        +[](int* n) { return *n == 0; }, &staging_in_flight_));
  }

 private:
  absl::Status Admit(Pending& p);
  // Tells the queue how many episodes called Predict within the last
  // second, this one included. Counted and published under one lock, so
  // a stale count never overwrites a newer one.
  void NoteActive(const std::string& episode, absl::Time now);
  void Work();
  void RunBatch(std::vector<Pending>& batch);
  // Cache phase of a batch. If the namespace is bound to another key
  // space, the rows that wanted the cache get that error (FAILED_
  // PRECONDITION); any other cache trouble sets *fallback and the batch
  // runs without the cache.
  std::vector<RowPlan> PlanCache(std::vector<Pending>& batch,
                                 const EncodedBatch& encoded, Timing& t,
                                 bool* fallback);
  absl::Status LookupRows(std::vector<Pending>& batch,
                          std::vector<RowPlan>& plans);
  absl::Status LookupPrefetching(std::vector<Pending>& batch,
                                 std::vector<RowPlan>& plans);
  std::vector<SampleRequest> SampleRequests(const std::vector<Pending>& batch,
                                            const std::vector<RowPlan>& plans,
                                            bool fallback);
  void Stage(const Pending& p, const RowPlan& plan, const SampleResult& r);
  void Count(const CacheDecision& d);

  const EngineOptions options_;
  ModelBackend& model_;
  const int num_steps_;
  const std::unique_ptr<KeyProjection> projection_;
  const std::string fingerprint_;
  std::unique_ptr<CacheBinding> binding_;
  BatchQueue<Pending> queue_;
  std::unique_ptr<ThreadPool> stager_;
  std::unique_ptr<ThreadPool> looker_;  // lookups while the head prefetches
  std::thread worker_;

  absl::Mutex active_mu_;
  absl::flat_hash_map<std::string, absl::Time> last_seen_
      ABSL_GUARDED_BY(active_mu_);
  absl::Time last_prune_ ABSL_GUARDED_BY(active_mu_);

  mutable absl::Mutex stats_mu_;
  EngineStats stats_ ABSL_GUARDED_BY(stats_mu_);
  int staging_in_flight_ ABSL_GUARDED_BY(stats_mu_) = 0;
};

absl::Status PolicyEngineImpl::Admit(Pending& p) {
  RETURN_IF_ERROR(ValidateObservation(model_.info(), p.in.observation));
  const PredictOptions& o = p.in.options;
  if (o.t_hit && !(*o.t_hit > 0 && *o.t_hit <= 1)) {
    return absl::InvalidArgumentError("t_hit must be in (0, 1]");
  }
  p.n_hit = o.n_hit.value_or(options_.default_n_hit);
  if (binding_ && !o.bypass_cache) {
    p.level = binding_->LevelOf(p.n_hit);
    if (p.level < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "n_hit ", p.n_hit, " is not one of the cached levels (",
          absl::StrJoin(binding_->n_hit_levels(), ","),
          "); policy_server --n_hit_levels sets them"));
    }
  }
  if (p.in.deadline < absl::Now()) {
    return absl::DeadlineExceededError("deadline passed before queueing");
  }
  return absl::OkStatus();
}

void PolicyEngineImpl::NoteActive(const std::string& episode,
                                  absl::Time now) {
  constexpr absl::Duration kWindow = absl::Seconds(1);
  absl::MutexLock lock(&active_mu_);
  last_seen_[episode] = now;
  if (now - last_prune_ > kWindow / 10) {
    absl::erase_if(last_seen_,
                   [&](const auto& kv) { return now - kv.second > kWindow; });
    last_prune_ = now;
  }
  queue_.SetExpected(last_seen_.size());
}

void PolicyEngineImpl::Work() {
  for (;;) {
    std::vector<Pending> batch = queue_.NextBatch();
    if (batch.empty()) return;
    RunBatch(batch);
  }
}

absl::Status PolicyEngineImpl::LookupRows(std::vector<Pending>& batch,
                                          std::vector<RowPlan>& plans) {
  // One LookupBatch per distinct (T_hit, read-only) among the rows.
  std::map<std::pair<float, bool>, std::vector<size_t>> groups;
  for (size_t i = 0; i < batch.size(); ++i) {
    if (!plans[i].use_cache) continue;
    const PredictOptions& o = batch[i].in.options;
    groups[{o.t_hit.value_or(-1.0f), o.read_only_cache}].push_back(i);
  }
  for (const auto& [key, rows] : groups) {
    cache::LookupOptions lo;
    if (key.first > 0) lo.t_hit = key.first;
    lo.read_only = key.second;
    std::vector<float> keys;
    for (size_t i : rows) {
      keys.insert(keys.end(), plans[i].key.begin(), plans[i].key.end());
      const PredictInput& in = batch[i].in;
      lo.steps.push_back({in.episode_id, in.robot_id, in.step});
    }
    ASSIGN_OR_RETURN(std::vector<cache::LookupResult> results,
                     binding_->cache()->LookupBatch(binding_->name(),
                                                    fingerprint_, keys, lo));
    if (results.size() != rows.size()) {
      return absl::InternalError("cache answered the wrong number of keys");
    }
    for (size_t j = 0; j < rows.size(); ++j) {
      plans[rows[j]].lookup = std::move(results[j]);
    }
  }
  return absl::OkStatus();
}

std::vector<RowPlan> PolicyEngineImpl::PlanCache(std::vector<Pending>& batch,
                                                 const EncodedBatch& encoded,
                                                 Timing& t, bool* fallback) {
  std::vector<RowPlan> plans(batch.size());
  bool any = false;
  for (size_t i = 0; i < batch.size(); ++i) {
    plans[i].use_cache = binding_ && !batch[i].in.options.bypass_cache;
    any |= plans[i].use_cache;
  }
  if (!any) return plans;
  auto off = [&] {
    *fallback = true;
    for (RowPlan& p : plans) p.use_cache = false;
    return plans;
  };
  if (absl::Status s = binding_->Ensure(); !s.ok()) {
    if (s.code() != absl::StatusCode::kFailedPrecondition) return off();
    for (RowPlan& p : plans) {
      if (p.use_cache) p.error = s;
      p.use_cache = false;
    }
    return plans;
  }
  absl::Time start = absl::Now();
  absl::StatusOr<std::vector<float>> keys =
      model_.ProjectKeys(encoded, *projection_);
  t.key_projection_us = Micros(absl::Now() - start);
  if (!keys.ok()) return off();
  const int d = options_.key_dim;
  for (size_t i = 0; i < batch.size(); ++i) {
    plans[i].key.assign(keys->begin() + i * d, keys->begin() + (i + 1) * d);
    if (plans[i].use_cache) CheckRowKey(plans[i]);
  }
  start = absl::Now();
  const absl::Status looked = LookupPrefetching(batch, plans);
  t.lookup_us = Micros(absl::Now() - start);
  // A namespace dropped while this server runs is created again next time.
  if (absl::IsNotFound(looked)) binding_->Invalidate();
  if (!looked.ok()) return off();
  return plans;
}

// The lookup runs on looker_ while this thread keeps the head's weights
// warm; the batch goes on when the lookup is done.
absl::Status PolicyEngineImpl::LookupPrefetching(std::vector<Pending>& batch,
                                                 std::vector<RowPlan>& plans) {
  if (!looker_) return LookupRows(batch, plans);
  absl::Status looked;
  absl::Notification done;
  looker_->Schedule([&] {
    looked = LookupRows(batch, plans);
    done.Notify();
  });
  model_.PrefetchHead(done);
  done.WaitForNotification();
  return looked;
}

std::vector<SampleRequest> PolicyEngineImpl::SampleRequests(
    const std::vector<Pending>& batch, const std::vector<RowPlan>& plans,
    bool fallback) {
  const int n = num_steps_;
  const size_t chunk = model_.info().chunk_size();
  std::vector<SampleRequest> reqs(batch.size());
  for (size_t i = 0; i < batch.size(); ++i) {
    const Pending& p = batch[i];
    const RowPlan& plan = plans[i];
    if (plan.use_cache && plan.lookup.hit) {
      const auto first = plan.lookup.value.begin() + p.level * chunk;
      reqs[i] = SampleRequest{n - p.n_hit, {first, first + chunk}, {}};
      continue;
    }
    const uint64_t seed =
        p.in.options.noise_seed.value_or(SplitMix64::Mix(absl::ToUnixNanos(
            p.received) ^ reinterpret_cast<uintptr_t>(&p)));
    reqs[i] = SampleRequest{0, GaussianNoise(seed, chunk), {}};
    // Staged only for an open episode of this robot: what the answer's
    // `staged` promises, the cache will accept.
    if (plan.use_cache && !fallback && !p.in.options.read_only_cache &&
        plan.lookup.episode_open) {
      reqs[i].capture_steps = binding_->level_steps();
    }
  }
  return reqs;
}

void PolicyEngineImpl::RunBatch(std::vector<Pending>& batch) {
  const absl::Time start = absl::Now();
  Timing t;
  t.batch_size = static_cast<int>(batch.size());
  std::vector<const Observation*> obs;
  for (const Pending& p : batch) obs.push_back(&p.in.observation);
  absl::StatusOr<std::unique_ptr<EncodedBatch>> encoded = model_.Encode(obs);
  t.encode_us = Micros(absl::Now() - start);
  if (!encoded.ok()) {
    for (Pending& p : batch) p.done(encoded.status());
    return;
  }
  bool fallback = false;
  std::vector<RowPlan> plans = PlanCache(batch, **encoded, t, &fallback);
  std::vector<SampleRequest> reqs = SampleRequests(batch, plans, fallback);
  std::vector<bool> answered(batch.size(), false);
  for (size_t i = 0; i < batch.size(); ++i) {
    if (plans[i].error.ok()) continue;
    batch[i].done(plans[i].error);
    answered[i] = true;
    reqs[i].start_step = num_steps_;  // nothing to compute
    reqs[i].capture_steps.clear();
  }
  // Count the stagings now, before any answer goes out, so a caller that
  // gets its answer and then calls FlushStaging (EndEpisode does) always
  // waits for them.
  int to_stage = 0;
  for (const SampleRequest& r : reqs) to_stage += !r.capture_steps.empty();
  {
    absl::MutexLock lock(&stats_mu_);
    staging_in_flight_ += to_stage;
  }
  SamplerAdapter velocity(model_, **encoded);
  const ModelInfo& info = model_.info();
  const absl::Time head_start = velocity.last_end();
  auto on_done = [&](size_t i, const SampleResult& r) {
    if (answered[i]) return;
    const Pending& p = batch[i];
    PredictOutput out;
    out.actions = RobotActions(info, r.actions);
    out.cache.hit = plans[i].use_cache && plans[i].lookup.hit;
    out.cache.similarity = plans[i].use_cache ? plans[i].lookup.similarity : -1;
    out.cache.entry_id = plans[i].use_cache ? plans[i].lookup.entry_id : 0;
    out.cache.t_hit = plans[i].use_cache ? plans[i].lookup.t_hit : 0;
    if (plans[i].use_cache) {
      out.cache.replica_staleness = plans[i].lookup.replica_staleness;
    }
    out.cache.nfe = r.nfe;
    out.cache.fallback = fallback && !p.in.options.bypass_cache;
    out.cache.staged = !reqs[i].capture_steps.empty();
    out.timing = t;
    out.timing.queue_us = Micros(start - p.received);
    out.timing.action_head_us = Micros(velocity.last_end() - head_start);
    out.timing.total_us = Micros(absl::Now() - p.received);
    Count(out.cache);
    answered[i] = true;
    p.done(std::move(out));
  };
  absl::StatusOr<std::vector<SampleResult>> results =
      SampleBatch(velocity, info.time_convention, num_steps_,
                  info.chunk_size(), reqs, on_done);
  if (!results.ok()) {
    for (size_t i = 0; i < batch.size(); ++i) {
      if (!answered[i]) batch[i].done(results.status());
    }
    absl::MutexLock lock(&stats_mu_);
    staging_in_flight_ -= to_stage;
    return;
  }
  for (size_t i = 0; i < batch.size(); ++i) {
    if (!reqs[i].capture_steps.empty()) {
      Stage(batch[i], plans[i], (*results)[i]);
    }
  }
  absl::MutexLock lock(&stats_mu_);
  ++stats_.batches;
}

void PolicyEngineImpl::Stage(const Pending& p, const RowPlan& plan,
                             const SampleResult& r) {
  cache::StagedEntry entry{p.in.step, plan.key, {}};
  for (const std::vector<float>& level : r.captured) {
    entry.value.insert(entry.value.end(), level.begin(), level.end());
  }
  // staging_in_flight_ was raised for this entry in RunBatch.
  stager_->Schedule([this,
                     episode = cache::EpisodeRef{p.in.episode_id,
                                                 p.in.robot_id},
                     entry = std::move(entry)]() mutable {
    const absl::Status s =
        binding_->cache()
            ->Stage(binding_->name(), fingerprint_, episode, {std::move(entry)})
            .status();
    absl::MutexLock lock(&stats_mu_);
    --staging_in_flight_;
    (s.ok() ? stats_.staged : stats_.stage_failures) += 1;
  });
}

void PolicyEngineImpl::Count(const CacheDecision& d) {
  absl::MutexLock lock(&stats_mu_);
  ++stats_.predictions;
  if (d.hit) ++stats_.hits;
  if (!d.hit && d.similarity > -1) ++stats_.misses;
  if (d.fallback) ++stats_.fallbacks;
}

}  // namespace

absl::StatusOr<PredictOutput> PolicyEngine::PredictSync(PredictInput input) {
  absl::Notification done;
  absl::StatusOr<PredictOutput> result;
  Predict(std::move(input), [&](absl::StatusOr<PredictOutput> r) {
    result = std::move(r);
    done.Notify();
  });
  done.WaitForNotification();
  return result;
}

absl::StatusOr<std::unique_ptr<PolicyEngine>> PolicyEngine::Create(
    const EngineOptions& options, ModelBackend* model, cache::Cache* cache) {
  const ModelInfo& info = model->info();
  const int n = options.num_steps > 0 ? options.num_steps : info.num_steps;
  ProjectionParams params{info.key_source_dim, options.key_dim,
                          options.density, options.projection_seed,
                          options.projection_threads};
  ASSIGN_OR_RETURN(std::unique_ptr<KeyProjection> projection,
                   KeyProjection::Create(params));
  for (int n_hit : options.n_hit_levels) {
    if (n_hit < 0 || n_hit > n) {
      return absl::InvalidArgumentError(
          absl::StrCat("n_hit level ", n_hit, " outside [0, N]"));
    }
  }
  const std::vector<int>& levels = options.n_hit_levels;
  if (cache != nullptr && std::find(levels.begin(), levels.end(),
                                    options.default_n_hit) == levels.end()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "default N_hit ", options.default_n_hit,
        " is not one of the cached levels (", absl::StrJoin(levels, ","),
        "): every Predict without n_hit would be refused"));
  }
  std::string fp =
      KeySpaceFingerprint(KeySpace{info.model_name, "key_source", params,
                                   info.weights_digest});
  return std::unique_ptr<PolicyEngine>(new PolicyEngineImpl(
      options, model, cache, std::move(projection), std::move(fp)));
}

}  // namespace actioncache::engine
