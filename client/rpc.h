#pragma once
// The client's side of the cellpath.v1 API: one channel to cellpathd (plaintext or TLS, with a
// client certificate and a bearer token when the server asks for them), exit codes from gRPC
// status codes, and the shared printing of failures.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "client/flags.h"

namespace cellpath::client {

/// Exit codes of every `cellpath` command.
inline constexpr int kExitPass = 0;         ///< the program passed (or the query answered)
inline constexpr int kExitViolation = 1;    ///< the program has violations (error events)
inline constexpr int kExitBadInput = 2;     ///< bad input: the message names what and where
inline constexpr int kExitUnreachable = 3;  ///< no server at --server (or it went away)
/// The server could not finish the request now: busy (a budget full, "retry later"), the
/// call was cancelled by the server, or an internal error. Trying again later may succeed,
/// unlike after kExitBadInput.
inline constexpr int kExitNotFinished = 4;
/// The deadline passed before the request finished: the client's (--timeout) or the
/// server's time limit (cellpathd --max-request-s, DEADLINE_EXCEEDED either way). What was
/// written (--out, --json) is marked incomplete. A longer --timeout, a faster server or a
/// shorter program may finish.
inline constexpr int kExitDeadline = 5;
/// The user stopped the command (SIGINT, Ctrl-C): the call was cancelled and what was
/// written (--out, --json) is marked incomplete. 128 + SIGINT, as shells report it.
inline constexpr int kExitInterrupted = 130;

/// Default address of cellpathd.
inline constexpr char kDefaultServer[] = "127.0.0.1:50051";

/// The flags of every command that say how to reach cellpathd (flags.h accepts them for
/// every command), for the usage texts.
inline constexpr char kConnectionUsage[] =
    "connection (every command):\n"
    "  --server ADDR           cellpathd's address (default 127.0.0.1:50051)\n"
    "  --tls                   TLS, the server's certificate checked against the system's CA\n"
    "                          certificates (/etc/ssl/certs/ca-certificates.crt)\n"
    "  --tls-ca FILE           TLS, the server's certificate checked against FILE's (PEM)\n"
    "  --tls-cert FILE --tls-key FILE\n"
    "                          a client certificate and its key (PEM) for servers that ask\n"
    "                          for one (cellpathd --tls-client-ca); implies TLS\n"
    "  --tls-server-name NAME  the name the server's certificate must carry (default: the\n"
    "                          host of --server)\n"
    "  --token-file FILE       the bearer token (the file's first line) for servers started\n"
    "                          with --token-file; otherwise the CELLPATH_TOKEN environment\n"
    "                          variable. Never on the command line: ps shows it.\n";

/// How to reach cellpathd, from the flags of kConnectionUsage.
struct ConnectionOptions {
  std::string server = kDefaultServer;
  bool tls = false;      ///< --tls, or implied by --tls-ca / --tls-cert
  std::string tls_ca;    ///< PEM file; empty: the system's CA certificates
  std::string tls_cert;  ///< PEM files of a client certificate (both or neither)
  std::string tls_key;
  std::string server_name;   ///< --tls-server-name
  std::string token;         ///< sent as `authorization: Bearer <token>` when not empty
  std::string token_source;  ///< "--token-file FILE" or "CELLPATH_TOKEN", for messages
};

/// The options of `flags` (and CELLPATH_TOKEN). Returns an error message naming the flag
/// (never a token), or empty.
std::string ConnectionFromFlags(const Flags& flags, ConnectionOptions* options);

/// A channel to options.server whose connection is established within `connect_timeout`,
/// with TLS and the token as `options` say. Null when it fails, with *error saying why and
/// what to pass, and *exit_code: kExitBadInput for bad files or a TLS handshake that fails
/// (a server answers, but not with what the flags expect), kExitUnreachable when nothing
/// answers.
std::shared_ptr<grpc::Channel> Connect(const ConnectionOptions& options,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error, int* exit_code);

/// Connect with the options of `flags` (ConnectionFromFlags); a bad flag is kExitBadInput.
std::shared_ptr<grpc::Channel> Connect(const Flags& flags,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error, int* exit_code);

/// A plaintext channel to `address` without a token (ConnectionOptions{address}); null (and
/// *error set) when no server answers there.
std::shared_ptr<grpc::Channel> Connect(const std::string& address,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error);

/// The exit code for a failed call: kExitDeadline for DEADLINE_EXCEEDED; kExitNotFinished
/// for a busy server or a cell load the server will try again (RESOURCE_EXHAUSTED or
/// FAILED_PRECONDITION saying "retry later"), CANCELLED, ABORTED, INTERNAL and UNKNOWN;
/// kExitUnreachable for UNAVAILABLE
/// (the server is gone) unless the TLS handshake failed, kExitBadInput for every other code (the
/// message says what and where; UNAUTHENTICATED: which token to pass).
int ExitCodeFor(const grpc::Status& status);

/// Prints `cellpath: <message> (<CODE>)` on stderr and returns ExitCodeFor(status).
int Fail(const grpc::Status& status);

/// Prints `cellpath: <message>` on stderr and returns `code`.
int Fail(const std::string& message, int code = kExitBadInput);

/// Name of a gRPC status code, e.g. "INVALID_ARGUMENT".
const char* StatusCodeName(grpc::StatusCode code);

}  // namespace cellpath::client
