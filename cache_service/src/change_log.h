// A namespace's recent changes for its read replicas (internal; see
// replica.h): each appended change gets the next sequence number, and the
// last `max_changes` changes (at most `max_bytes` of keys and values) are
// kept, so a replica that reconnects after a short gap continues where it
// stopped instead of reading a new snapshot.
//
// Thread-safety: all methods may be called concurrently. Readers wait on
// a condition variable, so a waiting replica costs no CPU.
#ifndef ACTIONCACHE_CACHE_SRC_CHANGE_LOG_H_
#define ACTIONCACHE_CACHE_SRC_CHANGE_LOG_H_

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "actioncache/cache/replica.h"

namespace actioncache::cache {

class ChangeLog {
 public:
  // `epoch` must differ from every earlier log of the same namespace name.
  ChangeLog(uint64_t epoch, size_t max_changes, size_t max_bytes);

  uint64_t epoch() const { return epoch_; }
  // Sequence of the last change appended (0: none yet).
  uint64_t head() const;

  // Gives `change` the next sequence and keeps it; returns that sequence.
  uint64_t Append(NamespaceChange change);

  // The kept changes after `after` (at most `max`), waiting up to `wait`
  // when there is none; nullopt when changes after `after` are no longer
  // kept (or `after` is ahead of the head): the reader needs a snapshot.
  std::optional<std::vector<NamespaceChange>> ReadAfter(uint64_t after,
                                                        size_t max,
                                                        absl::Duration wait);

  // Wakes every waiting reader now (the namespace is going away).
  void Close();

 private:
  static size_t Bytes(const NamespaceChange& change);

  const uint64_t epoch_;
  const size_t max_changes_;
  const size_t max_bytes_;
  mutable absl::Mutex mu_;
  std::deque<NamespaceChange> kept_ ABSL_GUARDED_BY(mu_);
  uint64_t head_ ABSL_GUARDED_BY(mu_) = 0;
  size_t bytes_ ABSL_GUARDED_BY(mu_) = 0;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_CHANGE_LOG_H_
