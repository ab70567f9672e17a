// The authentication flags both servers take (see auth.h):
//   --tls_cert, --tls_key     TLS with this certificate chain and key
//   --tls_client_ca           accept client certificates from this CA
//   --token_file              bearer tokens: TOKEN IDENTITY ROLE per line
//   --allow_insecure_remote   listen beyond loopback with auth off
#ifndef ACTIONCACHE_RPC_AUTH_FLAGS_H_
#define ACTIONCACHE_RPC_AUTH_FLAGS_H_

#include "actioncache/rpc/auth.h"

namespace actioncache::rpc {

AuthOptions AuthOptionsFromFlags();

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_AUTH_FLAGS_H_
