#include "client/rpc.h"

#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <utility>
#include <vector>

#include <grpc/support/log.h>
#include <grpcpp/support/client_interceptor.h>

#include "cellpath/v1/cell_service.grpc.pb.h"

namespace cellpath::client {
namespace {

// Debian's system store of CA certificates (ca-certificates, update-ca-certificates).
constexpr char kSystemRoots[] = "/etc/ssl/certs/ca-certificates.crt";
// Largest PEM or token file read [bytes].
constexpr std::streamsize kMaxFileBytes = 4 << 20;

// The content of `path` (given with `flag`), or an error message naming both.
bool ReadFile(const std::string& flag, const std::string& path, std::string* content,
              std::string* error) {
  struct stat info;
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    *error = flag + " " + path + ": not a readable file";
    return false;
  }
  if (info.st_size > kMaxFileBytes) {
    *error = flag + " " + path + ": larger than " + std::to_string(kMaxFileBytes) + " bytes";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) {
    *error = flag + " " + path + ": cannot be read";
    return false;
  }
  *content = text.str();
  return true;
}

std::string Trim(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

// Empty when `token` can travel in an HTTP/2 header, else why not (never the token).
std::string TokenProblem(const std::string& token) {
  for (const char c : token) {
    if (c < 0x21 || c > 0x7E) return "holds a character a token cannot have (space or not ASCII)";
  }
  return "";
}

// Adds `authorization: Bearer <token>` to every call of a channel.
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(const std::string* header) : header_(header) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace("authorization", *header_);
    }
    methods->Proceed();
  }

 private:
  const std::string* header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(std::string token) : header_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(&header_);
  }

 private:
  std::string header_;
};

bool Contains(const std::string& text, const char* word) {
  return text.find(word) != std::string::npos;
}

// What to tell the user when a server answered at `options.server` but the connection failed
// with `detail` (gRPC's last connection error), or empty when nothing seems to answer there
// (refused, unreachable, no such host).
std::string HandshakeAdvice(const ConnectionOptions& options, const std::string& detail) {
  const std::string& server = options.server;
  if (Contains(detail, "wrong version number") || Contains(detail, "packet length too long") ||
      Contains(detail, "record layer failure")) {
    return "the TLS handshake with " + server +
           " failed: the server does not speak TLS (drop --tls, --tls-ca, --tls-cert)";
  }
  if (Contains(detail, "certificate verify failed") || Contains(detail, "Peer name") ||
      Contains(detail, "peer name")) {
    return "the TLS handshake with " + server +
           " failed: the server's certificate is not signed by " +
           (options.tls_ca.empty() ? "a CA of the system's store"
                                   : "a CA of --tls-ca " + options.tls_ca) +
           " or does not name the host; pass --tls-ca FILE with the CA that signed it, or "
           "--tls-server-name NAME with a name it carries";
  }
  if (Contains(detail, "andshake") || Contains(detail, "SSL") || Contains(detail, "ssl") ||
      Contains(detail, "Socket closed") || Contains(detail, "Connection reset") ||
      Contains(detail, "End of TCP stream")) {
    if (!options.tls) {
      return "the server at " + server +
             " closed the connection: it probably serves TLS; pass --tls-ca FILE (its CA) or --tls";
    }
    return "the TLS handshake with " + server +
           " failed: the server closed the connection; it probably requires a client "
           "certificate signed by its CA: pass --tls-cert FILE --tls-key FILE" +
           (options.tls_cert.empty() ? "" : " (the server refused " + options.tls_cert + ")");
  }
  return "";
}

// The text of a failed channel's last connection error, which a call on it carries: a GetCell
// without a cell id, which a server that answers after all refuses at once, doing nothing.
std::string ConnectionFailure(const std::shared_ptr<grpc::Channel>& channel) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(1));
  v1::GetCellRequest request;
  v1::GetCellResponse response;
  return v1::CellService::NewStub(channel)->GetCell(&context, request, &response).error_message();
}

// gRPC's own log lines ("Handshake failed with fatal error ...") would repeat, less clearly,
// what the CLI reports; GRPC_VERBOSITY set in the environment keeps them.
void QuietGrpcLog(gpr_log_func_args*) {}

}  // namespace

std::string ConnectionFromFlags(const Flags& flags, ConnectionOptions* options) {
  options->server = flags.Get("--server", kDefaultServer);
  options->tls_ca = flags.Get("--tls-ca");
  options->tls_cert = flags.Get("--tls-cert");
  options->tls_key = flags.Get("--tls-key");
  options->server_name = flags.Get("--tls-server-name");
  if (options->tls_cert.empty() != options->tls_key.empty()) {
    return options->tls_cert.empty() ? "--tls-key needs --tls-cert as well"
                                     : "--tls-cert needs --tls-key as well";
  }
  options->tls = flags.Has("--tls") || !options->tls_ca.empty() || !options->tls_cert.empty();
  if (!options->server_name.empty() && !options->tls) {
    return "--tls-server-name needs TLS: give --tls or --tls-ca FILE as well";
  }
  options->token.clear();
  options->token_source.clear();
  if (flags.Has("--token-file")) {
    const std::string path = flags.Get("--token-file");
    std::string content, error;
    if (!ReadFile("--token-file", path, &content, &error)) return error;
    std::istringstream lines(content);
    for (std::string line; options->token.empty() && std::getline(lines, line);) {
      line = Trim(line);
      if (!line.empty() && line[0] != '#') options->token = line;
    }
    if (options->token.empty()) return "--token-file " + path + ": holds no token";
    options->token_source = "--token-file " + path;
  } else if (const char* environment = std::getenv("CELLPATH_TOKEN")) {
    options->token = Trim(environment);
    options->token_source = "CELLPATH_TOKEN";
  }
  if (const std::string problem = TokenProblem(options->token); !problem.empty()) {
    return "the token of " + options->token_source + " " + problem;
  }
  return "";
}

