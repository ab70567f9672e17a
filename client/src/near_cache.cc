#include "actioncache/client/near_cache.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "actioncache/common/status_macros.h"
#include "near_follower.h"
#include "near_replica.h"

namespace actioncache::client {
namespace {

// Thread-safety: the replica and the follower synchronise themselves;
// held_ (lookups to report) and the counters are guarded by mu_.
class NearCacheImpl final : public NearCache {
 public:
  explicit NearCacheImpl(const NearCacheOptions& o)
      : NearCache(NewRemoteCache(o.remote)),
        options_(o),
        follower_(o, &replica_) {
    reporter_ = std::thread([this] { ReportLoop(); });
  }

  ~NearCacheImpl() override {
    stop_.Notify();
    reporter_.join();
    follower_.Stop();
  }

  absl::StatusOr<cache::LookupResult> Lookup(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> key, const cache::LookupOptions& o) override {
    if (!Local(ns, fingerprint, o)) {
      absl::StatusOr<cache::LookupResult> r =
          inner().Lookup(ns, fingerprint, key, o);
      if (r.ok()) NoteNotOpen(ns, o, {*r});
      return r;
    }
    ASSIGN_OR_RETURN(std::vector<cache::LookupResult> r, LookupLocal(key, o));
    return std::move(r[0]);
  }

  absl::StatusOr<std::vector<cache::LookupResult>> LookupBatch(
      absl::string_view ns, absl::string_view fingerprint,
      absl::Span<const float> keys, const cache::LookupOptions& o) override {
    if (!Local(ns, fingerprint, o)) {
      absl::StatusOr<std::vector<cache::LookupResult>> r =
          inner().LookupBatch(ns, fingerprint, keys, o);
      if (r.ok()) NoteNotOpen(ns, o, *r);
      return r;
    }
    return LookupLocal(keys, o);
  }

  // Opened through this process: the replica knows at once, so the next
  // Predict here may stage without waiting for the stream.
  absl::StatusOr<cache::EpisodeInfo> OpenEpisode(
      absl::string_view ns, const cache::EpisodeStart& start) override {
    absl::StatusOr<cache::EpisodeInfo> info = inner().OpenEpisode(ns, start);
    if (info.ok() && ns == options_.ns) {
      replica_.NoteOpened(start.episode_id, info->robot_id);
    }
    return info;
  }

  ReplicaStatus status() const override {
    ReplicaStatus s;
    const cache::ChangeCursor c = replica_.cursor();
    s.synced = replica_.synced();
    s.connected = replica_.connected();
    s.epoch = c.epoch;
    s.sequence = c.sequence;
    s.entries = replica_.entries();
    s.staleness = replica_.Staleness(absl::Now(), cache::kReplicaHeartbeat);
    s.snapshots = replica_.snapshots();
    s.reconnects = follower_.reconnects();
    absl::MutexLock lock(&mu_);
    s.lookups_local = lookups_local_;
    s.lookups_unknown_episode = lookups_unknown_episode_;
    s.reports_sent = reports_sent_;
    s.reports_dropped = reports_dropped_;
    return s;
  }

 private:
  // Lookups of the replicated namespace are local once synced, unless a
  // step names an episode the replica has not seen open: the service
  // answers those (and counts them itself), so a step of an episode just
  // opened through another policy server is still staged.
  bool Local(absl::string_view ns, absl::string_view fingerprint,
             const cache::LookupOptions& o) {
    if (ns != options_.ns || !replica_.synced() ||
        fingerprint != replica_.fingerprint()) {
      return false;
    }
    if (o.steps.empty() || replica_.KnowsEpisodes(o.steps)) return true;
    absl::MutexLock lock(&mu_);
    ++lookups_unknown_episode_;
    return false;
  }

  // The service answered steps of the replicated namespace: those whose
  // episode it says is not open are answered here from now on, until the
  // stream says otherwise (a robot predicting outside an episode costs
  // one call to the service per episode id, not one per Predict).
  void NoteNotOpen(absl::string_view ns, const cache::LookupOptions& o,
                   const std::vector<cache::LookupResult>& results) {
    if (ns != options_.ns) return;
    for (size_t i = 0; i < o.steps.size() && i < results.size(); ++i) {
      if (!results[i].episode_open) replica_.NoteNotOpen(o.steps[i].episode_id);
    }
  }

  absl::StatusOr<std::vector<cache::LookupResult>> LookupLocal(
      absl::Span<const float> keys, const cache::LookupOptions& o) {
    ASSIGN_OR_RETURN(std::vector<cache::LookupResult> results,
                     replica_.Lookup(keys, o));
    const absl::Duration stale =
        replica_.Staleness(absl::Now(), cache::kReplicaHeartbeat);
    const bool touch = !o.read_only && !o.prefill;
    absl::MutexLock lock(&mu_);
    for (size_t i = 0; i < results.size(); ++i) {
      results[i].replica_staleness = stale;
      cache::ReportedLookup r{results[i].hit, results[i].entry_id,
                              results[i].similarity, touch, {}};
      if (i < o.steps.size()) r.step = o.steps[i];
      held_.push_back(std::move(r));
    }
    lookups_local_ += static_cast<int64_t>(results.size());
    const int64_t over = static_cast<int64_t>(held_.size()) - options_.max_held_reports;
    if (over > 0) {
      held_.erase(held_.begin(), held_.begin() + over);
      reports_dropped_ += over;
    }
    return results;
  }

  void ReportLoop() {
    while (!stop_.WaitForNotificationWithTimeout(options_.report_interval)) {
      SendReports();
      follower_.Watchdog(absl::Now());
    }
    SendReports();  // what the last interval held
  }

  void SendReports() {
    std::vector<cache::ReportedLookup> batch;
    {
      absl::MutexLock lock(&mu_);
      batch.swap(held_);
    }
    if (batch.empty()) return;
    const absl::Status s =
        inner().ReportLookups(options_.ns, replica_.fingerprint(), batch);
    absl::MutexLock lock(&mu_);
    (s.ok() ? reports_sent_ : reports_dropped_) +=
        static_cast<int64_t>(batch.size());
  }

  const NearCacheOptions options_;
  NearReplica replica_;
  NearFollower follower_;
  absl::Notification stop_;
  std::thread reporter_;

  mutable absl::Mutex mu_;
  std::vector<cache::ReportedLookup> held_ ABSL_GUARDED_BY(mu_);
  int64_t lookups_local_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t lookups_unknown_episode_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t reports_sent_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t reports_dropped_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace

std::unique_ptr<NearCache> NewNearCache(const NearCacheOptions& options) {
  return std::make_unique<NearCacheImpl>(options);
}

}  // namespace actioncache::client
