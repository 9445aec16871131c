#pragma once
// cellpathd's transport security: TLS from PEM files, client certificates (mTLS), the bearer
// tokens of auth.h, the rule that plaintext stays on loopback unless --insecure says
// otherwise, and server reflection (off unless asked for). server.cc needs one call:
//
//   absl::StatusOr<ServerSecurity> security = LoadServerSecurity(options.security,
//                                                                options.listen);
//   security->AddListeningPort(options.listen, &builder, &port);  // and reflection

#include <memory>
#include <string>

#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>

#include "absl/status/statusor.h"
#include "server/auth.h"

namespace cellpath::server {

/// cellpathd's security flags (main.cc), as ServerOptions::security.
struct SecurityOptions {
  /// PEM certificate chain (--tls-cert) and private key (--tls-key): serve TLS. Both or
  /// neither.
  std::string tls_cert;
  std::string tls_key;
  /// PEM CA certificates (--tls-client-ca): require a client certificate signed by one of
  /// them (mTLS). Needs TLS.
  std::string tls_client_ca;
  /// Bearer tokens (--token-file, auth.h): every cellpath.v1 call must carry one.
  std::string token_file;
  /// Serve plaintext beyond loopback (--insecure). Without TLS, a listening address other
  /// than 127.0.0.0/8, ::1, localhost or a unix: socket is refused unless this is set.
  bool insecure = false;
  /// Serve grpc.reflection.v1alpha.ServerReflection (--reflection).
  bool reflection = false;
};

/// True when `listen` (a gRPC listening address: host:port, [v6]:port, unix:path) can only
/// be reached from this machine: 127.0.0.0/8, ::1 (also as ::ffff:127.x.y.z), localhost, or
/// a unix: / unix-abstract: socket. Everything else (0.0.0.0, [::], an empty host, another
/// name or address) is beyond loopback.
bool IsLoopbackAddress(const std::string& listen);

/// What a server needs to be built with SecurityOptions: its credentials, its token check
/// and whether it serves reflection.
struct ServerSecurity {
  std::shared_ptr<grpc::ServerCredentials> credentials;
  /// Accepts every call without --token-file. Shared with the services.
  std::shared_ptr<const Authenticator> authenticator;
  bool tls = false;
  bool reflection = false;

  /// Adds `listen` with the credentials to `builder` (`port` receives the bound port), and
  /// the reflection service when asked for, else none (for this builder only, whatever
  /// other servers of the process do).
  void Apply(const std::string& listen, grpc::ServerBuilder* builder, int* port) const;
};

/// Reads and checks the files `options` names and the listen rule. @returns
/// InvalidArgumentError naming the flag for a bad combination (--tls-cert without --tls-key,
/// --tls-client-ca without TLS, --insecure with TLS) or for plaintext beyond loopback
/// without --insecure; NotFoundError / InvalidArgumentError naming the flag and file for a
/// file that cannot be read or is not what it should be (PEM, tokens).
absl::StatusOr<ServerSecurity> LoadServerSecurity(const SecurityOptions& options,
                                                  const std::string& listen);

}  // namespace cellpath::server
