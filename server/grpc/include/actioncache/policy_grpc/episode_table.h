// The policy server's open episodes: who owns each, and per-episode
// counts for EndEpisode's answer. Idle episodes are forgotten after a TTL
// (their cache pending buffers expire in the cache service on their own).
//
// Thread-safety: all methods may be called concurrently.
#ifndef ACTIONCACHE_POLICY_GRPC_EPISODE_TABLE_H_
#define ACTIONCACHE_POLICY_GRPC_EPISODE_TABLE_H_

#include <optional>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "actioncache/common/clock.h"

namespace actioncache::policy_grpc {

struct EpisodeRecord {
  std::string robot_id;
  std::string task;
  int64_t steps = 0;
  int64_t hits = 0;
  absl::Time last_seen;
};

class EpisodeTable {
 public:
  // `adopt_unknown`: Predict / EndEpisode of an episode this replica did
  // not start open it (for replicas behind a load balancer that does not
  // route by episode); otherwise they are NOT_FOUND.
  EpisodeTable(const Clock* clock, absl::Duration idle_ttl, bool adopt_unknown)
      : clock_(clock), idle_ttl_(idle_ttl), adopt_unknown_(adopt_unknown) {}

  // Idempotent for the same robot; FAILED_PRECONDITION for another robot.
  absl::Status Start(const std::string& episode_id, const std::string& robot_id,
                     const std::string& task);
  // Checks the episode exists (or adopts it); NOT_FOUND otherwise.
  absl::Status Touch(const std::string& episode_id);
  void RecordStep(const std::string& episode_id, bool hit);
  // Removes and returns the episode. FAILED_PRECONDITION if `robot_id`
  // is not its owner; NOT_FOUND if this replica does not know it (the
  // caller may still forward the outcome to the cache, whose Commit and
  // Abort are idempotent, e.g. after this server restarted).
  absl::StatusOr<EpisodeRecord> End(const std::string& episode_id,
                                    const std::string& robot_id);
  // Forgets episodes idle for longer than the TTL; returns how many.
  int ExpireIdle();
  size_t size() const;

 private:
  const Clock* const clock_;
  const absl::Duration idle_ttl_;
  const bool adopt_unknown_;
  mutable absl::Mutex mu_;
  absl::flat_hash_map<std::string, EpisodeRecord> episodes_ ABSL_GUARDED_BY(mu_);
};

}  // namespace actioncache::policy_grpc

#endif  // ACTIONCACHE_POLICY_GRPC_EPISODE_TABLE_H_