std::shared_ptr<grpc::Channel> Connect(const ConnectionOptions& options,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error, int* exit_code) {
  *exit_code = kExitBadInput;
  if (std::getenv("GRPC_VERBOSITY") == nullptr) gpr_set_log_function(QuietGrpcLog);
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(64 << 20);
  arguments.SetMaxSendMessageSize(128 << 20);
  // A plan streams chunks of ~250 kB: a receive window of a few chunks keeps the server
  // writing instead of waiting for window updates (gRPC starts at 64 kB and probes upward).
  arguments.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca.empty()) {
      if (!ReadFile("--tls-ca", options.tls_ca, &ssl.pem_root_certs, error)) return nullptr;
    } else {
      std::string ignored;
      if (!ReadFile("--tls", kSystemRoots, &ssl.pem_root_certs, &ignored)) {
        ssl.pem_root_certs.clear();  // gRPC's own roots (GRPC_DEFAULT_SSL_ROOTS_FILE_PATH)
      }
    }
    if (!options.tls_cert.empty()) {
      if (!ReadFile("--tls-cert", options.tls_cert, &ssl.pem_cert_chain, error)) return nullptr;
      if (!ReadFile("--tls-key", options.tls_key, &ssl.pem_private_key, error)) return nullptr;
    }
    credentials = grpc::SslCredentials(ssl);
    if (!options.server_name.empty()) arguments.SetSslTargetNameOverride(options.server_name);
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  if (!options.token.empty()) {
    interceptors.push_back(std::make_unique<TokenInterceptorFactory>(options.token));
  }
  std::shared_ptr<grpc::Channel> channel = grpc::experimental::CreateCustomChannelWithInterceptors(
      options.server, credentials, arguments, std::move(interceptors));
  // Wait for the connection; at each failure, ask why: a refused connection may succeed once
  // the server is up, a failed TLS handshake will not, so it ends the wait at once.
  const auto deadline = std::chrono::system_clock::now() + connect_timeout;
  for (grpc_connectivity_state state = channel->GetState(true);;) {
    if (state == GRPC_CHANNEL_READY) return channel;
    if (state == GRPC_CHANNEL_TRANSIENT_FAILURE) {
      const std::string detail = ConnectionFailure(channel);
      if (std::string advice = HandshakeAdvice(options, detail); !advice.empty()) {
        *error = std::move(advice);
        return nullptr;
      }
    }
    if (!channel->WaitForStateChange(state, deadline)) break;
    state = channel->GetState(true);
  }
  *exit_code = kExitUnreachable;
  *error = "no cellpathd answers at " + options.server + " (start it with `cellpathd --listen " +
           options.server + " --cells cells/` or pass --server)";
  return nullptr;
}

std::shared_ptr<grpc::Channel> Connect(const Flags& flags,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error, int* exit_code) {
  ConnectionOptions options;
  if (std::string problem = ConnectionFromFlags(flags, &options); !problem.empty()) {
    *error = std::move(problem);
    *exit_code = kExitBadInput;
    return nullptr;
  }
  return Connect(options, connect_timeout, error, exit_code);
}

std::shared_ptr<grpc::Channel> Connect(const std::string& address,
                                       std::chrono::milliseconds connect_timeout,
                                       std::string* error) {
  ConnectionOptions options;
  options.server = address;
  int exit_code = 0;
  return Connect(options, connect_timeout, error, &exit_code);
}
const char* StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    default:
      return "UNKNOWN";
  }
}

int ExitCodeFor(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::FAILED_PRECONDITION:  // e.g. a cell's load past the load budget
      // A budget of the server's that is full now, or a load that the server tries again
      // ("retry later"); else a request beyond a limit (too many moves, too large a
      // message) or a real precondition, which no retry cures.
      return Contains(status.error_message(), "retry later") ? kExitNotFinished : kExitBadInput;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kExitDeadline;
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::UNKNOWN:
      return kExitNotFinished;
    case grpc::StatusCode::UNAVAILABLE:
      break;
    default:
      return kExitBadInput;
  }
  // A handshake that failed after Connect (not a server that went away: "Socket closed").
  const std::string& detail = status.error_message();
  return Contains(detail, "andshake") || Contains(detail, "SSL_ERROR") ? kExitBadInput
                                                                       : kExitUnreachable;
}

int Fail(const grpc::Status& status) {
  std::cerr << "cellpath: " << status.error_message() << " (" << StatusCodeName(status.error_code())
            << ")";
  if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED &&
      !Contains(status.error_message(), "--token-file")) {
    std::cerr << ": pass the server's token with --token-file FILE or CELLPATH_TOKEN";
  }
  std::cerr << "\n";
  return ExitCodeFor(status);
}

int Fail(const std::string& message, int code) {
  std::cerr << "cellpath: " << message << "\n";
  return code;
}

}  // namespace cellpath::client
