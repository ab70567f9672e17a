// Lookup latency of the cache at C = 3,000 / 10,000 / 30,000, d = 500:
// in-process (the embedded library) and over gRPC on 127.0.0.1 (the
// networked service, served from this process), p50 and p99.
//
//   build/bench/cache_lookup_bench [--queries=3000] [--capacities=3000,10000,30000]
//       [--batch=8]
//
// Half the queries are near an entry (hits, value copied back), half are
// fresh random keys (misses); both scan every entry. With --batch=n each
// timed call is one LookupBatch of n such keys, as a policy server sends
// for a batch of n robots.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "actioncache/common/program_flags.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "actioncache/cache/cache.h"
#include "actioncache/cache_grpc/cache_service_impl.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/rpc/server_runner.h"

ABSL_FLAG(int32_t, queries, 3000, "timed lookups per configuration");
ABSL_FLAG(int32_t, key_dim, 500, "key dimension d");
ABSL_FLAG(std::string, capacities, "3000,10000,30000", "capacities C to run");
ABSL_FLAG(bool, grpc, true, "also measure over gRPC loopback");
ABSL_FLAG(int32_t, gap_us, 0,
          "idle time between lookups, as between a robot's control steps");
ABSL_FLAG(int32_t, batch, 1, "keys per timed call (> 1: one LookupBatch)");

