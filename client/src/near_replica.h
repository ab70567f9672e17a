// A near cache's copy of one namespace (internal; near_cache.h): the
// index, the open episodes and the settings, as of a cursor of the
// service's change stream, and the lookups it answers from them.
//
// Thread-safety: all methods may be called concurrently; lookups share
// mu_, applying a message takes it exclusively. A snapshot is built aside
// (by the one thread that applies messages) and swapped in at its end, so
// lookups go on against the previous state meanwhile.
#ifndef ACTIONCACHE_CLIENT_SRC_NEAR_REPLICA_H_
#define ACTIONCACHE_CLIENT_SRC_NEAR_REPLICA_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "actioncache/cache/flat_index.h"
#include "actioncache/cache/replica.h"
#include "actioncache/cache/types.h"
#include "actioncache/v1/cache_service.pb.h"

namespace actioncache::client {

class NearReplica {
 public:
  // The namespace's layout and key space; a change (the namespace was
  // created again otherwise) forgets everything.
  void SetLayout(int key_dim, int64_t value_size,
                 const std::string& fingerprint);
  // The key space of the copy ("" before the first SetLayout).
  std::string fingerprint() const;
  // Applies one stream message, arrived at `now`. An error (a gap in the
  // sequence, a malformed entry) stops at the change it names, with the
  // cursor after the last change applied; the caller reconnects.
  absl::Status Apply(const v1::NamespaceChanges& message, absl::Time now);
  void SetConnected(bool connected);
  // An episode this process has just opened at the service: open here at
  // once, before the stream says so (idempotent with the stream's change).
  void NoteOpened(const std::string& episode_id, const std::string& robot_id);

  bool synced() const;
  cache::ChangeCursor cursor() const;
  // How stale lookups may be at `now`, given `heartbeat`, the longest the
  // service stays silent while following.
  absl::Duration Staleness(absl::Time now, absl::Duration heartbeat) const;
  int64_t entries() const;
  bool connected() const;
  int64_t snapshots() const;

  // The service's lookup rule over this copy (synced() must be true);
  // sets episode_open from the open episodes it has seen.
  absl::StatusOr<std::vector<cache::LookupResult>> Lookup(
      absl::Span<const float> keys, const cache::LookupOptions& options);
  // Whether this copy can say if every step's episode is open: it has
  // seen the episode open (by any robot), or the service said it was not
  // since the copy last heard of it. An episode opened through another
  // policy server reaches the copy a little after its StartEpisode
  // returned; until then only the service can say whether a step may be
  // staged.
  bool KnowsEpisodes(const std::vector<cache::EpisodeStep>& steps) const;
  // The service answered that `episode_id` is not open: later lookups
  // naming it are answered here (episode_open false) until the stream
  // says it opened. At most kMaxNotOpen are kept (then forgotten at once).
  void NoteNotOpen(const std::string& episode_id);
  static constexpr size_t kMaxNotOpen = 65536;
  // read_only of the namespace (no policy updates from hits).
  bool read_only() const;

 private:
  // `entries`: the change's committed entries, decoded (DecodeCommitted).
  absl::Status ApplyChange(const v1::NamespaceChange& change,
                           const std::vector<cache::ReplicaEntry>& entries)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status AddSnapshotEntries(const v1::NamespaceChanges& message);

  mutable absl::Mutex mu_;
  int key_dim_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t value_size_ ABSL_GUARDED_BY(mu_) = 0;
  std::string fingerprint_ ABSL_GUARDED_BY(mu_);
  std::unique_ptr<cache::FlatIndex> index_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_map<std::string, std::string> open_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_set<std::string> not_open_ ABSL_GUARDED_BY(mu_);
  float default_t_hit_ ABSL_GUARDED_BY(mu_) = 1.0f;
  bool read_only_ ABSL_GUARDED_BY(mu_) = false;
  cache::ChangeCursor cursor_ ABSL_GUARDED_BY(mu_);
  bool synced_ ABSL_GUARDED_BY(mu_) = false;
  bool connected_ ABSL_GUARDED_BY(mu_) = false;
  absl::Time last_heard_ ABSL_GUARDED_BY(mu_) = absl::InfinitePast();
  int64_t snapshots_ ABSL_GUARDED_BY(mu_) = 0;

  // A snapshot being received: the applying thread's only.
  std::unique_ptr<cache::FlatIndex> incoming_;
};

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_SRC_NEAR_REPLICA_H_
