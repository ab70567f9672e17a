// Predict on the benchmark policy (action head dominates; see
// models/make_bench_policy.cc), one CPU thread for LibTorch:
//  1. latency breakdown, one robot: full NFE (cache bypassed), a miss with
//     the cache, hits with N_hit = 1 and 0, against a cache_service on
//     127.0.0.1 (served from this process) holding C = 3,000 entries;
//  2. throughput of full-NFE Predicts with batching on vs off at
//     1, 8, 32 and 64 concurrent robots (closed loop).
//
//   build/bench/predict_bench [--seconds=3] [--repeats=40]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/cache_grpc/cache_service_impl.h"
#include "actioncache/client/near_cache.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/rpc/process_tuning.h"
#include "actioncache/rpc/server_runner.h"

ABSL_FLAG(double, seconds, 3.0, "duration of each throughput run");
ABSL_FLAG(int32_t, repeats, 40, "Predicts per latency row");
ABSL_FLAG(int32_t, threads, 1, "LibTorch intra-op threads");
ABSL_FLAG(int32_t, blas_threads, 0, "OpenBLAS threads (0: one per core)");
ABSL_FLAG(bool, prefetch_head, false,
          "keep the head's weights warm while a lookup is in flight");
ABSL_FLAG(int64_t, capacity, 3000, "entries in the cache for the hit path");
ABSL_FLAG(std::string, cache_target, "",
          "host:port of a running cache_service to use instead of one served "
          "from this process (the embedded row is then skipped)");

