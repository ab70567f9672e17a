// actioncache_cli: manual calls and stats against a cache_service.
//   actioncache_cli --target=127.0.0.1:50052 ns-list
//   actioncache_cli stats pi05
//   actioncache_cli session --session_episodes=60
#include <iostream>
#include <set>

#include "absl/flags/flag.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/common/status_macros.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/strip.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "actioncache/client/channel.h"
#include "actioncache/client/remote_cache.h"
#include "cache_session.h"
#include "cli_commands.h"
#include "provenance_commands.h"
#include "policy_commands.h"

ABSL_FLAG(std::string, target, "127.0.0.1:50052", "cache_service host:port");
ABSL_FLAG(std::string, policy_target, "127.0.0.1:50051",
          "policy_server host:port (policy verbs)");
ABSL_FLAG(uint64_t, seed, 1,
          "predict, lookup, stage: seed of the synthetic inputs");
ABSL_FLAG(int64_t, timeout_ms, 5000, "deadline of each call");
ABSL_FLAG(std::string, tls_ca, "",
          "TLS: PEM file of the CA of the server's certificate (both targets)");
ABSL_FLAG(std::string, tls_cert, "",
          "mutual TLS (with --tls_ca): PEM file of this client's certificate");
ABSL_FLAG(std::string, tls_key, "", "mutual TLS: PEM file of its key");
ABSL_FLAG(std::string, tls_server_name, "",
          "name the server's certificate carries, if not the target's host");
ABSL_FLAG(std::string, bearer_token_file, "",
          "file holding the bearer token to send with every call");
ABSL_FLAG(std::string, episode, "", "purge: the episode whose entries go");
ABSL_FLAG(std::string, committed_after, "",
          "purge: entries committed at or after this time (Unix seconds or "
          "RFC 3339)");
ABSL_FLAG(std::string, committed_before, "",
          "purge: entries committed before this time");
ABSL_FLAG(std::string, robot, "",
          "episode-open, stage, commit, abort, predict: the robot the "
          "episode is for; purge: the robot whose entries go");
ABSL_FLAG(int64_t, wait_ms, 10000, "health: how long to wait for SERVING");
ABSL_FLAG(std::string, fingerprint, "", "ns-create: key-space fingerprint");
ABSL_FLAG(int32_t, key_dim, 500, "ns-create: key dimension d");
ABSL_FLAG(std::string, value_shape, "50,6", "ns-create: chunk shape H,A");
ABSL_FLAG(std::string, tau_levels, "0.9", "ns-create: comma-separated taus");
ABSL_FLAG(int64_t, capacity, 3000, "ns-create / ns-update (when given): capacity C in entries");
ABSL_FLAG(std::string, policy, "lru", "ns-create: lru, lfu, fifo or random");
ABSL_FLAG(float, t_hit, 0.85f, "ns-create / ns-update (when given): default T_hit");
ABSL_FLAG(bool, read_only, false, "ns-create / ns-update (when given): read-only");
ABSL_FLAG(std::string, session_namespace, "session", "session: namespace");
ABSL_FLAG(int32_t, session_episodes, 60, "session: episodes to run");
ABSL_FLAG(int32_t, session_steps, 20, "session: steps per episode");
ABSL_FLAG(int32_t, session_tasks, 3, "session: distinct tasks");
ABSL_FLAG(double, session_noise, 0.1, "session: per-step noise of keys");
ABSL_FLAG(int32_t, session_layouts, 6, "session: layouts per task");
ABSL_FLAG(double, session_success_rate, 0.8, "session: episode success rate");
ABSL_FLAG(uint64_t, session_seed, 1, "session: random seed");

