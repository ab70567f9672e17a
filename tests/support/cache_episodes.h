// Episode calls for tests that drive a cache::Cache directly: one robot,
// the episode opened (idempotently) before its first Stage.
#ifndef ACTIONCACHE_TESTS_SUPPORT_CACHE_EPISODES_H_
#define ACTIONCACHE_TESTS_SUPPORT_CACHE_EPISODES_H_

#include <string>
#include <vector>

#include "actioncache/cache/cache.h"

namespace actioncache::testing {

inline constexpr char kRobot[] = "arm-1";

// Opens `episode` for `robot` (if not open yet) and stages `entries`.
inline absl::StatusOr<int64_t> StageAs(cache::Cache& c, absl::string_view ns,
                                       absl::string_view fingerprint,
                                       const std::string& episode,
                                       std::vector<cache::StagedEntry> entries,
                                       const std::string& robot = kRobot) {
  const cache::EpisodeStart start{episode, robot, "test",
                                  std::string(fingerprint)};
  if (absl::Status s = c.OpenEpisode(ns, start).status(); !s.ok()) return s;
  return c.Stage(ns, fingerprint, {episode, robot}, std::move(entries));
}

// Commits every pending entry of `episode`.
inline absl::StatusOr<cache::CommitResult> CommitAs(
    cache::Cache& c, absl::string_view ns, const std::string& episode,
    const std::string& request_id, const std::string& robot = kRobot) {
  return c.Commit(ns, cache::CommitRequest{episode, robot, request_id});
}

inline absl::StatusOr<cache::AbortResult> AbortAs(
    cache::Cache& c, absl::string_view ns, const std::string& episode,
    const std::string& request_id, const std::string& robot = kRobot) {
  return c.Abort(ns, {episode, robot}, request_id);
}

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_SUPPORT_CACHE_EPISODES_H_
