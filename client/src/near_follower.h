// Follows one namespace's WatchNamespace stream into a NearReplica
// (internal; near_cache.h): a thread of its own fetches the namespace's
// layout, opens the stream from the replica's cursor, applies each
// message, and reconnects with backoff when the stream ends or fails.
// Watchdog() cuts a stream that has gone silent (a stopped or unreachable
// service whose connection still looks open).
//
// Thread-safety: Stop, Watchdog and reconnects may be called from any
// thread; mu_ guards the stream being read and the counters.
#ifndef ACTIONCACHE_CLIENT_SRC_NEAR_FOLLOWER_H_
#define ACTIONCACHE_CLIENT_SRC_NEAR_FOLLOWER_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "absl/time/time.h"
#include "actioncache/client/near_cache.h"
#include "actioncache/v1/cache_service.grpc.pb.h"
#include "near_replica.h"

namespace actioncache::client {

class NearFollower {
 public:
  // Starts following; `replica` must outlive this.
  NearFollower(const NearCacheOptions& options, NearReplica* replica);
  ~NearFollower();

  // Ends the stream and joins the thread; idempotent.
  void Stop();
  // Cancels the stream if it has said nothing for 3 heartbeats by `now`.
  void Watchdog(absl::Time now);
  int64_t reconnects() const;

 private:
  void Run();
  // One connection: layout, stream, messages until it ends.
  absl::Status FollowOnce();
  absl::Status FetchLayout();

  const NearCacheOptions options_;
  NearReplica* const replica_;
  const std::unique_ptr<v1::CacheService::Stub> stub_;
  absl::Notification stop_;

  mutable absl::Mutex mu_;
  grpc::ClientContext* stream_ ABSL_GUARDED_BY(mu_) = nullptr;
  absl::Time last_message_ ABSL_GUARDED_BY(mu_);
  int64_t reconnects_ ABSL_GUARDED_BY(mu_) = 0;

  std::thread thread_;  // last: starts once the rest is built
};

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_SRC_NEAR_FOLLOWER_H_
