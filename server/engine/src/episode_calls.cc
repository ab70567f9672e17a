#include "episode_calls.h"

namespace actioncache::engine {
namespace {

// The cache did not answer in time or is restarting: not the robot's
// fault, and nothing was applied.
bool IsCacheTrouble(const absl::Status& s) {
  return absl::IsUnavailable(s) || absl::IsDeadlineExceeded(s) ||
         absl::IsCancelled(s) || absl::IsResourceExhausted(s) ||
         absl::IsInternal(s) || absl::IsUnknown(s);
}

// Runs `call` against a bound namespace; a NOT_FOUND namespace (dropped
// while this server ran) is recreated and the call tried once more.
template <typename Call>
auto WithBinding(CacheBinding& binding, Call call) -> decltype(call()) {
  if (absl::Status s = binding.Ensure(); !s.ok()) return s;
  auto r = call();
  if (!absl::IsNotFound(r.status()) || !binding.NamespaceMissing()) {
    return r;
  }
  binding.Invalidate();
  if (absl::Status s = binding.Ensure(); !s.ok()) return s;
  return call();
}

}  // namespace

absl::StatusOr<EpisodeStartResult> OpenEpisodeInCache(
    CacheBinding& binding, const std::string& episode_id,
    const std::string& robot_id, const std::string& task) {
  const cache::EpisodeStart start{episode_id, robot_id, task,
                                  binding.fingerprint()};
  absl::StatusOr<cache::EpisodeInfo> info = WithBinding(binding, [&] {
    return binding.cache()->OpenEpisode(binding.name(), start);
  });
  EpisodeStartResult out;
  if (IsCacheTrouble(info.status())) {
    out.cache_unavailable = true;
    return out;
  }
  if (!info.ok()) return info.status();
  return out;
}

absl::StatusOr<EpisodeEndResult> EndEpisodeInCache(CacheBinding& binding,
                                                   const EpisodeEnd& end,
                                                   absl::Duration stage_wait) {
  EpisodeEndResult out;
  absl::Status s;
  if (end.success) {
    cache::CommitRequest commit{end.episode_id, end.robot_id, end.request_id,
                                end.staged_steps, stage_wait};
    absl::StatusOr<cache::CommitResult> r = WithBinding(binding, [&] {
      return binding.cache()->Commit(binding.name(), commit);
    });
    if (r.ok()) out = {static_cast<int64_t>(r->entry_ids.size()), r->counts};
    s = r.status();
  } else {
    const cache::EpisodeRef ref{end.episode_id, end.robot_id};
    absl::StatusOr<cache::AbortResult> r = WithBinding(binding, [&] {
      return binding.cache()->Abort(binding.name(), ref, end.request_id);
    });
    if (r.ok()) out = {r->discarded, r->counts};
    s = r.status();
  }
  if (IsCacheTrouble(s)) {
    out.cache_unavailable = true;
    return out;
  }
  // Unknown to the cache (never registered, expired, lost in a restart):
  // nothing to discard, and nothing to commit unless steps were staged.
  if (absl::IsNotFound(s) && (!end.success || end.staged_steps.empty())) {
    return out;
  }
  if (!s.ok()) return s;
  return out;
}

}  // namespace actioncache::engine
