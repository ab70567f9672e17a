// The one retry loop of the project's clients (internal).
#ifndef ACTIONCACHE_CLIENT_SRC_RETRY_H_
#define ACTIONCACHE_CLIENT_SRC_RETRY_H_

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <thread>

#include "absl/status/status.h"
#include "absl/time/clock.h"
#include "actioncache/rpc/status.h"

namespace actioncache::client {

struct RetryPolicy {
  int attempts = 1;
  absl::Duration timeout = absl::Seconds(5);  // one deadline for all attempts
  absl::Duration initial_backoff = absl::Milliseconds(50);  // doubles
};

// Runs call(ClientContext*) until it succeeds, fails with anything but
// UNAVAILABLE, the attempts are used up, or the next backoff would end
// past the deadline. Only for calls that are safe to repeat.
template <typename Fn>
absl::Status CallWithRetries(const RetryPolicy& policy, Fn call) {
  const absl::Time deadline = absl::Now() + policy.timeout;
  absl::Duration backoff = policy.initial_backoff;
  grpc::Status s;
  for (int i = 0; i < std::max(1, policy.attempts); ++i) {
    grpc::ClientContext ctx;
    ctx.set_deadline(absl::ToChronoTime(deadline));
    s = call(&ctx);
    if (s.error_code() != grpc::StatusCode::UNAVAILABLE ||
        absl::Now() + backoff >= deadline) {
      break;
    }
    std::this_thread::sleep_for(absl::ToChronoMilliseconds(backoff));
    backoff *= 2;
  }
  return rpc::FromGrpcStatus(s);
}

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_SRC_RETRY_H_