namespace {

namespace cache = actioncache::cache;
using actioncache::SplitMix64;

constexpr char kFp[] = "bench";

std::vector<float> RandomKey(SplitMix64& rng, int d) {
  std::vector<float> k(d);
  for (float& x : k) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return k;
}

struct Percentiles {
  double p50 = 0, p99 = 0, mean = 0;
};

Percentiles Summarise(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  Percentiles p;
  p.p50 = us[us.size() / 2];
  p.p99 = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  for (double x : us) p.mean += x / us.size();
  return p;
}

// Fills namespace `ns` with `c` entries, committed in episodes of 500.
std::vector<std::vector<float>> Fill(cache::Cache& cache, const std::string& ns,
                                     int64_t c, int d, SplitMix64& rng) {
  cache::NamespaceConfig config;
  config.key_space_fingerprint = kFp;
  config.key_dim = d;
  config.value_shape = {50, 6};
  config.capacity = c;
  config.max_episode_entries = 500;
  cache.CreateNamespace(ns, config).IgnoreError();
  std::vector<std::vector<float>> keys;
  for (int64_t i = 0; i < c; i += 500) {
    std::vector<cache::StagedEntry> entries;
    for (int64_t s = 0; s < std::min<int64_t>(500, c - i); ++s) {
      keys.push_back(RandomKey(rng, d));
      entries.push_back({s, keys.back(), std::vector<float>(300, 0.5f)});
    }
    const std::string ep = "fill-" + std::to_string(i);
    cache.OpenEpisode(ns, {ep, "bench", "fill", kFp}).IgnoreError();
    cache.Stage(ns, kFp, {ep, "bench"}, std::move(entries)).IgnoreError();
    cache.Commit(ns, cache::CommitRequest{ep, "bench", ep}).IgnoreError();
  }
  return keys;
}

// The `batch` query keys of call `call`, one after another in one vector;
// the even-numbered keys overall are near a stored key, the odd ones fresh.
std::vector<float> Queries(const std::vector<std::vector<float>>& keys, int d,
                           int call, int batch, SplitMix64& rng) {
  std::vector<float> out;
  for (int b = 0; b < batch; ++b) {
    std::vector<float> q = RandomKey(rng, d);
    if ((call * batch + b) % 2 == 0) {
      const auto& k = keys[rng.Uniform(keys.size())];
      for (int j = 0; j < d; ++j) q[j] = k[j] + 0.01f * q[j];
    }
    out.insert(out.end(), q.begin(), q.end());
  }
  return out;
}

// Hits among the keys of one timed call.
int Call(cache::Cache& cache, const std::string& ns,
         const std::vector<float>& q, int batch) {
  if (batch == 1) {
    auto r = cache.Lookup(ns, kFp, q, {});
    return r.ok() && r->hit;
  }
  auto r = cache.LookupBatch(ns, kFp, q, {});
  if (!r.ok()) return 0;
  return static_cast<int>(std::count_if(
      r->begin(), r->end(), [](const cache::LookupResult& x) { return x.hit; }));
}

Percentiles TimeLookups(cache::Cache& cache, const std::string& ns,
                        const std::vector<std::vector<float>>& keys, int d,
                        int n, SplitMix64& rng, double* hit_rate) {
  std::vector<double> us;
  int hits = 0;
  const int gap_us = absl::GetFlag(FLAGS_gap_us);
  const int batch = std::max(1, absl::GetFlag(FLAGS_batch));
  for (int i = 0; i < n + n / 10; ++i) {
    const std::vector<float> q = Queries(keys, d, i, batch, rng);
    if (gap_us > 0) absl::SleepFor(absl::Microseconds(gap_us));
    const absl::Time start = absl::Now();
    const int h = Call(cache, ns, q, batch);
    const double t = absl::ToDoubleMicroseconds(absl::Now() - start);
    if (i < n / 10) continue;  // warm-up
    us.push_back(t);
    hits += h;
  }
  *hit_rate = static_cast<double>(hits) / (static_cast<double>(n) * batch);
  return Summarise(us);
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Cache lookup latency benchmark", "_bench.cc");
  const int d = absl::GetFlag(FLAGS_key_dim);
  const int n = absl::GetFlag(FLAGS_queries);

  cache::CacheOptions options;
  options.db_path = ":memory:";
  options.sync_full = false;
  auto local = cache::OpenLocalCache(options);
  if (!local.ok()) return 1;

  actioncache::cache_grpc::CacheServiceImpl service({});
  service.SetCache(local->get());
  actioncache::rpc::ServerOptions server_options;
  std::unique_ptr<actioncache::rpc::ServerRunner> runner;
  std::unique_ptr<cache::Cache> remote;
  if (absl::GetFlag(FLAGS_grpc)) {
    runner = std::move(*actioncache::rpc::ServerRunner::Start(server_options,
                                                              {&service}));
    runner->SetServing(true);
    actioncache::client::RemoteCacheOptions ro;
    ro.channel.target = "127.0.0.1:" + std::to_string(runner->port());
    ro.lookup_timeout = absl::Seconds(5);
    remote = actioncache::client::NewRemoteCache(ro);
  }

  std::printf("| mode | C | d | p50 (us) | p99 (us) | mean (us) | hit rate |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  SplitMix64 rng(2024);
  for (absl::string_view c_text :
       absl::StrSplit(absl::GetFlag(FLAGS_capacities), ',')) {
    const int64_t c = std::stoll(std::string(c_text));
    const std::string ns = "bench-" + std::to_string(c);
    const auto keys = Fill(**local, ns, c, d, rng);
    double hit_rate = 0;
    Percentiles p = TimeLookups(**local, ns, keys, d, n, rng, &hit_rate);
    std::printf("| in-process | %lld | %d | %.1f | %.1f | %.1f | %.2f |\n",
                static_cast<long long>(c), d, p.p50, p.p99, p.mean, hit_rate);
    if (remote) {
      p = TimeLookups(*remote, ns, keys, d, n, rng, &hit_rate);
      std::printf("| gRPC loopback | %lld | %d | %.1f | %.1f | %.1f | %.2f |\n",
                  static_cast<long long>(c), d, p.p50, p.p99, p.mean,
                  hit_rate);
    }
    std::fflush(stdout);
  }
  if (remote) {
    // The RPC floor: a small unary call that does no work.
    std::vector<double> us;
    for (int i = 0; i < n; ++i) {
      const absl::Time start = absl::Now();
      remote->GetNamespace("bench-3000").IgnoreError();
      us.push_back(absl::ToDoubleMicroseconds(absl::Now() - start));
    }
    const Percentiles p = Summarise(us);
    std::printf("| gRPC floor (GetNamespace) | - | - | %.1f | %.1f | %.1f | - |\n",
                p.p50, p.p99, p.mean);
  }
  service.StartDraining();
  if (runner) runner->Drain();
  return 0;
}
