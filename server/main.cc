// policy_server: serves actioncache.v1.PolicyService for one TorchScript
// policy, with the ActionCache in a cache_service (default), embedded, or
// off. Flags are read here only.
#include <prometheus/registry.h>
#include <spdlog/spdlog.h>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/client/near_cache.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/engine/model_file.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/metrics/metrics_server.h"
#include "actioncache/policy_grpc/near_cache_metrics.h"
#include "actioncache/policy_grpc/policy_service_impl.h"
#include "actioncache/rpc/auth_flags.h"
#include "actioncache/rpc/server_flags.h"
#include "actioncache/rpc/server_runner.h"

ABSL_FLAG(std::string, listen, "127.0.0.1:50051",
          "host:port to serve on; port 0 picks a free port (see --port_file)");
ABSL_FLAG(std::string, model, "", "TorchScript policy file (required)");
ABSL_FLAG(std::string, device, "cpu", "cpu or cuda:N");
ABSL_FLAG(int32_t, threads, 1,
          "LibTorch intra-op threads (0: LibTorch's default)");
ABSL_FLAG(bool, jit_profiling, false,
          "run TorchScript models with LibTorch's profiling graph executor "
          "(re-optimises over a method's first calls) instead of the legacy "
          "one (settles by the third call; the steady speed is the same)");
ABSL_FLAG(int32_t, blas_threads, 0,
          "threads of the OpenBLAS LibTorch runs on (0: OpenBLAS's own, one "
          "per core; 1 on cores shared with busy processes)");
ABSL_FLAG(std::string, cache, "127.0.0.1:50052",
          "cache_service host:port, 'embedded' (in-process, see --cache_db) "
          "or 'none'");
ABSL_FLAG(std::string, cache_mode, "near",
          "with --cache=host:port: 'near' (a read replica of "
          "--cache_namespace in this process answers lookups; episodes, "
          "stages and commits still go to the service) or 'remote' (every "
          "lookup an RPC to the cache service); not used with none or "
          "embedded");
ABSL_FLAG(int32_t, near_report_ms, 100,
          "--cache_mode=near: how often lookups answered here are reported "
          "to the cache service (its replacement policy and counters)");
ABSL_FLAG(std::string, cache_db, "policy_cache.db",
          "SQLite file of the embedded cache");
ABSL_FLAG(std::string, cache_namespace, "default", "cache namespace to use");
ABSL_FLAG(std::string, cache_tls_ca, "",
          "TLS to the cache service: PEM file of the CA of its certificate");
ABSL_FLAG(std::string, cache_tls_cert, "",
          "mutual TLS to the cache service: this server's client certificate "
          "(PEM, O=policy_server)");
ABSL_FLAG(std::string, cache_tls_key, "",
          "mutual TLS to the cache service: the client certificate's key");
ABSL_FLAG(
    std::string, cache_tls_server_name, "",
    "name the cache service's certificate carries, if not --cache's host");
ABSL_FLAG(std::string, cache_bearer_token_file, "",
          "file holding the bearer token this server sends to the cache "
          "service (a policy_server token of its --token_file)");
ABSL_FLAG(int64_t, lookup_timeout_ms, 20,
          "deadline of a cache lookup; past it Predict runs at full NFE "
          "(0: the 5 s deadline of the other cache calls)");
ABSL_FLAG(int32_t, key_dim, 500, "key dimension d");
ABSL_FLAG(double, density, 0.01,
          "projection density p: share of non-zero weights, in (0, 1]");
ABSL_FLAG(uint64_t, projection_seed, 0, "projection seed");
ABSL_FLAG(int32_t, projection_threads, 1,
          "threads one key projection uses, in 1..256; only projections "
          "with at least 2^20 non-zeros (e.g. D in the millions) use more "
          "than the caller's");
ABSL_FLAG(double, t_hit, 0.85,
          "T_hit of namespaces this server creates; a Predict without t_hit "
          "uses its namespace's default");
ABSL_FLAG(int32_t, n_hit, 1,
          "default steps after a hit, N_hit; one of --n_hit_levels");
ABSL_FLAG(std::string, n_hit_levels, "1",
          "comma-separated N_hit values the cache stores chunks for");
ABSL_FLAG(int64_t, capacity, 3000,
          "cache capacity C in entries (namespaces this server creates)");
ABSL_FLAG(std::string, policy, "lru",
          "replacement policy of namespaces this server creates: lru, lfu, "
          "fifo or random");
ABSL_FLAG(int32_t, num_steps, 0,
          "denoising steps N of a full generation; 0 = the model's (set 1 "
          "for the base NFE 1 baseline)");
ABSL_FLAG(bool, prefetch_head, false,
          "while a batch's cache lookup is in flight, keep the action head's "
          "weights in the CPU caches (for cores shared with busy processes)");
