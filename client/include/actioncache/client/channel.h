// Channels to the project's servers, and readiness probing.
#ifndef ACTIONCACHE_CLIENT_CHANNEL_H_
#define ACTIONCACHE_CLIENT_CHANNEL_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/time/time.h"

namespace actioncache::client {

struct ChannelOptions {
  // host:port of the server.
  std::string target;
  // Largest message either way; keep equal to the server's limit.
  int max_message_bytes = 16 << 20;
  // Keepalive ping interval on idle connections (the servers accept pings
  // every 10 s or slower), so a dead server is noticed within about
  // keepalive + keepalive_timeout.
  absl::Duration keepalive = absl::Seconds(20);
  absl::Duration keepalive_timeout = absl::Seconds(5);

  // TLS: PEM of the CA that signed the server's certificate; empty:
  // plaintext. LoadCredentialFiles fills the PEM fields from files.
  std::string tls_ca_pem;
  // Mutual TLS: this client's certificate chain and key (PEM).
  std::string tls_cert_pem;
  std::string tls_key_pem;
  // Name the server's certificate must carry, when it is not the target's
  // host (e.g. "localhost" for a target of 127.0.0.1:port).
  std::string tls_server_name;
  // Sent as "authorization: Bearer TOKEN" with every call (plaintext or
  // TLS); empty: none.
  std::string bearer_token;
};

// Where a client's credentials live; empty paths are skipped.
struct CredentialFiles {
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string bearer_token;  // a file holding the token (whitespace trimmed)
};

// Reads `files` into `options`; INVALID_ARGUMENT if one cannot be read.
absl::Status LoadCredentialFiles(const CredentialFiles& files,
                                 ChannelOptions* options);

std::shared_ptr<grpc::Channel> MakeChannel(const ChannelOptions& options);

// Polls grpc.health.v1 until `service` reports SERVING or `timeout` passes
// (then DEADLINE_EXCEEDED with the last status seen).
absl::Status WaitForServing(const std::shared_ptr<grpc::Channel>& channel,
                            const std::string& service, absl::Duration timeout);

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_CHANNEL_H_
