#include "server/credentials.h"

#include <arpa/inet.h>
#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/impl/server_builder_option.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace cellpath::server {
namespace {

// Largest PEM file read [bytes]: a long chain or CA bundle fits many times over.
constexpr std::uintmax_t kMaxPemBytes = 4 << 20;

// The content of the PEM file `path` given with `flag`, which must hold a block whose
// "-----BEGIN ...-----" line ends in `label` (e.g. "CERTIFICATE", "PRIVATE KEY").
absl::StatusOr<std::string> ReadPem(const std::string& flag, const std::string& path,
                                    const std::string& label) {
  struct stat info;
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    return absl::NotFoundError(absl::StrCat(flag, " '", path, "' is not a readable file"));
  }
  if (static_cast<std::uintmax_t>(info.st_size) > kMaxPemBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, " '", path, "' is larger than ", kMaxPemBytes, " bytes"));
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) return absl::NotFoundError(absl::StrCat(flag, " '", path, "' cannot be read"));
  std::string pem = text.str();
  // "-----BEGIN CERTIFICATE-----", "-----BEGIN EC PRIVATE KEY-----", ...
  bool found = false;
  for (std::size_t at = pem.find("-----BEGIN "); !found && at != std::string::npos;
       at = pem.find("-----BEGIN ", at + 1)) {
    const std::size_t end = pem.find("-----", at + 11);
    found = end != std::string::npos &&
            absl::EndsWith(absl::string_view(pem).substr(at, end - at), label);
  }
  if (!found) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, " '", path, "' is not a PEM file with a ", label, " block"));
  }
  return pem;
}

// Server reflection on the one builder it is set on, or off. Linking libgrpc++_reflection
// registers its plugin for every server of the process (a static initializer calls
// InitProtoReflectionServerBuilderPlugin), so "off" removes that plugin and "on" adds one.
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool enabled) : enabled_(enabled) {}
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    const std::string name = grpc::reflection::ProtoServerReflectionPlugin().name();
    std::erase_if(*plugins, [&](const std::unique_ptr<grpc::ServerBuilderPlugin>& plugin) {
      return plugin->name() == name;
    });
    if (enabled_)
      plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }

 private:
  bool enabled_;
};

}  // namespace

bool IsLoopbackAddress(const std::string& listen) {
  if (absl::StartsWith(listen, "unix:") || absl::StartsWith(listen, "unix-abstract:")) return true;
  std::string host;
  if (absl::StartsWith(listen, "[")) {
    const std::size_t close = listen.find(']');
    if (close == std::string::npos) return false;
    host = listen.substr(1, close - 1);
  } else {
    const std::size_t colon = listen.rfind(':');
    host = colon == std::string::npos ? listen : listen.substr(0, colon);
  }
  if (absl::EqualsIgnoreCase(host, "localhost")) return true;
  in_addr v4;
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6;
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;  // another name, an empty host (every interface), a scheme we do not know
}

void ServerSecurity::Apply(const std::string& listen, grpc::ServerBuilder* builder,
                           int* port) const {
  builder->AddListeningPort(listen, credentials, port);
  builder->SetOption(std::make_unique<ReflectionOption>(reflection));
}

absl::StatusOr<ServerSecurity> LoadServerSecurity(const SecurityOptions& options,
                                                  const std::string& listen) {
  const bool tls = !options.tls_cert.empty() || !options.tls_key.empty();
  if (tls && (options.tls_cert.empty() || options.tls_key.empty())) {
    return absl::InvalidArgumentError(
        absl::StrCat(options.tls_cert.empty() ? "--tls-key" : "--tls-cert", " needs ",
                     options.tls_cert.empty() ? "--tls-cert" : "--tls-key", " as well"));
  }
  if (!tls && !options.tls_client_ca.empty()) {
    return absl::InvalidArgumentError(
        "--tls-client-ca needs TLS: give --tls-cert FILE and --tls-key FILE as well");
  }
  if (tls && options.insecure) {
    return absl::InvalidArgumentError(
        "--insecure serves plaintext; it cannot go with --tls-cert and --tls-key");
  }
  if (!tls && !options.insecure && !IsLoopbackAddress(listen)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--listen ", listen,
        " is reachable beyond loopback and would serve plaintext: give --tls-cert FILE and "
        "--tls-key FILE, or --insecure to serve plaintext anyway (loopback: 127.0.0.0/8, "
        "[::1], localhost)"));
  }

  ServerSecurity security;
  security.tls = tls;
  security.reflection = options.reflection;
  if (tls) {
    absl::StatusOr<std::string> cert = ReadPem("--tls-cert", options.tls_cert, "CERTIFICATE");
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key = ReadPem("--tls-key", options.tls_key, "PRIVATE KEY");
    if (!key.ok()) return key.status();
    if (absl::StrContains(*key, "ENCRYPTED")) {
      return absl::InvalidArgumentError(
          absl::StrCat("--tls-key '", options.tls_key,
                       "' is encrypted; cellpathd needs the key without a passphrase (`openssl "
                       "pkey -in KEY -out PLAIN_KEY`, readable by cellpathd only)"));
    }
    grpc::SslServerCredentialsOptions ssl(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
    if (!options.tls_client_ca.empty()) {
      absl::StatusOr<std::string> ca =
          ReadPem("--tls-client-ca", options.tls_client_ca, "CERTIFICATE");
      if (!ca.ok()) return ca.status();
      ssl = grpc::SslServerCredentialsOptions(
          GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
      ssl.pem_root_certs = std::move(*ca);
    }
    ssl.pem_key_cert_pairs.push_back({std::move(*key), std::move(*cert)});
    security.credentials = grpc::SslServerCredentials(ssl);
  } else {
    security.credentials = grpc::InsecureServerCredentials();
  }

  if (options.token_file.empty()) {
    security.authenticator = std::make_shared<const Authenticator>();
  } else {
    absl::StatusOr<Authenticator> authenticator = Authenticator::FromTokenFile(options.token_file);
    if (!authenticator.ok()) {
      return absl::Status(authenticator.status().code(),
                          absl::StrCat("--token-file: ", authenticator.status().message()));
    }
    security.authenticator = std::make_shared<const Authenticator>(std::move(*authenticator));
  }
  return security;
}

}  // namespace cellpath::server
