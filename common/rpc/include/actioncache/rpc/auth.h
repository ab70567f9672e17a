// Who calls, and what they may do (DESIGN section 2). Every caller of a
// server with authentication on has an identity and a role:
//
//   robot          PolicyService, its own episodes only (its identity is
//                  the robot id);
//   policy_server  CacheService data calls (lookups, episodes, stats, and
//                  creating the namespace it serves), naming the robot it
//                  acts for, which the cache trusts from this role only;
//   admin          everything, including namespace update and drop, and
//                  purges.
//
// Credentials, either or both:
//   - a client certificate signed by --tls_client_ca (mutual TLS): the
//     identity is the subject's CN, the role its O (organisation), as
//     Kubernetes reads user and group from a certificate;
//   - a bearer token ("authorization: Bearer TOKEN" metadata) listed in
//     --token_file, one "TOKEN IDENTITY ROLE" per line ('#' comments).
// A call without a valid credential gets UNAUTHENTICATED; the wrong role
// PERMISSION_DENIED. With neither option, authentication is off (a
// development mode): every call is allowed, and listening beyond loopback
// must then be asked for with --allow_insecure_remote.
//
//   ASSIGN_OR_RETURN(auto auth, Authenticator::Create(options));
//   ASSIGN_OR_RETURN(Caller c, auth->Authorize(*ctx, {Role::kRobot}));
//
// Thread-safety: immutable after Create; safe from any thread.
#ifndef ACTIONCACHE_RPC_AUTH_H_
#define ACTIONCACHE_RPC_AUTH_H_

#include <grpcpp/grpcpp.h>

#include <initializer_list>
#include <memory>
#include <optional>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace actioncache::rpc {

enum class Role { kRobot, kPolicyServer, kAdmin };

absl::string_view RoleName(Role role);
absl::StatusOr<Role> ParseRole(absl::string_view name);

struct Caller {
  std::string identity;     // token identity or certificate CN
  std::optional<Role> role; // unset: authentication is off
  bool authenticated() const { return role.has_value(); }
};

struct AuthOptions {
  // TLS: the server's certificate chain and private key (PEM files).
  // Empty: plaintext.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Mutual TLS: clients may present a certificate signed by this CA (PEM);
  // a presented certificate must verify. Needs TLS.
  std::string tls_client_ca_file;
  // Bearer tokens: "TOKEN IDENTITY ROLE" per line.
  std::string token_file;
  // Allows listening beyond loopback with authentication off.
  bool allow_insecure_remote = false;
};

class Authenticator {
 public:
  // Reads the certificate, key, CA and token files; INVALID_ARGUMENT for a
  // malformed token file or a client CA without TLS.
  static absl::StatusOr<std::unique_ptr<Authenticator>> Create(
      const AuthOptions& options);

  // Tokens or client certificates configured: every call needs a
  // credential.
  bool enabled() const { return !tokens_.empty() || mtls_; }
  bool tls() const { return static_cast<bool>(tls_); }
  // TLS credentials, or insecure ones.
  std::shared_ptr<grpc::ServerCredentials> ServerCredentials() const;
  // FAILED_PRECONDITION for an address beyond loopback with authentication
  // off, unless allow_insecure_remote.
  absl::Status CheckListen(absl::string_view listen) const;

  // The caller of `ctx`: UNAUTHENTICATED without a valid credential when
  // enabled(); a caller without a role when not.
  absl::StatusOr<Caller> Authenticate(const grpc::ServerContextBase& ctx) const;
  // Authenticate, then PERMISSION_DENIED unless the caller's role is one
  // of `roles` or admin. Always allowed when authentication is off.
  absl::StatusOr<Caller> Authorize(const grpc::ServerContextBase& ctx,
                                   std::initializer_list<Role> roles) const;

 private:
  struct Principal {
    std::string identity;
    Role role;
  };
  Authenticator() = default;
  absl::StatusOr<Caller> FromCertificate(const grpc::AuthContext& auth) const;

  std::shared_ptr<grpc::ServerCredentials> tls_;
  bool mtls_ = false;
  bool allow_insecure_remote_ = false;
  absl::flat_hash_map<std::string, Principal> tokens_;
};

// True for 127.0.0.0/8, ::1 and "localhost" hosts of a host:port.
bool IsLoopbackAddress(absl::string_view listen);

struct ServerOptions;

// What a server's main does with its AuthOptions: builds the
// Authenticator, refuses an unauthenticated listen beyond loopback, and
// sets `server`'s credentials (TLS or plaintext).
absl::StatusOr<std::unique_ptr<Authenticator>> SetUpAuth(
    const AuthOptions& options, ServerOptions* server);

}  // namespace actioncache::rpc

#endif  // ACTIONCACHE_RPC_AUTH_H_
