// A fixed-size pool of worker threads running closures in FIFO order.
//
// Used to keep blocking work (fsync-bound commits) off gRPC's callback
// threads. The destructor finishes every queued closure, then joins.
//
// Thread-safety: Schedule may be called from any thread.
#ifndef ACTIONCACHE_COMMON_THREAD_POOL_H_
#define ACTIONCACHE_COMMON_THREAD_POOL_H_

#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"

namespace actioncache {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  void Schedule(std::function<void()> fn);

 private:
  void Work();

  absl::Mutex mu_;
  std::deque<std::function<void()>> queue_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> threads_;
};

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_THREAD_POOL_H_
