// The one conversion from absl::Status to grpc::Status, used at the RPC
// edge of every service (code and message carry over unchanged; the two
// enums share their numbering).
#ifndef ACTIONCACHE_RPC_STATUS_H_
#define ACTIONCACHE_RPC_STATUS_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace actioncache::rpc {

grpc::Status ToGrpcStatus(const absl::Status& status);
// The reverse, for clients that hand RPC failures to absl-based code.
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_STATUS_H_
