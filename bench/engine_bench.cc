// Predict through the engine alone (no gRPC; builds against any LibTorch,
// CUDA included) on any model file, with the embedded cache in memory:
//  1. one robot, p50 per stage: full NFE (cache bypassed), a miss, hits
//     at N_hit = 1 and 0, with the whole call's speedup beside the action
//     head's;
//  2. B robots at once (--batches), all misses then all hits: p50 of a
//     call and Predicts per second.
// Observations are drawn from the model's spec: random pixels, states
// uniform in [-0.5, 0.5], token inputs of ids in [1, 33) with half the
// mask set, one of a few instructions.
//
//   build/bench/engine_bench --model=build/tests/models/reference_vla.pt
//       [--device=cuda:0] [--threads=2] [--repeats=30] [--batches=1,8,32]
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/synchronization/blocking_counter.h"
#include "absl/time/clock.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/engine/policy_engine.h"
#include "actioncache/engine/model_file.h"

ABSL_FLAG(std::string, model, "", "model file (required)");
ABSL_FLAG(std::string, device, "cpu", "cpu or cuda:N");
ABSL_FLAG(int32_t, threads, 1, "LibTorch intra-op threads");
ABSL_FLAG(int32_t, repeats, 30, "Predicts per row");
ABSL_FLAG(bool, jit_profiling, false,
          "TorchScript's profiling graph executor instead of the legacy one");
ABSL_FLAG(std::string, batches, "1,8,32", "robots at once, for part 2");
ABSL_FLAG(int32_t, key_dim, 500, "d");
ABSL_FLAG(double, density, 0.01, "p");