namespace {

// The flags named on the command line (--NAME, --NAME=V, --noNAME), so
// ns-update sends only those, whatever their values.
std::set<std::string> GivenFlags(int argc, char** argv) {
  std::set<std::string> given;
  for (int i = 1; i < argc; ++i) {
    absl::string_view arg = argv[i];
    if (arg == "--") break;
    if (!absl::ConsumePrefix(&arg, "--") && !absl::ConsumePrefix(&arg, "-")) {
      continue;
    }
    const std::string name(arg.substr(0, arg.find('=')));
    given.insert(name);
    if (absl::StartsWith(name, "no")) given.insert(name.substr(2));
  }
  return given;
}

namespace cache = actioncache::cache;
namespace client = actioncache::client;

bool ParseOne(absl::string_view s, int64_t* v) { return absl::SimpleAtoi(s, v); }
bool ParseOne(absl::string_view s, float* v) { return absl::SimpleAtof(s, v); }

template <typename T>
absl::StatusOr<std::vector<T>> ParseList(const std::string& text) {
  std::vector<T> out;
  for (absl::string_view part : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    T v;
    if (!ParseOne(part, &v)) {
      return absl::InvalidArgumentError(absl::StrCat("bad list '", text, "'"));
    }
    out.push_back(v);
  }
  return out;
}

absl::Status FillContext(const std::set<std::string>& given,
                         client::CliContext& ctx) {
  cache::NamespaceConfig& c = ctx.ns_config;
  c.key_space_fingerprint = absl::GetFlag(FLAGS_fingerprint);
  c.key_dim = absl::GetFlag(FLAGS_key_dim);
  auto shape = ParseList<int64_t>(absl::GetFlag(FLAGS_value_shape));
  auto taus = ParseList<float>(absl::GetFlag(FLAGS_tau_levels));
  auto policy = cache::ParsePolicyName(absl::GetFlag(FLAGS_policy));
  if (!shape.ok()) return shape.status();
  if (!taus.ok()) return taus.status();
  if (!policy.ok()) return policy.status();
  c.value_shape = *shape;
  c.tau_levels = *taus;
  c.policy = *policy;
  c.capacity = absl::GetFlag(FLAGS_capacity);
  c.default_t_hit = absl::GetFlag(FLAGS_t_hit);
  c.read_only = absl::GetFlag(FLAGS_read_only);
  // ns-update changes only what was given on the command line.
  if (given.count("t_hit")) ctx.ns_update.default_t_hit = c.default_t_hit;
  if (given.count("capacity")) ctx.ns_update.capacity = c.capacity;
  if (given.count("read_only")) ctx.ns_update.read_only = c.read_only;
  cache::PurgeFilter& f = ctx.purge;
  if (!absl::GetFlag(FLAGS_robot).empty()) f.robot_id = absl::GetFlag(FLAGS_robot);
  if (!absl::GetFlag(FLAGS_episode).empty()) {
    f.episode_id = absl::GetFlag(FLAGS_episode);
  }
  for (auto [flag, out] :
       {std::pair{absl::GetFlag(FLAGS_committed_after), &f.committed_after},
        std::pair{absl::GetFlag(FLAGS_committed_before), &f.committed_before}}) {
    if (flag.empty()) continue;
    ASSIGN_OR_RETURN(*out, client::ParseCliTime(flag));
  }
  return absl::OkStatus();
}

client::SessionOptions SessionFromFlags() {
  client::SessionOptions o;
  o.ns = absl::GetFlag(FLAGS_session_namespace);
  o.episodes = absl::GetFlag(FLAGS_session_episodes);
  o.steps = absl::GetFlag(FLAGS_session_steps);
  o.tasks = absl::GetFlag(FLAGS_session_tasks);
  o.noise = absl::GetFlag(FLAGS_session_noise);
  o.layouts = absl::GetFlag(FLAGS_session_layouts);
  o.success_rate = absl::GetFlag(FLAGS_session_success_rate);
  o.seed = absl::GetFlag(FLAGS_session_seed);
  o.t_hit = absl::GetFlag(FLAGS_t_hit);
  o.capacity = absl::GetFlag(FLAGS_capacity);
  o.key_dim = absl::GetFlag(FLAGS_key_dim);
  return o;
}

absl::Status Run(const std::set<std::string>& given, const std::string& verb,
                 std::vector<std::string> args) {
  client::RemoteCacheOptions o;
  o.channel.target = absl::GetFlag(FLAGS_target);
  o.channel.tls_server_name = absl::GetFlag(FLAGS_tls_server_name);
  RETURN_IF_ERROR(client::LoadCredentialFiles(
      {absl::GetFlag(FLAGS_tls_ca), absl::GetFlag(FLAGS_tls_cert),
       absl::GetFlag(FLAGS_tls_key), absl::GetFlag(FLAGS_bearer_token_file)},
      &o.channel));
  o.timeout = absl::Milliseconds(absl::GetFlag(FLAGS_timeout_ms));
  o.lookup_timeout = o.timeout;
  if (client::IsPolicyCommand(verb)) {
    client::PolicyClientOptions po;
    po.channel = o.channel;
    po.channel.target = absl::GetFlag(FLAGS_policy_target);
    po.timeout = o.timeout;
    po.predict_timeout = o.timeout;
    client::PolicyClient policy(po);
    return client::RunPolicyCommand(verb, args, policy,
                                    absl::GetFlag(FLAGS_seed),
                                    absl::GetFlag(FLAGS_robot), std::cout);
  }
  if (verb == "health") {  // health [SERVICE]: a cache_service by default
    return client::WaitForServing(
        client::MakeChannel(o.channel),
        args.empty() ? "actioncache.v1.CacheService" : args[0],
        absl::Milliseconds(absl::GetFlag(FLAGS_wait_ms)));
  }
  std::unique_ptr<cache::Cache> remote = client::NewRemoteCache(o);
  if (verb == "session") {
    return client::RunSession(*remote, SessionFromFlags(), std::cout);
  }
  client::CliContext ctx;
  ctx.cache = remote.get();
  ctx.args = std::move(args);
  ctx.out = &std::cout;
  ctx.seed = absl::GetFlag(FLAGS_seed);
  ctx.robot_id = absl::GetFlag(FLAGS_robot);
  if (absl::Status s = FillContext(given, ctx); !s.ok()) return s;
  return client::RunCacheCommand(verb, ctx);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest = actioncache::ParseProgramFlags(
      argc, argv,
      absl::StrCat(
      "Calls actioncache.v1.CacheService and PolicyService.\nUsage: "
      "actioncache_cli [flags] COMMAND [ARGS]\nCache commands (--target):\n",
      client::CacheCommandsUsage(), "Policy commands (--policy_target):\n",
      client::PolicyCommandsUsage()));
  if (rest.size() < 2) {
    std::cerr << absl::ProgramUsageMessage() << "\n";
    return 2;
  }
  const absl::Status s =
      Run(GivenFlags(argc, argv), rest[1],
          std::vector<std::string>(rest.begin() + 2, rest.end()));
  if (!s.ok()) {
    std::cerr << "error: " << s << "\n";
    return 1;
  }
  if (std::string(rest[1]) == "health") std::cout << "SERVING\n";
  return 0;
}
