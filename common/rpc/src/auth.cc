#include "actioncache/rpc/auth.h"

#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "actioncache/common/read_file.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/server_runner.h"

namespace actioncache::rpc {
namespace {

// The first property `name` of the peer, or "".
std::string Property(const grpc::AuthContext& auth, const char* name) {
  std::vector<grpc::string_ref> values = auth.FindPropertyValues(name);
  return values.empty() ? "" : std::string(values[0].data(), values[0].size());
}

// The value of attribute `key` (e.g. "O") in an RFC 2253 subject such as
// "CN=arm-1,O=robot".
std::string SubjectAttribute(absl::string_view subject, absl::string_view key) {
  for (absl::string_view part : absl::StrSplit(subject, ',')) {
    part = absl::StripAsciiWhitespace(part);
    if (absl::ConsumePrefix(&part, key) && absl::ConsumePrefix(&part, "=")) {
      return std::string(part);
    }
  }
  return "";
}

// The token of an "authorization: Bearer TOKEN" header, or "".
std::string BearerToken(const grpc::ServerContextBase& ctx) {
  const auto& md = ctx.client_metadata();
  auto it = md.find("authorization");
  if (it == md.end()) return "";
  absl::string_view v(it->second.data(), it->second.size());
  return absl::ConsumePrefix(&v, "Bearer ") ? std::string(v) : "";
}

}  // namespace

absl::string_view RoleName(Role role) {
  switch (role) {
    case Role::kRobot: return "robot";
    case Role::kPolicyServer: return "policy_server";
    case Role::kAdmin: return "admin";
  }
  return "unknown";
}

absl::StatusOr<Role> ParseRole(absl::string_view name) {
  for (Role r : {Role::kRobot, Role::kPolicyServer, Role::kAdmin}) {
    if (name == RoleName(r)) return r;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown role '", name, "' (robot, policy_server or admin)"));
}

absl::StatusOr<std::unique_ptr<Authenticator>> Authenticator::Create(
    const AuthOptions& o) {
  std::unique_ptr<Authenticator> a(new Authenticator());
  a->allow_insecure_remote_ = o.allow_insecure_remote;
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    return absl::InvalidArgumentError("TLS needs both a certificate and a key");
  }
  if (!o.tls_client_ca_file.empty() && o.tls_cert_file.empty()) {
    return absl::InvalidArgumentError(
        "client certificates (--tls_client_ca) need TLS (--tls_cert, --tls_key)");
  }
  if (!o.tls_cert_file.empty()) {
    grpc::SslServerCredentialsOptions ssl(
        o.tls_client_ca_file.empty()
            ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
            : GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY);
    grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
    ASSIGN_OR_RETURN(pair.private_key, ReadFileToString(o.tls_key_file));
    ASSIGN_OR_RETURN(pair.cert_chain, ReadFileToString(o.tls_cert_file));
    ssl.pem_key_cert_pairs.push_back(std::move(pair));
    if (!o.tls_client_ca_file.empty()) {
      ASSIGN_OR_RETURN(ssl.pem_root_certs,
                       ReadFileToString(o.tls_client_ca_file));
      a->mtls_ = true;
    }
    a->tls_ = grpc::SslServerCredentials(ssl);
  }
  if (o.token_file.empty()) return a;
  ASSIGN_OR_RETURN(std::string text, ReadFileToString(o.token_file));
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_no;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f = absl::StrSplit(line, ' ', absl::SkipEmpty());
    absl::StatusOr<Role> role =
        f.size() == 3 ? ParseRole(f[2]) : absl::InvalidArgumentError("");
    if (!role.ok() || f[0].size() < 16) {
      return absl::InvalidArgumentError(absl::StrCat(
          o.token_file, ":", line_no,
          ": want TOKEN IDENTITY ROLE (a token of 16 or more characters; "
          "role robot, policy_server or admin)"));
    }
    a->tokens_[f[0]] = Principal{f[1], *role};
  }
  if (a->tokens_.empty()) {
    return absl::InvalidArgumentError(o.token_file + " lists no token");
  }
  return a;
}

std::shared_ptr<grpc::ServerCredentials> Authenticator::ServerCredentials()
    const {
  return tls_ ? tls_ : grpc::InsecureServerCredentials();
}

bool IsLoopbackAddress(absl::string_view listen) {
  absl::string_view host = listen;
  if (size_t colon = host.rfind(':'); colon != absl::string_view::npos) {
    host = host.substr(0, colon);
  }
  host = absl::StripPrefix(absl::StripSuffix(host, "]"), "[");
  return host == "localhost" || host == "::1" ||
         absl::StartsWith(host, "127.");
}

absl::Status Authenticator::CheckListen(absl::string_view listen) const {
  if (enabled() || allow_insecure_remote_ || IsLoopbackAddress(listen)) {
    return absl::OkStatus();
  }
  return absl::FailedPreconditionError(absl::StrCat(
      "refusing to listen on ", listen,
      " without authentication: give --token_file or --tls_client_ca "
      "(with --tls_cert and --tls_key), or --allow_insecure_remote"));
}

absl::StatusOr<Caller> Authenticator::FromCertificate(
    const grpc::AuthContext& auth) const {
  const std::string subject = Property(auth, GRPC_X509_SUBJECT_PROPERTY_NAME);
  Caller c;
  c.identity = Property(auth, GRPC_X509_CN_PROPERTY_NAME);
  absl::StatusOr<Role> role = ParseRole(SubjectAttribute(subject, "O"));
  if (c.identity.empty() || !role.ok()) {
    return absl::UnauthenticatedError(absl::StrCat(
        "client certificate '", subject,
        "' needs a CN (identity) and an O of robot, policy_server or admin"));
  }
  c.role = *role;
  return c;
}

absl::StatusOr<Caller> Authenticator::Authenticate(
    const grpc::ServerContextBase& ctx) const {
  if (!enabled()) return Caller{};
  if (const std::string token = BearerToken(ctx); !token.empty()) {
    auto it = tokens_.find(token);
    if (it == tokens_.end()) {
      return absl::UnauthenticatedError("unknown bearer token");
    }
    return Caller{it->second.identity, it->second.role};
  }
  std::shared_ptr<const grpc::AuthContext> auth = ctx.auth_context();
  if (mtls_ && auth && auth->IsPeerAuthenticated()) {
    return FromCertificate(*auth);
  }
  return absl::UnauthenticatedError(
      "this server needs a client certificate or a bearer token");
}

absl::StatusOr<Caller> Authenticator::Authorize(
    const grpc::ServerContextBase& ctx,
    std::initializer_list<Role> roles) const {
  ASSIGN_OR_RETURN(Caller c, Authenticate(ctx));
  if (!c.authenticated() || *c.role == Role::kAdmin) return c;
  for (Role r : roles) {
    if (*c.role == r) return c;
  }
  return absl::PermissionDeniedError(absl::StrCat(
      "'", c.identity, "' (", RoleName(*c.role), ") may not make this call"));
}

absl::StatusOr<std::unique_ptr<Authenticator>> SetUpAuth(
    const AuthOptions& options, ServerOptions* server) {
  ASSIGN_OR_RETURN(std::unique_ptr<Authenticator> auth,
                   Authenticator::Create(options));
  RETURN_IF_ERROR(auth->CheckListen(server->listen));
  server->credentials = auth->ServerCredentials();
  return auth;
}

}  // namespace actioncache::rpc
