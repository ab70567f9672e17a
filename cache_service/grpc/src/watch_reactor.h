// One WatchNamespace stream (internal): a thread of its own reads the
// namespace's changes (waiting up to a second for each), turns them into
// messages and writes them one at a time, until the replica goes away,
// the service drains, or the cache refuses (unknown namespace, wrong
// fingerprint).
//
// Thread-safety: the feeding thread and gRPC's reactions share the write
// and cancel state under mu_; whichever of the thread and OnDone comes
// last deletes the reactor.
#ifndef ACTIONCACHE_CACHE_GRPC_SRC_WATCH_REACTOR_H_
#define ACTIONCACHE_CACHE_GRPC_SRC_WATCH_REACTOR_H_

#include <atomic>
#include <functional>

#include <grpcpp/grpcpp.h>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/cache/cache.h"
#include "actioncache/v1/cache_service.pb.h"

namespace actioncache::cache_grpc {

// How many watch threads run; the service waits for none before it goes.
// Thread-safety: all methods may be called concurrently.
class WatchCount {
 public:
  void Enter();
  void Leave();
  // Waits until no watch runs, at most `limit`.
  void AwaitNone(absl::Duration limit);

 private:
  absl::Mutex mu_;
  int running_ ABSL_GUARDED_BY(mu_) = 0;
};

class WatchReactor final
    : public grpc::ServerWriteReactor<v1::NamespaceChanges> {
 public:
  // Checks that the call may go on (role, draining) before each read.
  using Admit = std::function<absl::Status()>;

  // Starts the feeding thread. `cache` and `count` must outlive it.
  WatchReactor(const v1::WatchNamespaceRequest& request, cache::Cache* cache,
               Admit admit, WatchCount* count);

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  void Feed();
  absl::Status Loop();
  absl::Status Write(v1::NamespaceChanges message);
  void Release();

  const v1::WatchNamespaceRequest request_;
  cache::Cache* const cache_;
  const Admit admit_;
  WatchCount* const count_;
  std::atomic<int> refs_{2};  // the thread and gRPC (OnDone)

  v1::NamespaceChanges message_;  // the feeding thread's, and gRPC's in a write
  absl::Mutex mu_;
  bool written_ ABSL_GUARDED_BY(mu_) = true;  // the last write finished
  bool write_ok_ ABSL_GUARDED_BY(mu_) = true;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace actioncache::cache_grpc

#endif  // ACTIONCACHE_CACHE_GRPC_SRC_WATCH_REACTOR_H_
