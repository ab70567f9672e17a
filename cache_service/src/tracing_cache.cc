// NewTracingCache: a LocalCache decorator recording the traffic it
// forwards (see trace.h for what is recorded and when).
#include <spdlog/spdlog.h>

#include <atomic>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "actioncache/cache/forwarding_cache.h"
#include "actioncache/cache/trace.h"

namespace actioncache::cache {
namespace {

// Thread-safety: calls are forwarded concurrently, as `inner` allows. mu_
// guards the staged-key table only and is never held while calling
// `inner` or the writer, so tracing adds no lock across namespaces beyond
// a map update. A Stage racing a Commit of the same episode may leave its
// keys behind; the next ExpirePending sweep drops them.
// Calls it does not override go to the inner cache unrecorded: purges (a
// replay of a trace with purges keeps the purged entries) and replicas'
// reported lookups (trace the central cache, remote mode, for policy
// studies) among them.
class TracingCache final : public Forwarding<LocalCache> {
 public:
  TracingCache(std::unique_ptr<LocalCache> inner,
               std::shared_ptr<TraceWriter> writer)
      : Forwarding(std::move(inner)), writer_(std::move(writer)) {}

  absl::StatusOr<int64_t> DropNamespace(absl::string_view name) override {
    absl::StatusOr<int64_t> r = inner().DropNamespace(name);
    if (r.ok()) ForgetNamespace(name);
    return r;
  }

  absl::StatusOr<LookupResult> Lookup(absl::string_view ns,
                                      absl::string_view fingerprint,
                                      absl::Span<const float> key,
                                      const LookupOptions& options) override {
    absl::StatusOr<LookupResult> r =
        inner().Lookup(ns, fingerprint, key, options);
    if (r.ok()) Log(writer_->AppendLookup(ns, options, key, *r));
    return r;
  }

  absl::StatusOr<std::vector<LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const LookupOptions& options) override {
    absl::StatusOr<std::vector<LookupResult>> r =
        inner().LookupBatch(ns, fingerprint, keys, options);
    if (!r.ok() || r->empty()) return r;
    const size_t dim = keys.size() / r->size();
    for (size_t i = 0; i < r->size(); ++i) {
      absl::Status s = writer_->AppendLookup(ns, options,
                                             keys.subspan(i * dim, dim), (*r)[i]);
      if (!s.ok()) {
        Log(s);
        break;
      }
    }
    return r;
  }

  absl::StatusOr<int64_t> Stage(absl::string_view ns,
                                absl::string_view fingerprint,
                                const EpisodeRef& episode,
                                std::vector<StagedEntry> entries) override {
    StagedKeys keys;
    for (const StagedEntry& e : entries) keys[e.step] = e.key;
    absl::StatusOr<int64_t> r =
        inner().Stage(ns, fingerprint, episode, std::move(entries));
    if (r.ok()) Remember(ns, episode.episode_id, std::move(keys));
    return r;
  }

  absl::StatusOr<CommitResult> Commit(absl::string_view ns,
                                      const CommitRequest& request) override {
    const std::string& episode_id = request.episode_id;
    absl::StatusOr<CommitResult> r = inner().Commit(ns, request);
    if (!r.ok()) {
      ForgetIfSettled(ns, episode_id);
      return r;
    }
    std::vector<std::vector<float>> keys =
        Take(ns, episode_id, request.expected_steps);
    if (r->replayed) return r;
    if (keys.size() != r->entry_ids.size()) {
      spdlog::warn("trace: commit of {}/{} made {} entries visible, {} keys "
                   "seen staged",
                   std::string(ns), std::string(episode_id),
                   r->entry_ids.size(), keys.size());
    }
    Log(writer_->AppendCommit(ns, episode_id, keys));
    return r;
  }

  absl::StatusOr<AbortResult> Abort(absl::string_view ns,
                                    const EpisodeRef& episode,
                                    absl::string_view request_id) override {
    const std::string& episode_id = episode.episode_id;
    absl::StatusOr<AbortResult> r = inner().Abort(ns, episode, request_id);
    if (!r.ok()) {
      ForgetIfSettled(ns, episode_id);
      return r;
    }
    Take(ns, episode_id);
    if (!r->replayed) Log(writer_->AppendAbort(ns, episode_id));
    return r;
  }