ABSL_FLAG(int32_t, max_batch, 32, "largest Predict batch");
ABSL_FLAG(int64_t, max_queue_delay_us, 2000,
          "how long the first request of a batch waits for others");
ABSL_FLAG(int32_t, max_queue, 1024,
          "queued Predicts before RESOURCE_EXHAUSTED");
ABSL_FLAG(int64_t, stage_wait_ms, 2000,
          "--cache=embedded: how long EndEpisode(SUCCESS) waits for staged "
          "steps still in flight (a cache_service has its own flag)");

namespace {

namespace cache = actioncache::cache;
namespace engine = actioncache::engine;

absl::StatusOr<engine::EngineOptions> EngineOptionsFromFlags() {
  engine::EngineOptions o;
  o.max_batch = absl::GetFlag(FLAGS_max_batch);
  o.num_steps = absl::GetFlag(FLAGS_num_steps);
  o.prefetch_head = absl::GetFlag(FLAGS_prefetch_head);
  o.max_queue_delay =
      absl::Microseconds(absl::GetFlag(FLAGS_max_queue_delay_us));
  o.max_queue = absl::GetFlag(FLAGS_max_queue);
  o.cache_namespace = absl::GetFlag(FLAGS_cache_namespace);
  o.key_dim = absl::GetFlag(FLAGS_key_dim);
  o.density = absl::GetFlag(FLAGS_density);
  o.projection_seed = absl::GetFlag(FLAGS_projection_seed);
  o.projection_threads = absl::GetFlag(FLAGS_projection_threads);
  o.default_t_hit = static_cast<float>(absl::GetFlag(FLAGS_t_hit));
  o.default_n_hit = absl::GetFlag(FLAGS_n_hit);
  o.stage_wait = absl::Milliseconds(absl::GetFlag(FLAGS_stage_wait_ms));
  o.n_hit_levels.clear();
  for (absl::string_view part :
       absl::StrSplit(absl::GetFlag(FLAGS_n_hit_levels), ',')) {
    int level;
    if (!absl::SimpleAtoi(part, &level)) {
      return absl::InvalidArgumentError("bad --n_hit_levels");
    }
    o.n_hit_levels.push_back(level);
  }
  o.capacity = absl::GetFlag(FLAGS_capacity);
  auto policy = cache::ParsePolicyName(absl::GetFlag(FLAGS_policy));
  if (!policy.ok()) return policy.status();
  o.policy = *policy;
  return o;
}

// The cache the engine uses: remote (default), near, embedded, or none.
struct CacheHandle {
  std::unique_ptr<cache::Cache> remote;
  std::unique_ptr<actioncache::client::NearCache> near;
  std::unique_ptr<cache::LocalCache> local;
  cache::Cache* get() const {
    if (local) return local.get();
    return near ? near.get() : remote.get();
  }
};

absl::StatusOr<CacheHandle> OpenCache() {
  CacheHandle h;
  const std::string where = absl::GetFlag(FLAGS_cache);
  const std::string mode = absl::GetFlag(FLAGS_cache_mode);
  if (mode != "remote" && mode != "near") {
    return absl::InvalidArgumentError(absl::StrCat(
        "--cache_mode must be 'near' or 'remote', not '", mode, "'"));
  }
  if (where == "none") return h;
  if (where == "embedded") {
    cache::CacheOptions o;
    o.db_path = absl::GetFlag(FLAGS_cache_db);
    auto local = cache::OpenLocalCache(o);
    if (!local.ok()) return local.status();
    h.local = std::move(*local);
    return h;
  }
  actioncache::client::RemoteCacheOptions o;
  o.channel.target = where;
  o.channel.tls_server_name = absl::GetFlag(FLAGS_cache_tls_server_name);
  actioncache::client::CredentialFiles files{
      absl::GetFlag(FLAGS_cache_tls_ca), absl::GetFlag(FLAGS_cache_tls_cert),
      absl::GetFlag(FLAGS_cache_tls_key),
      absl::GetFlag(FLAGS_cache_bearer_token_file)};
  RETURN_IF_ERROR(actioncache::client::LoadCredentialFiles(files, &o.channel));
  o.lookup_timeout = absl::Milliseconds(absl::GetFlag(FLAGS_lookup_timeout_ms));
  o.max_attempts = 1;  // Predict falls back instead of waiting on retries
  if (mode == "near") {
    actioncache::client::NearCacheOptions n;
    n.remote = o;
    n.ns = absl::GetFlag(FLAGS_cache_namespace);
    n.report_interval = absl::Milliseconds(absl::GetFlag(FLAGS_near_report_ms));
    h.near = actioncache::client::NewNearCache(n);
    return h;
  }
  h.remote = actioncache::client::NewRemoteCache(o);
  return h;
}

// Once a second: the embedded cache's expiry (and every 30 s its
// checkpoint), the near cache's metrics.
class Maintenance {
 public:
  Maintenance(const CacheHandle* cache,
              actioncache::policy_grpc::NearCacheMetrics* near_metrics)
      : cache_(cache), near_metrics_(near_metrics) {}
  void Tick() {
    if (cache_->near && near_metrics_) {
      near_metrics_->Update(cache_->near->status());
    }
    if (!cache_->local) return;
    cache_->local->ExpirePending().IgnoreError();
    if (++tick_ % 30 == 0) cache_->local->Checkpoint().IgnoreError();
  }

