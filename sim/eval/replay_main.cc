// trace_replay: compares replacement policies and T_hit offline on a
// trace recorded by cache_service --trace_out.
//   build/sim/eval/trace_replay --trace=cache.trace --namespace=pi05
//       --capacity=100 --t_hit=0.85,0.9 --policies=lru,belady --csv=out.csv
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/eval/trace_file.h"
#include "actioncache/eval/trace_replay.h"

ABSL_FLAG(std::string, trace, "", "trace file (cache_service --trace_out)");
ABSL_FLAG(std::string, namespace, "", "namespace of the trace to replay");
ABSL_FLAG(int64_t, capacity, 100, "cache capacity C");
ABSL_FLAG(std::string, t_hit, "0.80,0.85,0.90,0.95", "T_hit values, comma list");
ABSL_FLAG(std::string, policies, "lru,lfu,fifo,random,belady",
          "replacement policies: lru, lfu, fifo, random, belady");
ABSL_FLAG(uint64_t, seed, 0, "random policy's seed");
ABSL_FLAG(std::string, csv, "", "if set, write one row per policy and T_hit");

namespace {

namespace eval = actioncache::eval;
namespace cache = actioncache::cache;

struct Row {
  std::string policy;
  float t_hit = 0;
  eval::ReplayResult result;
};

// nullopt is Belady (approximate MIN).
using Policy = std::optional<cache::PolicyKind>;

absl::StatusOr<std::vector<std::pair<std::string, Policy>>> ParsePolicies(
    const std::string& list) {
  std::vector<std::pair<std::string, Policy>> out;
  for (absl::string_view name : absl::StrSplit(list, ',', absl::SkipEmpty())) {
    if (name == "belady") {
      out.emplace_back(std::string(name), std::nullopt);
      continue;
    }
    absl::StatusOr<cache::PolicyKind> kind = cache::ParsePolicyName(name);
    if (!kind.ok()) return kind.status();
    out.emplace_back(std::string(name), *kind);
  }
  if (out.empty()) return absl::InvalidArgumentError("--policies is empty");
  return out;
}

absl::StatusOr<std::vector<float>> ParseThresholds(const std::string& list) {
  std::vector<float> out;
  for (absl::string_view s : absl::StrSplit(list, ',', absl::SkipEmpty())) {
    float t = 0;
    if (!absl::SimpleAtof(s, &t) || !(t > 0 && t <= 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("T_hit '", s, "' is not in (0, 1]"));
    }
    out.push_back(t);
  }
  if (out.empty()) return absl::InvalidArgumentError("--t_hit is empty");
  return out;
}

std::vector<Row> ReplayAll(const std::vector<eval::TraceEvent>& events,
                           const std::vector<std::pair<std::string, Policy>>& policies,
                           const std::vector<float>& t_hits) {
  const int key_dim = static_cast<int>(events[0].keys[0].size());
  std::vector<Row> rows;
  for (const auto& [name, policy] : policies) {
    for (float t_hit : t_hits) {
      eval::ReplayOptions o;
      o.capacity = absl::GetFlag(FLAGS_capacity);
      o.t_hit = t_hit;
      o.policy = policy;
      o.seed = absl::GetFlag(FLAGS_seed);
      rows.push_back({name, t_hit, eval::Replay(events, key_dim, o)});
    }
  }
  return rows;
}

void PrintTable(const std::vector<Row>& rows, int64_t capacity) {
  std::cout << "| policy | C | T_hit | lookups | hits | hit rate | "
               "mean hit sim |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const Row& r : rows) {
    std::cout << absl::StrFormat("| %s | %d | %.2f | %d | %d | %.1f%% | %.3f |\n",
                                 r.policy, capacity, r.t_hit, r.result.lookups,
                                 r.result.hits, 100 * r.result.hit_rate(),
                                 r.result.mean_hit_similarity());
  }
}

bool WriteCsv(const std::string& path, const std::vector<Row>& rows,
              int64_t capacity) {
  std::ofstream out(path);
  out << "policy,capacity,t_hit,lookups,hits,hit_rate,mean_hit_similarity\n";
  for (const Row& r : rows) {
    out << absl::StrFormat("%s,%d,%.4f,%d,%d,%.6f,%.6f\n", r.policy, capacity,
                           r.t_hit, r.result.lookups, r.result.hits,
                           r.result.hit_rate(), r.result.mean_hit_similarity());
  }
  return static_cast<bool>(out.flush());
}

int Run() {
  const std::string trace = absl::GetFlag(FLAGS_trace);
  const std::string ns = absl::GetFlag(FLAGS_namespace);
  const int64_t capacity = absl::GetFlag(FLAGS_capacity);
  if (trace.empty() || ns.empty() || capacity < 1) {
    std::cerr << "--trace and --namespace are required; --capacity >= 1\n";
    return 2;
  }
  auto policies = ParsePolicies(absl::GetFlag(FLAGS_policies));
  auto t_hits = ParseThresholds(absl::GetFlag(FLAGS_t_hit));
  if (!policies.ok() || !t_hits.ok()) {
    std::cerr << (policies.ok() ? t_hits.status() : policies.status()) << "\n";
    return 2;
  }
  auto events = eval::LoadTrace(trace, ns);
  if (!events.ok() || events->empty()) {
    std::cerr << (events.ok() ? absl::StrCat("namespace '", ns, "' has no "
                                             "lookups or commits in ", trace)
                              : events.status().ToString())
              << "\n";
    return 1;
  }
  const std::vector<Row> rows = ReplayAll(*events, *policies, *t_hits);
  PrintTable(rows, capacity);
  const std::string csv = absl::GetFlag(FLAGS_csv);
  if (!csv.empty() && !WriteCsv(csv, rows, capacity)) {
    std::cerr << "cannot write " << csv << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Replays a recorded cache trace across replacement policies and T_hit.\n"
      "Usage: trace_replay --trace=cache.trace --namespace=pi05 --capacity=100");
  return Run();
}
