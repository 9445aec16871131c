#pragma once
// Certificates for the TLS tests, made at test time with the `openssl` command (Debian's
// openssl package, scripts/install-deps): a CA, a server certificate for 127.0.0.1 and
// localhost, a client certificate, and a second CA with a client certificate of its own (the
// wrong CA for the server). EC P-256 keys, valid for two days, in a fresh temp folder that
// is removed when the test program exits.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace cellpath::testing {

struct TestCertificates {
  std::filesystem::path folder;
  std::string ca;  ///< PEM file paths
  std::string server_cert, server_key;
  std::string client_cert, client_key;
  std::string other_ca, other_client_cert, other_client_key;
  bool ok = false;

  ~TestCertificates() {
    std::error_code error;
    if (!folder.empty()) std::filesystem::remove_all(folder, error);
  }
};

inline std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The certificates, made on first use (about 0.5 s).
inline const TestCertificates& Certificates() {
  static const std::unique_ptr<TestCertificates> certificates([] {
    namespace fs = std::filesystem;
    auto* c = new TestCertificates();
    std::random_device device;
    c->folder = fs::temp_directory_path() /
                ("cellpath_certs_" + std::to_string(device()) + std::to_string(device()));
    fs::create_directories(c->folder);
    const std::string dir = c->folder.string();
    std::ofstream(c->folder / "openssl.cnf") <<
        R"([req]
distinguished_name = dn
prompt = no
[dn]
CN = cellpath-test
[ca_ext]
basicConstraints = critical,CA:TRUE
keyUsage = critical,keyCertSign,cRLSign
subjectKeyIdentifier = hash
[server_ext]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature,keyEncipherment
extendedKeyUsage = serverAuth
subjectAltName = IP:127.0.0.1,DNS:localhost
authorityKeyIdentifier = keyid
[client_ext]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature
extendedKeyUsage = clientAuth
authorityKeyIdentifier = keyid
)";
    const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const auto ca = [&](const std::string& name) {
      return "openssl req -x509 -config openssl.cnf -extensions ca_ext" + key + " -keyout " + name +
             ".key -out " + name + ".pem -days 2 -subj /CN=" + name + " && ";
    };
    const auto leaf = [&](const std::string& name, const std::string& issuer,
                          const std::string& extensions, int serial) {
      return "openssl req -new -config openssl.cnf" + key + " -keyout " + name + ".key -out " +
             name + ".csr -subj /CN=" + (extensions == "server_ext" ? "localhost" : name) +
             " && openssl x509 -req -in " + name + ".csr -CA " + issuer + ".pem -CAkey " + issuer +
             ".key -set_serial " + std::to_string(serial) +
             " -days 2 -extfile openssl.cnf -extensions " + extensions + " -out " + name +
             ".pem && ";
    };
    const std::string script = "cd '" + dir + "' && " + ca("ca") + ca("other_ca") +
                               leaf("server", "ca", "server_ext", 2) +
                               leaf("client", "ca", "client_ext", 3) +
                               leaf("other_client", "other_ca", "client_ext", 4) + "true";
    const std::string command = "(" + script + ") > '" + dir + "/openssl.log' 2>&1";
    c->ok = std::system(command.c_str()) == 0;
    EXPECT_TRUE(c->ok) << "openssl failed (is the openssl package installed?):\n"
                       << ReadTextFile(dir + "/openssl.log");
    const auto path = [&](const std::string& name) { return (c->folder / name).string(); };
    c->ca = path("ca.pem");
    c->server_cert = path("server.pem");
    c->server_key = path("server.key");
    c->client_cert = path("client.pem");
    c->client_key = path("client.key");
    c->other_ca = path("other_ca.pem");
    c->other_client_cert = path("other_client.pem");
    c->other_client_key = path("other_client.key");
    return c;
  }());
  return *certificates;
}

}  // namespace cellpath::testing
