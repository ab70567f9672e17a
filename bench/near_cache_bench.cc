// The near cache (client/near_cache.h) against a cache service on
// 127.0.0.1 (served from this process): how long a commit takes, from its
// acknowledgement, to become visible in every replica (p50, p99) with 2
// and 4 replicas; and a lookup's cost through a replica, over gRPC and in
// the service's own process, at C = 3,000, d = 500.
//
//   build/bench/near_cache_bench [--replicas=2,4] [--commits=200]
//       [--capacity=3000] [--lookups=3000]
//
// Each replica is watched by a thread of its own that looks the new key
// up (read-only) every 20 us until it hits, so a visibility figure
// includes up to one such lookup of delay.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/cache_grpc/cache_service_impl.h"
#include "actioncache/client/near_cache.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/rpc/process_tuning.h"
#include "actioncache/rpc/server_runner.h"

ABSL_FLAG(std::string, replicas, "2,4", "replica counts to measure");
ABSL_FLAG(int32_t, commits, 200, "timed commits per replica count");
ABSL_FLAG(int64_t, capacity, 3000, "entries in the namespace (C)");
ABSL_FLAG(int32_t, key_dim, 500, "key dimension d");
ABSL_FLAG(int32_t, lookups, 3000, "timed lookups per mode");

namespace {

namespace cache = actioncache::cache;
namespace client = actioncache::client;
using actioncache::SplitMix64;

constexpr char kNs[] = "near-bench";
constexpr char kFp[] = "bench";

std::vector<float> RandomKey(SplitMix64& rng, int d) {
  std::vector<float> k(d);
  for (float& x : k) x = static_cast<float>(rng.Next() >> 40) / (1 << 24) - 0.5f;
  return k;
}

std::pair<double, double> P50P99(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2], us[std::min(us.size() - 1, us.size() * 99 / 100)]};
}

// One committed episode of `keys`; false if any call failed.
bool CommitKeys(cache::Cache& c, const std::string& episode,
                const std::vector<std::vector<float>>& keys) {
  std::vector<cache::StagedEntry> entries;
  for (size_t s = 0; s < keys.size(); ++s) {
    entries.push_back({static_cast<int64_t>(s), keys[s],
                       std::vector<float>(300, 0.5f)});
  }
  return c.OpenEpisode(kNs, {episode, "bench", "bench", kFp}).ok() &&
         c.Stage(kNs, kFp, {episode, "bench"}, std::move(entries)).ok() &&
         c.Commit(kNs, cache::CommitRequest{episode, "bench", episode}).ok();
}

bool Visible(cache::Cache& c, const std::vector<float>& key) {
  cache::LookupOptions o;
  o.read_only = true;
  o.t_hit = 0.9999f;
  o.with_value = false;
  auto r = c.Lookup(kNs, kFp, key, o);
  return r.ok() && r->hit;
}

// Microseconds from each commit's acknowledgement to its key's visibility
// in every one of `k` replicas, one sample per replica and commit.
std::vector<double> Visibility(cache::Cache& central, const std::string& target,
                               int k, int commits, int d, SplitMix64& rng) {
  std::vector<std::unique_ptr<client::NearCache>> replicas;
  for (int i = 0; i < k; ++i) {
    client::NearCacheOptions o;
    o.remote.channel.target = target;
    o.ns = kNs;
    replicas.push_back(client::NewNearCache(o));
  }
  for (auto& r : replicas) {
    while (!r->status().synced) absl::SleepFor(absl::Milliseconds(5));
  }
  std::vector<double> us;
  for (int i = 0; i < commits; ++i) {
    const std::vector<float> key = RandomKey(rng, d);
    CommitKeys(central, "vis-" + std::to_string(k) + "-" + std::to_string(i), {key});
    const absl::Time acked = absl::Now();
    std::vector<std::thread> watchers;
    std::vector<double> seen(k);
    for (int r = 0; r < k; ++r) {
      watchers.emplace_back([&, r] {
        const absl::Time give_up = acked + absl::Seconds(5);
        while (!Visible(*replicas[r], key) && absl::Now() < give_up) {
          absl::SleepFor(absl::Microseconds(20));
        }
        seen[r] = absl::ToDoubleMicroseconds(absl::Now() - acked);
      });
    }
    for (auto& t : watchers) t.join();
    us.insert(us.end(), seen.begin(), seen.end());
  }
  return us;
}

