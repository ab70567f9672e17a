// cache_service: the fleet-shared ActionCache store as a gRPC server.
// Flags are read here only; everything else is in the libraries.
#include <prometheus/registry.h>
#include <spdlog/spdlog.h>

#include "absl/flags/flag.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/cache/trace.h"
#include "actioncache/cache_grpc/cache_metrics.h"
#include "actioncache/cache_grpc/cache_service_impl.h"
#include "actioncache/metrics/metrics_server.h"
#include "actioncache/rpc/auth_flags.h"
#include "actioncache/rpc/server_flags.h"
#include "actioncache/rpc/server_runner.h"

ABSL_FLAG(std::string, listen, "127.0.0.1:50052",
          "host:port to serve on; port 0 picks a free port (see --port_file)");
ABSL_FLAG(std::string, db_path, "actioncache.db",
          "SQLite database of committed entries (created if missing)");
ABSL_FLAG(std::string, sync, "full",
          "durability of commits: 'full' survives power loss, 'normal' "
          "survives process crashes only (nothing else is accepted)");
ABSL_FLAG(int64_t, pending_ttl_s, 600,
          "pending buffers untouched this many seconds expire (namespaces may "
          "override)");
ABSL_FLAG(int32_t, max_episode_entries, 4096,
          "most entries one episode may stage (namespaces may override)");
ABSL_FLAG(int64_t, max_pending_entries, 1000000,
          "pending entries across all namespaces before Stage answers "
          "RESOURCE_EXHAUSTED");
ABSL_FLAG(int64_t, outcome_retention_s, 86400,
          "how long episode outcomes are kept for idempotent replays");
ABSL_FLAG(int64_t, checkpoint_interval_s, 30,
          "seconds between checkpoints of replacement-policy metadata");
ABSL_FLAG(int32_t, io_threads, 8,
          "worker threads for calls that wait on the store");
ABSL_FLAG(int32_t, max_batch_keys, 4096, "most keys in one LookupBatch");
ABSL_FLAG(bool, admin_creates_namespaces, false,
          "with authentication on, only admins may create namespaces (by "
          "default policy servers create the one their model needs)");
ABSL_FLAG(int64_t, stage_wait_ms, 2000,
          "how long a Commit naming its staged steps waits for Stages still "
          "in flight from other policy servers before answering ABORTED");
ABSL_FLAG(std::string, trace_out, "",
          "if set, record every lookup, commit and abort to this trace file "
          "(replaced at start-up) for offline replay with trace_replay");

namespace {

using actioncache::cache::CacheOptions;
using actioncache::cache::LocalCache;

CacheOptions CacheOptionsFromFlags(prometheus::Registry* metrics) {
  CacheOptions o;
  if (metrics != nullptr) {
    o.store_observer = actioncache::cache_grpc::NewStoreWriteMetrics(*metrics);
  }
  o.db_path = absl::GetFlag(FLAGS_db_path);
  o.sync_full = absl::GetFlag(FLAGS_sync) != "normal";
  o.default_pending_ttl = absl::Seconds(absl::GetFlag(FLAGS_pending_ttl_s));
  o.default_max_episode_entries = absl::GetFlag(FLAGS_max_episode_entries);
  o.max_pending_entries = absl::GetFlag(FLAGS_max_pending_entries);
  o.outcome_retention = absl::Seconds(absl::GetFlag(FLAGS_outcome_retention_s));
  return o;
}

// The store, wrapped in a trace recorder when --trace_out is set. The
// trace file is opened first so a bad path fails before a long recovery.
absl::StatusOr<std::unique_ptr<LocalCache>> OpenCache(
    prometheus::Registry* metrics) {
  std::shared_ptr<actioncache::cache::TraceWriter> writer;
  if (const std::string path = absl::GetFlag(FLAGS_trace_out); !path.empty()) {
    actioncache::cache::TraceWriterOptions trace_options;
    trace_options.path = path;
    auto opened = actioncache::cache::TraceWriter::Open(trace_options);
    if (!opened.ok()) return opened.status();
    writer = *std::move(opened);
    spdlog::info("recording query traffic to {}", path);
  }
  auto cache =
      actioncache::cache::OpenLocalCache(CacheOptionsFromFlags(metrics));
  if (!cache.ok() || writer == nullptr) return cache;
  return actioncache::cache::NewTracingCache(*std::move(cache),
                                             std::move(writer));
}

// Expires pending buffers (called every second) and checkpoints policy
// metadata every --checkpoint_interval_s.
class Maintenance {
 public:
  explicit Maintenance(LocalCache* cache) : cache_(cache) {}
  void Tick() {
    if (auto n = cache_->ExpirePending(); !n.ok()) {
      spdlog::warn("expiring pending buffers failed: {}",
                   n.status().ToString());
    } else if (*n > 0) {
      spdlog::info("expired {} pending episodes", *n);
    }
    if (absl::Now() < next_checkpoint_) return;
    if (absl::Status s = cache_->Checkpoint(); !s.ok()) {
      spdlog::warn("checkpoint failed: {}", s.ToString());
    }
    next_checkpoint_ = absl::Now() + every_;
  }

