#include "actioncache/rpc/auth_flags.h"

#include <string>

#include "absl/flags/flag.h"

ABSL_FLAG(std::string, tls_cert, "",
          "TLS: PEM file of this server's certificate chain (with --tls_key)");
ABSL_FLAG(std::string, tls_key, "", "TLS: PEM file of this server's private key");
ABSL_FLAG(std::string, tls_client_ca, "",
          "mutual TLS: PEM file of the CA whose client certificates are "
          "accepted; identity = the certificate's CN, role = its O (robot, "
          "policy_server or admin)");
ABSL_FLAG(std::string, token_file, "",
          "bearer tokens, one 'TOKEN IDENTITY ROLE' per line; callers send "
          "'authorization: Bearer TOKEN'");
ABSL_FLAG(bool, allow_insecure_remote, false,
          "listen beyond loopback without authentication (development only)");

namespace actioncache::rpc {

AuthOptions AuthOptionsFromFlags() {
  AuthOptions o;
  o.tls_cert_file = absl::GetFlag(FLAGS_tls_cert);
  o.tls_key_file = absl::GetFlag(FLAGS_tls_key);
  o.tls_client_ca_file = absl::GetFlag(FLAGS_tls_client_ca);
  o.token_file = absl::GetFlag(FLAGS_token_file);
  o.allow_insecure_remote = absl::GetFlag(FLAGS_allow_insecure_remote);
  return o;
}

}  // namespace actioncache::rpc
