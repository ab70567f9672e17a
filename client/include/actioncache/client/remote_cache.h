// A cache::Cache backed by a remote cache_service over gRPC, so code
// written against the cache interface (the policy server, tools, tests)
// runs unchanged against the embedded library or the networked service.
//
//   RemoteCacheOptions o;
//   o.channel.target = "127.0.0.1:50052";
//   std::unique_ptr<cache::Cache> cache = NewRemoteCache(o);
//   auto r = cache->Lookup("pi05", fingerprint, key, {});
//
// Every call carries a deadline. Calls that fail with UNAVAILABLE are
// retried with backoff inside the same deadline; every CacheService RPC
// is safe to retry (Stage replaces by step, Commit/Abort replay their
// first answer, CreateNamespace is idempotent for the same config), except
// DropNamespace and ReportLookups, which are never retried.
//
// Thread-safety: safe to call from any number of threads concurrently.
#ifndef ACTIONCACHE_CLIENT_REMOTE_CACHE_H_
#define ACTIONCACHE_CLIENT_REMOTE_CACHE_H_

#include <memory>

#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/client/channel.h"

namespace actioncache::client {

struct RemoteCacheOptions {
  ChannelOptions channel;
  // Deadline of lookups (the hit path: keep it tight so a slow cache costs
  // a robot little).
  absl::Duration lookup_timeout = absl::Milliseconds(50);
  // Deadline of every other call, including durable commits.
  absl::Duration timeout = absl::Seconds(5);
  // Attempts per call on UNAVAILABLE (1 = no retry).
  int max_attempts = 3;
  absl::Duration initial_backoff = absl::Milliseconds(20);
};

std::unique_ptr<cache::Cache> NewRemoteCache(const RemoteCacheOptions& options);

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_REMOTE_CACHE_H_