std::vector<double> TimeLookups(cache::Cache& c,
                                const std::vector<std::vector<float>>& keys,
                                int n, SplitMix64& rng) {
  std::vector<double> us;
  for (int i = 0; i < n; ++i) {
    std::vector<float> q = keys[rng.Uniform(keys.size())];
    for (float& x : q) x += 0.001f * static_cast<float>(rng.Uniform(100));
    const absl::Time start = absl::Now();
    c.Lookup(kNs, kFp, q, {}).IgnoreError();
    us.push_back(absl::ToDoubleMicroseconds(absl::Now() - start));
  }
  return us;
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(argc, argv, "Near cache benchmark",
                                 {"_bench.cc"});
  actioncache::rpc::TuneServerProcess();  // as the servers do
  const int d = absl::GetFlag(FLAGS_key_dim);
  cache::CacheOptions options;
  options.db_path = ":memory:";
  options.sync_full = false;
  auto local = cache::OpenLocalCache(options);
  if (!local.ok()) return 1;
  actioncache::cache_grpc::CacheServiceImpl service({});
  service.SetCache(local->get());
  auto runner =
      actioncache::rpc::ServerRunner::Start(actioncache::rpc::ServerOptions{},
                                            {&service});
  if (!runner.ok()) return 1;
  (*runner)->SetServing(true);
  const std::string target = "127.0.0.1:" + std::to_string((*runner)->port());
  client::RemoteCacheOptions ro;
  ro.channel.target = target;
  ro.lookup_timeout = absl::Seconds(5);
  std::unique_ptr<cache::Cache> remote = client::NewRemoteCache(ro);

  cache::NamespaceConfig config;
  config.key_space_fingerprint = kFp;
  config.key_dim = d;
  config.value_shape = {50, 6};
  config.capacity = absl::GetFlag(FLAGS_capacity) + 100'000;  // no evictions
  config.max_episode_entries = 500;
  if (!(*local)->CreateNamespace(kNs, config).ok()) return 1;
  SplitMix64 rng(7);
  std::vector<std::vector<float>> keys;
  for (int64_t i = 0; i < absl::GetFlag(FLAGS_capacity); i += 500) {
    std::vector<std::vector<float>> part;
    for (int s = 0; s < 500; ++s) part.push_back(RandomKey(rng, d));
    CommitKeys(**local, "fill-" + std::to_string(i), part);
    keys.insert(keys.end(), part.begin(), part.end());
  }

  std::printf("| replicas | commits | visible after ack, p50 (us) | p99 (us) |\n");
  std::printf("|---:|---:|---:|---:|\n");
  for (absl::string_view k : absl::StrSplit(absl::GetFlag(FLAGS_replicas), ',')) {
    const int replicas = std::stoi(std::string(k));
    const auto [p50, p99] = P50P99(Visibility(
        *remote, target, replicas, absl::GetFlag(FLAGS_commits), d, rng));
    std::printf("| %d | %d | %.0f | %.0f |\n", replicas,
                absl::GetFlag(FLAGS_commits), p50, p99);
    std::fflush(stdout);
  }

  client::NearCacheOptions no;
  no.remote.channel.target = target;
  no.ns = kNs;
  std::unique_ptr<client::NearCache> near = client::NewNearCache(no);
  while (!near->status().synced) absl::SleepFor(absl::Milliseconds(5));
  const int n = absl::GetFlag(FLAGS_lookups);
  std::printf("\n| lookup, C = %zu, d = %d | p50 (us) | p99 (us) |\n",
              keys.size(), d);
  std::printf("|---|---:|---:|\n");
  const std::pair<const char*, cache::Cache*> modes[] = {
      {"near cache (in the policy server)", near.get()},
      {"remote (gRPC loopback)", remote.get()},
      {"in the service's process", local->get()}};
  for (const auto& [name, c] : modes) {
    const auto [p50, p99] = P50P99(TimeLookups(*c, keys, n, rng));
    std::printf("| %s | %.1f | %.1f |\n", name, p50, p99);
  }
  near.reset();
  service.StartDraining();
  (*runner)->Drain();
  return 0;
}
