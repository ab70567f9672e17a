// The batching queue behind PolicyEngine (internal): requests wait until
// a batch is full or its oldest request has waited max_delay. "Full" is
// the smaller of max_batch and the number of robots currently active
// (SetExpected): robots run closed loops with one Predict outstanding, so
// once every active robot has asked, waiting longer only adds latency.
// A single robot is therefore never delayed.
//
// Thread-safety: Push and Close from any thread; NextBatch from the one
// worker thread.
#ifndef ACTIONCACHE_ENGINE_SRC_BATCH_QUEUE_H_
#define ACTIONCACHE_ENGINE_SRC_BATCH_QUEUE_H_

#include <algorithm>
#include <cstdint>
#include <deque>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"

namespace actioncache::engine {

template <typename T>
class BatchQueue {
 public:
  BatchQueue(size_t max_batch, absl::Duration max_delay, size_t max_queue)
      : max_batch_(max_batch), max_delay_(max_delay), max_queue_(max_queue) {}

  // False (and `item` untouched) when full or closed.
  bool Push(T& item) {
    absl::MutexLock lock(&mu_);
    if (closed_ || queue_.size() >= max_queue_) return false;
    queue_.push_back(Entry{std::move(item), absl::Now()});
    return true;
  }

  // How many requests a batch can expect at most (>= 1).
  void SetExpected(size_t expected) {
    absl::MutexLock lock(&mu_);
    expected_ = std::max<size_t>(1, expected);
  }

  // Blocks for the next batch; empty once closed and drained.
  std::vector<T> NextBatch() {
    absl::MutexLock lock(&mu_);
    mu_.Await(absl::Condition(this, &BatchQueue::HasWork));
    if (!queue_.empty() && !Full()) {
      mu_.AwaitWithDeadline(absl::Condition(this, &BatchQueue::Full),
                            queue_.front().enqueued + max_delay_);
    }
    std::vector<T> batch;
    while (!queue_.empty() && batch.size() < max_batch_) {
      batch.push_back(std::move(queue_.front().item));
      queue_.pop_front();
    }
    return batch;
  }

  // Stops accepting; returns what was still queued.
  std::vector<T> Close() {
    absl::MutexLock lock(&mu_);
    closed_ = true;
    std::vector<T> left;
    for (Entry& e : queue_) left.push_back(std::move(e.item));
    queue_.clear();
    return left;
  }

 private:
  struct Entry {
    T item;
    absl::Time enqueued;
  };
  bool HasWork() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return closed_ || !queue_.empty();
  }
  bool Full() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return closed_ || queue_.size() >= std::min(max_batch_, expected_);
  }

  const size_t max_batch_;
  const absl::Duration max_delay_;
  const size_t max_queue_;
  absl::Mutex mu_;
  std::deque<Entry> queue_ ABSL_GUARDED_BY(mu_);
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  size_t expected_ ABSL_GUARDED_BY(mu_) = SIZE_MAX;
};

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_SRC_BATCH_QUEUE_H_