namespace {

namespace engine = actioncache::engine;
namespace cache = actioncache::cache;
using actioncache::SplitMix64;

engine::PredictInput Input(uint64_t variant, const std::string& episode) {
  engine::PredictInput in;
  in.episode_id = episode;
  // Each variant is a different scene: pseudo-random state and pixels.
  SplitMix64 rng(variant + 1);
  std::vector<float> state(32);
  for (float& x : state) x = static_cast<float>(rng.Next() >> 40) / (1 << 24);
  engine::HostTensor s{engine::DType::kFloat32, {32}, {}};
  s.data.assign(reinterpret_cast<const char*>(state.data()), 32 * 4);
  engine::HostTensor cam{engine::DType::kUInt8, {64, 64, 3}, {}};
  for (int i = 0; i < 64 * 64 * 3; ++i) {
    cam.data.push_back(static_cast<char>(rng.Next() >> 56));
  }
  in.observation.tensors["state"] = std::move(s);
  in.observation.tensors["camera"] = std::move(cam);
  in.options.noise_seed = variant;
  return in;
}

double P50(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Adds `n` random committed entries with the engine's layout.
void Fill(cache::Cache& c, const std::string& ns, const std::string& fp,
          int64_t n) {
  const cache::NamespaceInfo info = *c.GetNamespace(ns);
  SplitMix64 rng(5);
  for (int64_t done = 0; done < n; done += 500) {
    std::vector<cache::StagedEntry> entries;
    for (int64_t i = 0; i < std::min<int64_t>(500, n - done); ++i) {
      cache::StagedEntry e{i, std::vector<float>(info.config.key_dim), {}};
      for (float& x : e.key) x = static_cast<float>(rng.Next() >> 40) - 8e6f;
      e.value.assign(info.config.ValueSize(), 0.1f);
      entries.push_back(std::move(e));
    }
    const std::string ep = absl::StrCat("fill-", done);
    c.OpenEpisode(ns, {ep, "bench", "fill", fp}).IgnoreError();
    c.Stage(ns, fp, {ep, "bench"}, std::move(entries)).IgnoreError();
    c.Commit(ns, cache::CommitRequest{ep, "bench", ep}).IgnoreError();
  }
}

void LatencyRow(engine::PolicyEngine& e, const char* label,
                engine::PredictOptions o, uint64_t variant, int repeats,
                double full_head_us) {
  std::vector<double> enc, proj, look, head, total;
  int nfe = 0;
  for (int i = 0; i < repeats; ++i) {
    engine::PredictInput in = Input(variant, "bench");
    const uint64_t seed = in.options.noise_seed.value_or(0);
    in.options = o;
    in.options.noise_seed = seed;
    auto r = e.PredictSync(std::move(in));
    if (!r.ok()) {
      std::printf("| %s | error: %s |\n", label, r.status().ToString().c_str());
      return;
    }
    enc.push_back(r->timing.encode_us);
    proj.push_back(r->timing.key_projection_us);
    look.push_back(r->timing.lookup_us);
    head.push_back(r->timing.action_head_us);
    total.push_back(r->timing.total_us);
    nfe = r->cache.nfe;
  }
  const double h = P50(head);
  const double with_cache = h + P50(proj) + P50(look);
  const std::string speedup =
      full_head_us > 0 ? absl::StrFormat("%.1fx", full_head_us / with_cache)
                       : "-";
  std::printf("| %s | %d | %.0f | %.0f | %.0f | %.0f | %.0f | %s |\n", label,
              nfe, P50(enc), P50(proj), P50(look), h, P50(total),
              speedup.c_str());
}

void Latency(engine::ModelBackend& model, int repeats) {
  cache::CacheOptions co;
  co.db_path = ":memory:";
  co.sync_full = false;
  auto local = std::move(*cache::OpenLocalCache(co));
  actioncache::cache_grpc::CacheServiceImpl service({});
  service.SetCache(local.get());
  auto runner = std::move(*actioncache::rpc::ServerRunner::Start({}, {&service}));
  runner->SetServing(true);
  actioncache::client::RemoteCacheOptions ro;
  const std::string external = absl::GetFlag(FLAGS_cache_target);
  ro.channel.target =
      external.empty() ? absl::StrCat("127.0.0.1:", runner->port()) : external;
  ro.lookup_timeout = absl::Seconds(1);
  auto remote = actioncache::client::NewRemoteCache(ro);

  engine::EngineOptions eo;
  eo.max_batch = 1;
  eo.max_queue_delay = absl::ZeroDuration();
  eo.prefetch_head = absl::GetFlag(FLAGS_prefetch_head);
  eo.cache_namespace = "bench";
  eo.n_hit_levels = {0, 1};
  eo.capacity = absl::GetFlag(FLAGS_capacity) + 100;
  auto e = std::move(*engine::PolicyEngine::Create(eo, &model, remote.get()));
  // Create the namespace, fill it, then make variant 1 a committed entry.
  e->PredictSync(Input(999, "warm")).IgnoreError();
  cache::Cache& store = external.empty() ? *local : *remote;
  Fill(store, "bench", e->fingerprint(), absl::GetFlag(FLAGS_capacity) - 1);
  e->StartEpisode("target", "", "bench").IgnoreError();
  auto target = e->PredictSync(Input(1, "target"));
  engine::EpisodeEnd end{"target", "", "t", /*success=*/true, {0}};
  auto committed = e->EndEpisode(end);
  if (!target.ok() || !committed.ok()) {
    std::fprintf(stderr, "setting up the hit entry failed: %s / %s\n",
                 target.status().ToString().c_str(),
                 committed.status().ToString().c_str());
  }
  std::printf("\nLatency, one robot, C = %lld entries, d = 500 (p50, us)\n\n",
              static_cast<long long>(store.GetStats("bench")->entries));
  std::printf("| path | NFE | encode | key projection | lookup | action head "
              "| total | head speedup (incl. projection + lookup) |\n"
              "|---|---:|---:|---:|---:|---:|---:|---:|\n");
  engine::PredictOptions bypass;
  bypass.bypass_cache = true;
  std::vector<double> heads;
  for (int i = 0; i < repeats; ++i) {
    engine::PredictInput in = Input(3, "bench");
    in.options.bypass_cache = true;
    heads.push_back(e->PredictSync(std::move(in))->timing.action_head_us);
  }
  const double full = P50(heads);
  LatencyRow(*e, "base, full NFE (no cache)", bypass, 3, repeats, 0);
  engine::PredictOptions miss;
  miss.read_only_cache = true;  // a miss: lookup, no staging growth
  LatencyRow(*e, "ActionCache miss", miss, 4, repeats, 0);
  engine::PredictOptions hit1;
  hit1.n_hit = 1;
  LatencyRow(*e, "ActionCache hit, N_hit = 1", hit1, 1, repeats, full);
  engine::PredictOptions hit0;
  hit0.n_hit = 0;
  LatencyRow(*e, "ActionCache hit, N_hit = 0", hit0, 1, repeats, full);
  // The same namespace through a near cache: the service's replica in
  // this process answers the lookups.
  actioncache::client::NearCacheOptions no;
  no.remote = ro;
  no.ns = "bench";
  auto near_cache = actioncache::client::NewNearCache(no);
  for (int i = 0; i < 2000 && !near_cache->status().synced; ++i) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  {
    auto near = std::move(*engine::PolicyEngine::Create(eo, &model,
                                                        near_cache.get()));
    LatencyRow(*near, "hit, N_hit = 1, near cache", hit1, 1, repeats, full);
    LatencyRow(*near, "hit, N_hit = 0, near cache", hit0, 1, repeats, full);
  }
  near_cache.reset();
  // The same namespace through the embedded library: no RPC on the path.
  if (!external.empty()) return;
  auto embedded =
      std::move(*engine::PolicyEngine::Create(eo, &model, local.get()));
  LatencyRow(*embedded, "hit, N_hit = 1, embedded cache", hit1, 1, repeats,
             full);
  embedded.reset();
  e.reset();
  service.StartDraining();
  runner->Drain();
}

double Throughput(engine::ModelBackend& model, bool batching, int robots,
                  double seconds) {
  engine::EngineOptions eo;
  eo.max_batch = batching ? 64 : 1;
  eo.max_queue_delay = batching ? absl::Milliseconds(2) : absl::ZeroDuration();
  auto e = std::move(*engine::PolicyEngine::Create(eo, &model, nullptr));
  std::atomic<int64_t> done{0};
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  for (int r = 0; r < robots; ++r) {
    threads.emplace_back([&, r] {
      for (uint64_t i = 0; !stop.load(); ++i) {
        const std::string episode = absl::StrCat("robot-", r);
        if (e->PredictSync(Input(r * 1000 + i, episode)).ok()) ++done;
      }
    });
  }
  const absl::Time start = absl::Now();
  std::this_thread::sleep_for(absl::ToChronoSeconds(absl::Seconds(seconds)));
  stop = true;
  for (auto& t : threads) t.join();
  return done.load() / absl::ToDoubleSeconds(absl::Now() - start);
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  actioncache::rpc::TuneServerProcess();  // as policy_server does
  engine::ModelFileOptions to{AC_BENCH_POLICY, "cpu",
                                absl::GetFlag(FLAGS_threads)};
  to.blas_threads = absl::GetFlag(FLAGS_blas_threads);
  auto model = engine::LoadTorchScriptModel(to);
  if (!model.ok()) {
    std::fprintf(stderr, "%s\n", model.status().ToString().c_str());
    return 1;
  }
  Latency(**model, absl::GetFlag(FLAGS_repeats));
  std::printf("\nThroughput, full NFE, Predicts per second\n\n"
              "| robots | batching off | batching on | ratio |\n"
              "|---:|---:|---:|---:|\n");
  for (int robots : {1, 8, 32, 64}) {
    const double off = Throughput(**model, false, robots,
                                  absl::GetFlag(FLAGS_seconds));
    const double on = Throughput(**model, true, robots,
                                 absl::GetFlag(FLAGS_seconds));
    std::printf("| %d | %.1f | %.1f | %.2f |\n", robots, off, on, on / off);
    std::fflush(stdout);
  }
  return 0;
}
