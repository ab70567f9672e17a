// Lookup latency of the cache at C = 3,000 / 10,000 / 30,000, d = 500:
// in-process (the embedded library) and over gRPC on 127.0.0.1 (the
// networked service, served from this process), p50 and p99.
//
//   build/bench/cache_lookup_bench [--queries=3000] [--capacities=3000,10000,30000]
//       [--evict_mb=64]
//       [--batch=8] [--index=false] [--clients=8,16,32 --seconds=5]
//
// Half the queries are near an entry (hits, value copied back), half are
// fresh random keys (misses); both scan every entry. With --batch=n each
// timed call is one LookupBatch of n such keys, as a policy server sends
// for a batch of n robots. --index also times the bare FlatIndex with each
// pre-scan and the peers built in (FAISS IndexFlatIP, an Eigen GEMV) on the
// same keys and queries. --clients runs that many
// concurrent gRPC clients (each with its own connection, calls back to
// back, --batch keys per call) against the service at the first capacity
// and reports keys/s with the p50 / p99 of the calls.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <prometheus/registry.h>

#include "absl/flags/flag.h"
#include "actioncache/common/program_flags.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/cache/flat_index.h"
#include "actioncache/cache_grpc/cache_service_impl.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/rpc/process_tuning.h"
#include "actioncache/rpc/server_runner.h"
#include "lookup_load.h"
#ifdef AC_BENCH_FAISS
#include <faiss/IndexFlat.h>
#endif
#ifdef AC_BENCH_EIGEN
#include <Eigen/Dense>
#endif

ABSL_FLAG(int32_t, queries, 3000, "timed lookups per configuration");
ABSL_FLAG(int32_t, key_dim, 500, "key dimension d");
ABSL_FLAG(std::string, capacities, "3000,10000,30000", "capacities C to run");
ABSL_FLAG(bool, grpc, true, "also measure over gRPC loopback");
ABSL_FLAG(int32_t, gap_us, 0,
          "idle time between lookups, as between a robot's control steps");
ABSL_FLAG(int32_t, batch, 1, "keys per timed call (> 1: one LookupBatch)");
ABSL_FLAG(int32_t, evict_mb, 0,
          "before each timed lookup of the cache (not --index), write this "
          "many MiB of other memory, as a policy server's encoder does "
          "just before its lookup, so the keys start out of the CPU caches "
          "(0: they stay warm)");
ABSL_FLAG(bool, index, true,
          "also time the bare index (fp32 / fp16 / int8 pre-scans) and the "
          "peers (FAISS IndexFlatIP, Eigen GEMV) on the same keys");
ABSL_FLAG(std::string, clients, "",
          "concurrent gRPC client counts to run at the first capacity, e.g. "
          "8,16,32 (empty: none)");
ABSL_FLAG(int32_t, seconds, 5, "duration of each --clients run");
ABSL_FLAG(bool, rpc_metrics, true,
          "count and time every RPC, as cache_service --metrics_listen does");