 private:
  const CacheHandle* const cache_;
  actioncache::policy_grpc::NearCacheMetrics* const near_metrics_;
  int tick_ = 0;
};

int Serve() {
  engine::ModelFileOptions to{absl::GetFlag(FLAGS_model),
                              absl::GetFlag(FLAGS_device),
                              absl::GetFlag(FLAGS_threads)};
  to.blas_threads = absl::GetFlag(FLAGS_blas_threads);
  to.jit_profiling = absl::GetFlag(FLAGS_jit_profiling);
  auto model = engine::LoadModelFile(to);
  if (!model.ok()) {
    spdlog::critical("{}", model.status().ToString());
    return 1;
  }
  const engine::ModelInfo& info = (*model)->info();
  spdlog::info("model '{}' on {}: H={} A={} (robot {}) N={} D={}",
               info.model_name, info.device, info.action_horizon,
               info.action_dim, info.robot_action_dim(), info.num_steps,
               info.key_source_dim);
  if (!info.key_ignores.empty()) {
    spdlog::warn(
        "the key does not depend on {}: observations that differ "
        "only there share keys and may hit each other's entries",
        absl::StrJoin(info.key_ignores, ", "));
  }
  auto options = EngineOptionsFromFlags();
  auto cache = options.ok() ? OpenCache() : options.status();
  if (!cache.ok()) {
    spdlog::critical("{}", cache.status().ToString());
    return 1;
  }
  auto eng = engine::PolicyEngine::Create(*options, model->get(), cache->get());
  if (!eng.ok()) {
    spdlog::critical("{}", eng.status().ToString());
    return 1;
  }
  actioncache::rpc::ServerOptions server_options =
      actioncache::rpc::ServerOptionsFromFlags(absl::GetFlag(FLAGS_listen),
                                               "actioncache.v1.PolicyService");
  auto auth = actioncache::rpc::SetUpAuth(
      actioncache::rpc::AuthOptionsFromFlags(), &server_options);
  if (!auth.ok()) {
    spdlog::critical("{}", auth.status().ToString());
    return 1;
  }
  actioncache::policy_grpc::PolicyServiceOptions service_options;
  service_options.auth = auth->get();
  const std::string metrics_listen = actioncache::rpc::MetricsListenFromFlags();
  auto registry = std::make_shared<prometheus::Registry>();
  actioncache::policy_grpc::PredictMetrics predict_metrics(*registry,
                                                           (*eng)->num_steps());
  std::unique_ptr<actioncache::metrics::MetricsServer> metrics;
  if (!metrics_listen.empty()) {
    server_options.metrics = registry.get();
    service_options.metrics = &predict_metrics;
    auto started =
        actioncache::metrics::MetricsServer::Start(metrics_listen, {registry});
    if (!started.ok()) {
      spdlog::critical("{}", started.status().ToString());
      return 1;
    }
    metrics = std::move(*started);
    spdlog::info("metrics on http://{}/metrics", metrics_listen);
  }
  actioncache::policy_grpc::PolicyServiceImpl service(
      service_options, eng->get(), cache->get() != nullptr, info);
  auto runner =
      actioncache::rpc::ServerRunner::Start(server_options, {&service});
  if (!runner.ok()) {
    spdlog::critical("{}", runner.status().ToString());
    return 1;
  }
  (*runner)->SetServing(true);
  spdlog::info("serving on port {}, key space {}", (*runner)->port(),
               (*eng)->fingerprint());
  std::unique_ptr<actioncache::policy_grpc::NearCacheMetrics> near_metrics;
  if (cache->near && metrics) {
    near_metrics =
        std::make_unique<actioncache::policy_grpc::NearCacheMetrics>(*registry);
  }
  {
    Maintenance maintenance(&*cache, near_metrics.get());
    actioncache::rpc::Periodic every_second(absl::Seconds(1),
                                            [&] { maintenance.Tick(); });
    actioncache::rpc::ServeUntilShutdown(
        **runner, [&service] { service.StartDraining(); });
  }
  (*eng)->FlushStaging();
  if (cache->local) cache->local->Checkpoint().IgnoreError();
  spdlog::info("stopped cleanly");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (!actioncache::rpc::InitServerProcess(
          argc, argv,
          "Serves actioncache.v1.PolicyService for a TorchScript flow "
          "policy.\nUsage: policy_server --model=policy.pt "
          "[--cache=host:port|embedded|none] [--cache_mode=near|remote]")) {
    return 1;
  }
  return Serve();
}