  absl::StatusOr<int64_t> ExpirePending() override {
    absl::StatusOr<int64_t> r = inner().ExpirePending();
    ForgetSettled();
    return r;
  }

  absl::Status Checkpoint() override {
    absl::Status s = inner().Checkpoint();
    Log(writer_->Flush());
    return s;
  }

 private:
  // An episode's staged keys by step: the order its entries commit in,
  // and a restaged step replaces its key, as in the cache.
  using StagedKeys = std::map<int64_t, std::vector<float>>;
  using EpisodeKey = std::pair<std::string, std::string>;  // (ns, episode)

  static EpisodeKey KeyOf(absl::string_view ns, absl::string_view episode) {
    return {std::string(ns), std::string(episode)};
  }

  void Remember(absl::string_view ns, absl::string_view episode_id,
                StagedKeys keys) {
    absl::MutexLock lock(&mu_);
    StagedKeys& staged = staged_[KeyOf(ns, episode_id)];
    for (auto& [step, key] : keys) staged[step] = std::move(key);
  }

  // The keys of `only`'s steps (every staged step when unset), in step
  // order; forgets the episode.
  std::vector<std::vector<float>> Take(
      absl::string_view ns, absl::string_view episode_id,
      const std::optional<std::vector<int64_t>>& only = std::nullopt) {
    StagedKeys staged;
    {
      absl::MutexLock lock(&mu_);
      auto it = staged_.find(KeyOf(ns, episode_id));
      if (it == staged_.end()) return {};
      staged = std::move(it->second);
      staged_.erase(it);
    }
    std::vector<std::vector<float>> keys;
    keys.reserve(staged.size());
    const std::set<int64_t> wanted =
        only ? std::set<int64_t>(only->begin(), only->end())
             : std::set<int64_t>();
    for (auto& [step, key] : staged) {
      if (!only || wanted.count(step) != 0) keys.push_back(std::move(key));
    }
    return keys;
  }

  // Drops the keys of an episode that is no longer pending (or unknown).
  void ForgetIfSettled(absl::string_view ns, absl::string_view episode_id) {
    absl::StatusOr<EpisodeInfo> info = inner().GetEpisode(ns, episode_id);
    const bool settled = info.ok() ? info->state != EpisodeState::kPending
                                   : absl::IsNotFound(info.status());
    if (settled) Take(ns, episode_id);
  }

  void ForgetSettled() {
    std::vector<EpisodeKey> episodes;
    {
      absl::MutexLock lock(&mu_);
      for (const auto& [episode, keys] : staged_) episodes.push_back(episode);
    }
    for (const EpisodeKey& e : episodes) ForgetIfSettled(e.first, e.second);
  }

  void ForgetNamespace(absl::string_view ns) {
    absl::MutexLock lock(&mu_);
    absl::erase_if(staged_, [ns](const auto& entry) {
      return entry.first.first == ns;
    });
  }

  // Logs the first recording failure and then every 1024th, so a full
  // disk does not turn every lookup into a log line.
  void Log(const absl::Status& s) {
    if (s.ok()) return;
    const int64_t n = failures_.fetch_add(1) + 1;
    if (n == 1 || n % 1024 == 0) {
      spdlog::error("trace: recording failed ({} failures so far): {}", n,
                    s.ToString());
    }
  }

  const std::shared_ptr<TraceWriter> writer_;
  std::atomic<int64_t> failures_{0};

  absl::Mutex mu_;
  absl::flat_hash_map<EpisodeKey, StagedKeys> staged_ ABSL_GUARDED_BY(mu_);
};

}  // namespace

std::unique_ptr<LocalCache> NewTracingCache(
    std::unique_ptr<LocalCache> inner, std::shared_ptr<TraceWriter> writer) {
  return std::make_unique<TracingCache>(std::move(inner), std::move(writer));
}

}  // namespace actioncache::cache