ABSL_FLAG(std::string, client_api, "sync,callback",
          "client APIs of the --clients runs: sync (a thread per client, "
          "blocked in the RemoteCache client), callback (gRPC's callback "
          "API, single keys only: the next call issued from the last one's "
          "completion)");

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
  std::vector<char> other(
      (size_t{1} << 20) *
      static_cast<size_t>(std::max(0, absl::GetFlag(FLAGS_evict_mb))));
  for (int i = 0; i < n + n / 10; ++i) {
    const std::vector<float> q = Queries(keys, d, i, batch, rng);
    if (gap_us > 0) absl::SleepFor(absl::Microseconds(gap_us));
    for (size_t b = 0; b < other.size(); b += 64) ++other[b];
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

// ---- The bare index and its peers on one set of unit keys and queries.

struct IndexData {
  int64_t c = 0;
  int d = 0;
  std::vector<float> keys;     // c x d, unit rows
  std::vector<float> queries;  // n x d, unit rows; even ones near a key
  size_t n() const { return queries.size() / d; }
};

IndexData MakeIndexData(int64_t c, int d, int n, SplitMix64& rng) {
  IndexData data{c, d, {}, {}};
  std::vector<std::vector<float>> keys;
  for (int64_t i = 0; i < c; ++i) {
    keys.push_back(RandomKey(rng, d));
    cache::NormalizeL2(keys.back().data(), d);
    data.keys.insert(data.keys.end(), keys.back().begin(), keys.back().end());
  }
  for (int i = 0; i < n; ++i) {
    std::vector<float> q = Queries(keys, d, i, 1, rng);
    cache::NormalizeL2(q.data(), d);
    data.queries.insert(data.queries.end(), q.begin(), q.end());
  }
  return data;
}

// Times top1(query) -> row over every query (the first tenth is warm-up)
// and counts answers equal to `want` (when given).
template <typename Top1>
Percentiles TimeTop1(const IndexData& data, Top1 top1,
                     std::vector<int64_t>* rows) {
  std::vector<double> us;
  const size_t n = data.n();
  rows->assign(n, -1);
  for (size_t i = 0; i < n + n / 10; ++i) {
    const size_t k = i % n;
    const absl::Time start = absl::Now();
    (*rows)[k] = top1(&data.queries[k * data.d]);
    const double t = absl::ToDoubleMicroseconds(absl::Now() - start);
    if (i >= n / 10) us.push_back(t);
  }
  return Summarise(us);
}

void PrintIndexRow(const char* name, int64_t c, size_t key_bytes,
                   const Percentiles& p, const std::vector<int64_t>& rows,
                   const std::vector<int64_t>& want) {
  size_t same = 0;
  for (size_t i = 0; i < rows.size(); ++i) same += rows[i] == want[i];
  std::printf("| %s | %lld | %zu | %.1f | %.1f | %.1f | %zu / %zu |\n", name,
              static_cast<long long>(c), key_bytes, p.p50, p.p99, p.mean,
              same, rows.size());
}

// Our index with one pre-scan; rows are slots (= insertion order here).
Percentiles TimeFlatIndex(const IndexData& data, cache::FlatIndex::PreScan p,
                          std::vector<int64_t>* rows, size_t* key_bytes) {
  cache::FlatIndex index(data.d, 300, p);
  if (index.prescan() != p) return {};
  const std::vector<float> value(300, 0.5f);
  index.Reserve(data.c);
  for (int64_t i = 0; i < data.c; ++i) {
    index.Add(i, &data.keys[i * data.d], value.data());
  }
  *key_bytes = index.BytesPerEntry() - sizeof(float) * 300;
  return TimeTop1(data, [&](const float* q) {
    return static_cast<int64_t>(index.TopOne(q)->slot);
  }, rows);
}

#ifdef AC_BENCH_FAISS
void FaissRow(const IndexData& data, const std::vector<int64_t>& want) {
  faiss::IndexFlatIP index(data.d);
  index.add(data.c, data.keys.data());
  std::vector<int64_t> rows;
  const Percentiles p = TimeTop1(data, [&](const float* q) {
    float dist = 0;
    faiss::Index::idx_t label = -1;
    index.search(1, q, 1, &dist, &label);
    return static_cast<int64_t>(label);
  }, &rows);
  PrintIndexRow("FAISS IndexFlatIP", data.c, sizeof(float) * data.d, p, rows,
                want);
}
#endif

#ifdef AC_BENCH_EIGEN
void EigenRow(const IndexData& data, const std::vector<int64_t>& want) {
  using RowMajor =
      Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMajor keys = Eigen::Map<const RowMajor>(data.keys.data(), data.c,
                                                   data.d);
  Eigen::VectorXf scores(data.c);
  std::vector<int64_t> rows;
  const Percentiles p = TimeTop1(data, [&](const float* q) {
    scores.noalias() = keys * Eigen::Map<const Eigen::VectorXf>(q, data.d);
    Eigen::Index best = 0;
    scores.maxCoeff(&best);
    return static_cast<int64_t>(best);
  }, &rows);
  PrintIndexRow("Eigen GEMV + argmax", data.c, sizeof(float) * data.d, p,
                rows, want);
}
#endif

// The pre-scans and the peers at capacity c; "same" counts answers equal
// to the plain fp32 scan's.
void IndexRows(int64_t c, int d, int n, SplitMix64& rng) {
  const IndexData data = MakeIndexData(c, d, n, rng);
  using P = cache::FlatIndex::PreScan;
  std::vector<int64_t> want, rows;
  size_t bytes = 0;
  Percentiles p = TimeFlatIndex(data, P::kNone, &want, &bytes);
  PrintIndexRow("FlatIndex, fp32 scan", c, bytes, p, want, want);
  for (auto [prescan, name] :
       {std::pair{P::kHalf, "FlatIndex, fp16 pre-scan"},
        std::pair{P::kInt8, "FlatIndex, int8 pre-scan"}}) {
    p = TimeFlatIndex(data, prescan, &rows, &bytes);
    if (!rows.empty()) PrintIndexRow(name, c, bytes, p, rows, want);
  }
#ifdef AC_BENCH_FAISS
  FaissRow(data, want);
#endif
#ifdef AC_BENCH_EIGEN
  EigenRow(data, want);
#endif
  std::fflush(stdout);
}

// ---- Concurrent clients against the gRPC service.

void ClientRows(int port, const std::string& ns, int64_t c,
                const std::vector<std::vector<float>>& keys, int d) {
  namespace b = actioncache::bench;
  b::LoadOptions o;
  o.port = port;
  o.ns = ns;
  o.fingerprint = kFp;
  o.key_dim = d;
  o.duration = absl::Seconds(absl::GetFlag(FLAGS_seconds));
  const int batch = std::max(1, absl::GetFlag(FLAGS_batch));
  SplitMix64 rng(7000);
  for (int i = 0; i < 256; ++i) o.calls.push_back(Queries(keys, d, i, batch, rng));
  std::printf("\n| client API | clients | keys per call | C | keys/s | p50 (us) "
              "| p99 (us) | CPU per call (us) | errors |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (absl::string_view api :
       absl::StrSplit(absl::GetFlag(FLAGS_client_api), ',')) {
    o.api = api == "callback" ? b::ClientApi::kCallback : b::ClientApi::kSync;
    if (o.api == b::ClientApi::kCallback && batch > 1) continue;
    for (absl::string_view text :
         absl::StrSplit(absl::GetFlag(FLAGS_clients), ',')) {
      o.clients = std::stoi(std::string(text));
      const b::LoadResult r = b::RunLookupLoad(o);
      const double calls = static_cast<double>(r.latency_us.size());
      const Percentiles p = Summarise(r.latency_us);
      std::printf("| %s | %d | %d | %lld | %.0f | %.1f | %.1f | %.1f | %lld |\n",
                  std::string(api).c_str(), o.clients, batch,
                  static_cast<long long>(c),
                  calls * batch / absl::ToDoubleSeconds(o.duration), p.p50,
                  p.p99, r.process_cpu_s * 1e6 / calls,
                  static_cast<long long>(r.errors));
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Cache lookup latency benchmark", {"_bench.cc"});
  actioncache::rpc::TuneServerProcess();  // as cache_service does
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
  // RPC metrics on, as cache_service runs with --metrics_listen.
  prometheus::Registry registry;
  if (absl::GetFlag(FLAGS_rpc_metrics)) server_options.metrics = &registry;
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
  std::vector<std::vector<float>> first_keys;
  std::string first_ns;
  int64_t first_c = 0;
  for (absl::string_view c_text :
       absl::StrSplit(absl::GetFlag(FLAGS_capacities), ',')) {
    const int64_t c = std::stoll(std::string(c_text));
    const std::string ns = "bench-" + std::to_string(c);
    const auto keys = Fill(**local, ns, c, d, rng);
    if (first_ns.empty()) {
      first_keys = keys;
      first_ns = ns;
      first_c = c;
    }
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
  if (absl::GetFlag(FLAGS_index)) {
    std::printf("\n| index | C | bytes / entry, less the value | p50 (us) | "
                "p99 (us) | mean (us) | same top-1 as fp32 |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
    for (absl::string_view c_text :
         absl::StrSplit(absl::GetFlag(FLAGS_capacities), ',')) {
      IndexRows(std::stoll(std::string(c_text)), d, n, rng);
    }
  }
  if (runner && !absl::GetFlag(FLAGS_clients).empty()) {
    ClientRows(runner->port(), first_ns, first_c, first_keys, d);
  }
  service.StartDraining();
  if (runner) runner->Drain();
  return 0;
}