namespace {

namespace engine = actioncache::engine;
namespace cache = actioncache::cache;
using actioncache::SplitMix64;

const char* const kInstructions[] = {"press the red button", "open the drawer",
                                     "pick up the green block"};

engine::Observation Scene(const engine::ModelInfo& info, uint64_t variant) {
  SplitMix64 rng(variant * 7919 + 1);
  engine::Observation o;
  for (const engine::TensorSpec& spec : info.observation_spec) {
    engine::HostTensor t{spec.dtype, spec.shape, {}};
    size_t n = 1;
    for (int64_t d : spec.shape) n *= d;
    if (spec.dtype == engine::DType::kUInt8) {
      for (size_t i = 0; i < n; ++i) t.data.push_back(char(rng.Next() >> 56));
    } else if (spec.dtype == engine::DType::kInt64) {  // token ids in [1, 33)
      std::vector<int64_t> ids(n);
      for (int64_t& id : ids) id = 1 + static_cast<int64_t>(rng.Uniform(32));
      t.data.assign(reinterpret_cast<const char*>(ids.data()), n * 8);
    } else if (spec.dtype == engine::DType::kBool) {  // the first half set
      for (size_t i = 0; i < n; ++i) t.data.push_back(i < (n + 1) / 2);
    } else {  // float32 (other dtypes get zeros)
      std::vector<float> v(n);
      for (float& x : v) x = float(rng.Next() >> 40) / (1 << 24) - 0.5f;
      t.data.assign(n * engine::DTypeSize(spec.dtype), '\0');
      if (spec.dtype == engine::DType::kFloat32) {
        std::memcpy(t.data.data(), v.data(), n * 4);
      }
    }
    o.tensors[spec.name] = std::move(t);
  }
  o.instruction = kInstructions[variant % 3];
  return o;
}

engine::PredictInput Input(const engine::ModelInfo& info, uint64_t variant,
                           engine::PredictOptions options) {
  engine::PredictInput in;
  in.episode_id = absl::StrCat("scene-", variant);
  in.robot_id = "bench";
  in.observation = Scene(info, variant);
  in.options = options;
  in.options.noise_seed = variant;
  return in;
}

double P50(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Row {
  double encode = 0, projection = 0, lookup = 0, head = 0, total = 0;
  int nfe = 0;
};

Row Measure(engine::PolicyEngine& e, const engine::ModelInfo& info,
            engine::PredictOptions o, uint64_t variant, int repeats) {
  std::vector<double> enc, proj, look, head, total;
  Row row;
  for (int i = 0; i < repeats; ++i) {
    auto r = e.PredictSync(Input(info, variant, o));
    if (!r.ok()) {
      std::fprintf(stderr, "Predict: %s\n", r.status().ToString().c_str());
      return row;
    }
    enc.push_back(r->timing.encode_us);
    proj.push_back(r->timing.key_projection_us);
    look.push_back(r->timing.lookup_us);
    head.push_back(r->timing.action_head_us);
    total.push_back(r->timing.total_us);
    row.nfe = r->cache.nfe;
  }
  return {P50(enc), P50(proj), P50(look), P50(head), P50(total), row.nfe};
}

// Commits one entry for each of the scenes [first, first + n).
void Commit(engine::PolicyEngine& e, const engine::ModelInfo& info,
            uint64_t first, int n) {
  for (uint64_t v = first; v < first + n; ++v) {
    const std::string ep = absl::StrCat("scene-", v);
    e.StartEpisode(ep, "bench", "bench").IgnoreError();
    auto r = e.PredictSync(Input(info, v, {}));
    auto end = e.EndEpisode({ep, "bench", ep, true, {0}});
    if (!r.ok() || !end.ok()) {
      std::fprintf(stderr, "commit of scene %llu failed\n",
                   static_cast<unsigned long long>(v));
    }
  }
}

void OneRobot(engine::PolicyEngine& e, const engine::ModelInfo& info,
              int repeats) {
  Commit(e, info, 1, 1);
  engine::PredictOptions bypass, miss, hit1, hit0;
  bypass.bypass_cache = true;
  miss.read_only_cache = true;
  hit1.n_hit = 1;
  hit0.n_hit = 0;
  const Row full = Measure(e, info, bypass, 3, repeats);
  const Row rows[] = {full, Measure(e, info, miss, 4, repeats),
                      Measure(e, info, hit1, 1, repeats),
                      Measure(e, info, hit0, 1, repeats)};
  const char* labels[] = {"full NFE (no cache)", "miss", "hit, N_hit = 1",
                          "hit, N_hit = 0"};
  std::printf("\nOne robot (p50, us)\n\n| path | NFE | encode | key "
              "projection | lookup | action head | total | head speedup | "
              "whole-call speedup |\n|---|---:|---:|---:|---:|---:|---:|---:|"
              "---:|\n");
  for (int i = 0; i < 4; ++i) {
    const Row& r = rows[i];
    const double head_path = r.head + r.projection + r.lookup;
    std::printf("| %s | %d | %.0f | %.0f | %.0f | %.0f | %.0f | %s | %s |\n",
                labels[i], r.nfe, r.encode, r.projection, r.lookup, r.head,
                r.total,
                i >= 2 ? absl::StrFormat("%.1fx", full.head / head_path).c_str()
                       : "-",
                i >= 2 ? absl::StrFormat("%.2fx", full.total / r.total).c_str()
                       : "-");
  }
}

// `robots` Predicts at once, `repeats` rounds; p50 of a call, calls/s.
std::pair<double, double> Crowd(engine::PolicyEngine& e,
                                const engine::ModelInfo& info, int robots,
                                uint64_t first, engine::PredictOptions o,
                                int repeats) {
  std::vector<double> totals;
  absl::Mutex mu;
  const absl::Time start = absl::Now();
  for (int round = 0; round < repeats; ++round) {
    absl::BlockingCounter left(robots);
    for (int r = 0; r < robots; ++r) {
      e.Predict(Input(info, first + r, o), [&](auto out) {
        if (out.ok()) {
          absl::MutexLock lock(&mu);
          totals.push_back(out->timing.total_us);
        }
        left.DecrementCount();
      });
    }
    left.Wait();
  }
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);
  return {P50(totals), robots * repeats / seconds};
}

void Robots(engine::ModelBackend& model, cache::Cache* store, int repeats) {
  std::printf("\nRobots at once (p50 of a call in us, Predicts/s)\n\n| B | "
              "misses p50 | misses/s | hits (N_hit = 1) p50 | hits/s |\n"
              "|---:|---:|---:|---:|---:|\n");
  for (absl::string_view b : absl::StrSplit(absl::GetFlag(FLAGS_batches), ',')) {
    int robots = 0;
    if (!absl::SimpleAtoi(b, &robots) || robots < 1) continue;
    engine::EngineOptions eo;
    eo.max_batch = robots;
    eo.max_queue_delay = absl::Milliseconds(5);
    eo.cache_namespace = absl::StrCat("crowd-", robots);
    eo.key_dim = absl::GetFlag(FLAGS_key_dim);
    eo.density = absl::GetFlag(FLAGS_density);
    auto e = std::move(*engine::PolicyEngine::Create(eo, &model, store));
    const engine::ModelInfo& info = model.info();
    Commit(*e, info, 100, robots);
    engine::PredictOptions miss, hit;
    miss.read_only_cache = true;
    const auto misses = Crowd(*e, info, robots, 1000, miss, repeats);
    const auto hits = Crowd(*e, info, robots, 100, hit, repeats);
    std::printf("| %d | %.0f | %.0f | %.0f | %.0f |\n", robots, misses.first,
                misses.second, hits.first, hits.second);
  }
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  engine::ModelFileOptions to{absl::GetFlag(FLAGS_model),
                                absl::GetFlag(FLAGS_device),
                                absl::GetFlag(FLAGS_threads)};
  to.jit_profiling = absl::GetFlag(FLAGS_jit_profiling);
  const absl::Time t0 = absl::Now();
  auto model = engine::LoadModelFile(to);
  if (!model.ok()) {
    std::fprintf(stderr, "%s\n", model.status().ToString().c_str());
    return 1;
  }
  const engine::ModelInfo& info = (*model)->info();
  std::printf("model %s on %s: H = %d, A = %d (robot %d), N = %d, D = %lld, "
              "prompt %d tokens; loaded and warmed up in %.2f s\n",
              info.model_name.c_str(), info.device.c_str(),
              info.action_horizon, info.action_dim, info.robot_action_dim(),
              info.num_steps, static_cast<long long>(info.key_source_dim),
              info.prompt_length, absl::ToDoubleSeconds(absl::Now() - t0));
  if (!info.key_ignores.empty()) {
    std::printf("the key ignores %s\n",
                absl::StrJoin(info.key_ignores, ", ").c_str());
  }
  cache::CacheOptions co;
  co.db_path = ":memory:";
  co.sync_full = false;
  auto store = cache::OpenLocalCache(co);
  if (!store.ok()) return 1;
  engine::EngineOptions eo;
  eo.max_batch = 1;
  eo.max_queue_delay = absl::ZeroDuration();
  eo.cache_namespace = "one";
  eo.n_hit_levels = {0, 1};
  eo.key_dim = absl::GetFlag(FLAGS_key_dim);
  eo.density = absl::GetFlag(FLAGS_density);
  auto e = engine::PolicyEngine::Create(eo, model->get(), store->get());
  if (!e.ok()) {
    std::fprintf(stderr, "%s\n", e.status().ToString().c_str());
    return 1;
  }
  // The warm-up ran each method twice: a robot's first call is not slow.
  engine::PredictOptions bypass;
  bypass.bypass_cache = true;
  auto first = (*e)->PredictSync(Input(info, 77, bypass));
  if (first.ok()) {
    std::printf("first Predict after load: encode %lld us, total %lld us\n",
                static_cast<long long>(first->timing.encode_us),
                static_cast<long long>(first->timing.total_us));
  }
  const int repeats = absl::GetFlag(FLAGS_repeats);
  OneRobot(**e, info, repeats);
  e->reset();
  Robots(**model, store->get(), std::max(3, repeats / 5));
  return 0;
}