 private:
  LocalCache* const cache_;
  const absl::Duration every_ =
      absl::Seconds(absl::GetFlag(FLAGS_checkpoint_interval_s));
  absl::Time next_checkpoint_ = absl::Now() + every_;
};

int Serve() {
  if (const std::string sync = absl::GetFlag(FLAGS_sync);
      sync != "full" && sync != "normal") {
    spdlog::critical("--sync={}: must be full or normal", sync);
    return 1;
  }
  actioncache::cache_grpc::CacheServiceOptions service_options;
  service_options.io_threads = absl::GetFlag(FLAGS_io_threads);
  service_options.stage_wait =
      absl::Milliseconds(absl::GetFlag(FLAGS_stage_wait_ms));
  service_options.max_batch_keys = absl::GetFlag(FLAGS_max_batch_keys);

  actioncache::rpc::ServerOptions server_options =
      actioncache::rpc::ServerOptionsFromFlags(absl::GetFlag(FLAGS_listen),
                                               "actioncache.v1.CacheService");
  auto auth = actioncache::rpc::SetUpAuth(
      actioncache::rpc::AuthOptionsFromFlags(), &server_options);
  if (!auth.ok()) {
    spdlog::critical("{}", auth.status().ToString());
    return 1;
  }
  service_options.auth = auth->get();
  service_options.admin_creates_namespaces =
      absl::GetFlag(FLAGS_admin_creates_namespaces);
  actioncache::cache_grpc::CacheServiceImpl service(service_options);
  const std::string metrics_listen = actioncache::rpc::MetricsListenFromFlags();
  auto registry = std::make_shared<prometheus::Registry>();
  if (!metrics_listen.empty()) server_options.metrics = registry.get();
  auto runner =
      actioncache::rpc::ServerRunner::Start(server_options, {&service});
  if (!runner.ok()) {
    spdlog::critical("{}", runner.status().ToString());
    return 1;
  }
  spdlog::info("listening on port {}; recovering {}", (*runner)->port(),
               absl::GetFlag(FLAGS_db_path));

  const absl::Time start = absl::Now();
  auto cache = OpenCache(server_options.metrics);
  if (!cache.ok()) {
    spdlog::critical("start-up failed: {}", cache.status().ToString());
    return 1;
  }
  service.SetCache(cache->get());
  std::unique_ptr<actioncache::metrics::MetricsServer> metrics;
  if (!metrics_listen.empty()) {
    auto started = actioncache::metrics::MetricsServer::Start(
        metrics_listen,
        {registry, actioncache::cache_grpc::NewCacheCollector(cache->get())});
    if (!started.ok()) {
      spdlog::critical("{}", started.status().ToString());
      return 1;
    }
    metrics = std::move(*started);
    spdlog::info("metrics on http://{}/metrics", metrics_listen);
  }
  (*runner)->SetServing(true);
  spdlog::info("recovered in {}; serving",
               absl::FormatDuration(absl::Now() - start));

  {
    Maintenance maintenance(cache->get());
    actioncache::rpc::Periodic every_second(absl::Seconds(1),
                                            [&] { maintenance.Tick(); });
    actioncache::rpc::ServeUntilShutdown(
        **runner, [&service] { service.StartDraining(); });
  }
  if (absl::Status s = (*cache)->Checkpoint(); !s.ok()) {
    spdlog::warn("final checkpoint failed: {}", s.ToString());
  }
  spdlog::info("stopped cleanly");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (!actioncache::rpc::InitServerProcess(
          argc, argv,
          "Serves actioncache.v1.CacheService: the fleet-shared cache of "
          "action chunks.\nUsage: cache_service --listen=127.0.0.1:50052 "
          "--db_path=/var/lib/actioncache/cache.db")) {
    return 1;
  }
  return Serve();
}
