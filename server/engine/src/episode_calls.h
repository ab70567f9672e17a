// The engine's episode calls to the cache (internal): registering an
// episode with its owner, and ending it with a commit of exactly the
// staged steps the robot names, or an abort. Cache trouble (unreachable,
// slow) is reported in the result, never as an error, like Predict's
// fallback; a dropped namespace is rebound and the call tried once more.
//
// Thread-safety: stateless; safe from any thread.
#ifndef ACTIONCACHE_ENGINE_SRC_EPISODE_CALLS_H_
#define ACTIONCACHE_ENGINE_SRC_EPISODE_CALLS_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actioncache/engine/policy_engine.h"
#include "cache_binding.h"

namespace actioncache::engine {

absl::StatusOr<EpisodeStartResult> OpenEpisodeInCache(
    CacheBinding& binding, const std::string& episode_id,
    const std::string& robot_id, const std::string& task);

absl::StatusOr<EpisodeEndResult> EndEpisodeInCache(CacheBinding& binding,
                                                   const EpisodeEnd& end,
                                                   absl::Duration stage_wait);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_SRC_EPISODE_CALLS_H_
