// Transport security and authentication of cellpathd (server/credentials.h, server/auth.h)
// and the scrub of server paths from the messages clients receive (server/status.h): real
// servers, in process and the cellpathd binary, with certificates made by openssl at test
// time (tests/common/test_certificates.h).

#include <google/protobuf/unknown_field_set.h>
#include <grpcpp/generic/generic_stub.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "server/auth.h"
#include "server/credentials.h"
#include "server/status.h"
#include "tests/common/cellpathd_process.h"
#include "tests/common/test_certificates.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

namespace fs = std::filesystem;
using cellpath::testing::Certificates;
using cellpath::testing::ReadTextFile;
using cellpath::testing::TestCertificates;
using testing::CellToolpathRequest;
using testing::kSourceCells;
using testing::Plan;
using testing::PlanResult;
using testing::SharedServer;
using testing::TempFolder;
using testing::TestClientCredentials;
using testing::TestServer;

constexpr auto kCallDeadline = std::chrono::seconds(10);

void WriteFile(const fs::path& path, const std::string& content) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << content;
}

std::shared_ptr<grpc::ChannelCredentials> Tls(const std::string& ca, const std::string& cert = "",
                                              const std::string& key = "") {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadTextFile(ca);
  if (!cert.empty()) {
    ssl.pem_cert_chain = ReadTextFile(cert);
    ssl.pem_private_key = ReadTextFile(key);
  }
  return grpc::SslCredentials(ssl);
}

TestClientCredentials Client(std::shared_ptr<grpc::ChannelCredentials> credentials) {
  TestClientCredentials client;
  client.credentials = std::move(credentials);
  return client;
}

ServerOptions TlsOptions(const TestCertificates& certificates) {
  ServerOptions options = TestServer::DefaultOptions();
  options.security.tls_cert = certificates.server_cert;
  options.security.tls_key = certificates.server_key;
  return options;
}

grpc::Status ListCells(std::shared_ptr<grpc::Channel> channel, const std::string& token = "",
                       v1::ListCellsResponse* response_out = nullptr) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  v1::ListCellsResponse response;
  const grpc::Status status =
      v1::CellService::NewStub(channel)->ListCells(&context, v1::ListCellsRequest(), &response);
  if (response_out != nullptr) *response_out = response;
  return status;
}

// GetCell of a cell that does not exist: NOT_FOUND once the call reached the service (no
// cell loads), UNAVAILABLE when the channel cannot connect, UNAUTHENTICATED without a token.
grpc::Status Knock(std::shared_ptr<grpc::Channel> channel) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
  v1::GetCellRequest request;
  request.set_cell_id("no_such_cell");
  v1::GetCellResponse response;
  return v1::CellService::NewStub(channel)->GetCell(&context, request, &response);
}

bool Reaches(std::shared_ptr<grpc::Channel> channel) {
  return Knock(channel).error_code() == grpc::StatusCode::NOT_FOUND;
}

grpc::ByteBuffer Buffer(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

bool Await(grpc::CompletionQueue* cq, intptr_t expected) {
  void* tag = nullptr;
  bool ok = false;
  EXPECT_TRUE(cq->Next(&tag, &ok));
  EXPECT_EQ(tag, reinterpret_cast<void*>(expected));
  return ok;
}

// ServerReflectionInfo{list_services}: the service names, or the failed call's status.
grpc::Status ReflectionServices(std::shared_ptr<grpc::Channel> channel,
                                std::vector<std::string>* names) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
  grpc::CompletionQueue cq;
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  call->StartCall(reinterpret_cast<void*>(1));
  Await(&cq, 1);
  call->Write(Buffer(std::string("\x3a\x00", 2)), reinterpret_cast<void*>(2));  // field 7: ""
  Await(&cq, 2);
  call->WritesDone(reinterpret_cast<void*>(3));
  Await(&cq, 3);
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(4));
  const bool read = Await(&cq, 4);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  Await(&cq, 5);
  if (!status.ok() || !read) return status;
  std::vector<grpc::Slice> slices;
  EXPECT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices)
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // ServerReflectionResponse{list_services_response (6): {service (1): {name (1)}}}.
  google::protobuf::UnknownFieldSet top;
  EXPECT_TRUE(top.ParseFromString(bytes));
  for (int i = 0; i < top.field_count(); ++i) {
    if (top.field(i).number() != 6) continue;
    google::protobuf::UnknownFieldSet list;
    EXPECT_TRUE(list.ParseFromString(top.field(i).length_delimited()));
    for (int k = 0; k < list.field_count(); ++k) {
      google::protobuf::UnknownFieldSet service;
      EXPECT_TRUE(service.ParseFromString(list.field(k).length_delimited()));
      for (int n = 0; n < service.field_count(); ++n) {
        if (service.field(n).number() == 1) names->push_back(service.field(n).length_delimited());
      }
    }
  }
  return status;
}

std::shared_ptr<grpc::Channel> PlaintextChannel(const std::string& address) {
  return grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
}

std::chrono::milliseconds Scaled(int ms) {
  return std::chrono::milliseconds(static_cast<int>(ms * CELLPATH_SLOWDOWN));
}

// ---------------------------------------------------------------------------------------------
// The listen rule and the options.

TEST(ListenRuleTest, LoopbackIs127Slash8AndIpv6LoopbackAndLocalhostAndUnixSockets) {
  for (const char* address : {"127.0.0.1:50051", "127.0.0.1:0", "127.1.2.3:7", "localhost:50051",
                              "LOCALHOST:1", "[::1]:50051", "[::ffff:127.0.0.1]:5",
                              "unix:/tmp/cellpathd.sock", "unix-abstract:cellpathd"}) {
    EXPECT_TRUE(IsLoopbackAddress(address)) << address;
  }
  for (const char* address :
       {"0.0.0.0:50051", "[::]:50051", ":50051", "10.0.0.5:50051", "128.0.0.1:1", "192.168.1.2:0",
        "[::2]:1", "[::ffff:10.0.0.1]:5", "example.com:50051", "localhost.example.com:1",
        "dns:///localhost:50051", "ipv4:127.0.0.1:5", "[::1", ""}) {
    EXPECT_FALSE(IsLoopbackAddress(address)) << address;
  }
}

TEST(ListenRuleTest, PlaintextBeyondLoopbackNeedsInsecure) {
  SecurityOptions options;
  absl::StatusOr<ServerSecurity> refused = LoadServerSecurity(options, "0.0.0.0:50051");
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("--insecure"), std::string::npos) << refused.status();
  EXPECT_NE(refused.status().message().find("--tls-cert"), std::string::npos) << refused.status();
  EXPECT_FALSE(LoadServerSecurity(options, "[::]:50051").ok());
  EXPECT_TRUE(LoadServerSecurity(options, "127.0.0.1:50051").ok());
  options.insecure = true;
  EXPECT_TRUE(LoadServerSecurity(options, "0.0.0.0:50051").ok());
}

TEST(SecurityOptionsTest, BadCombinationsAndFilesAreRefusedNamingTheFlag) {
  const TestCertificates& certificates = Certificates();
  ASSERT_TRUE(certificates.ok);
  const auto refused = [](const SecurityOptions& options, const std::string& words) {
    absl::StatusOr<ServerSecurity> security = LoadServerSecurity(options, "127.0.0.1:0");
    EXPECT_FALSE(security.ok()) << words;
    if (!security.ok()) {
      EXPECT_NE(security.status().message().find(words), std::string::npos) << security.status();
    }
  };
  SecurityOptions cert_only;
  cert_only.tls_cert = certificates.server_cert;
  refused(cert_only, "--tls-cert needs --tls-key");
  SecurityOptions key_only;
  key_only.tls_key = certificates.server_key;
  refused(key_only, "--tls-key needs --tls-cert");
  SecurityOptions ca_only;
  ca_only.tls_client_ca = certificates.ca;
  refused(ca_only, "--tls-client-ca needs TLS");
  SecurityOptions both = TlsOptions(certificates).security;
  both.insecure = true;
  refused(both, "--insecure");
  SecurityOptions swapped = TlsOptions(certificates).security;
  std::swap(swapped.tls_cert, swapped.tls_key);
  refused(swapped, "--tls-cert '" + certificates.server_key + "' is not a PEM file");
  SecurityOptions missing = TlsOptions(certificates).security;
  missing.tls_key = certificates.folder.string() + "/nothing.key";
  refused(missing, "--tls-key");
  TempFolder folder;
  SecurityOptions encrypted = TlsOptions(certificates).security;
  encrypted.tls_key = (folder.path() / "encrypted.key").string();
  ASSERT_EQ(std::system(("openssl pkey -in '" + certificates.server_key +
                         "' -aes256 -passout pass:secret1234 -out '" + encrypted.tls_key + "'")
                            .c_str()),
            0);
  refused(encrypted, "is encrypted");
  SecurityOptions no_tokens;
  no_tokens.token_file = (folder.path() / "tokens").string();
  WriteFile(no_tokens.token_file, "# none yet\n\n");
  refused(no_tokens, "--token-file: token file");
  ServerOptions server = TlsOptions(certificates);
  server.security.tls_client_ca = certificates.ca;
  server.security.token_file = (folder.path() / "good_tokens").string();
  WriteFile(server.security.token_file, "0123456789abcdef0123\n");
  EXPECT_TRUE(LoadServerSecurity(server.security, "127.0.0.1:0").ok());
}

// ---------------------------------------------------------------------------------------------
// Tokens.

TEST(AuthenticatorTest, ReadsOneTokenPerLineSkippingCommentsAndBlankLines) {
  TempFolder folder;
  const std::string path = (folder.path() / "tokens").string();
  WriteFile(path, "# cellpathd tokens\n\n  first-token-0123456789  \nsecond-token-abcdefghij\n");
  absl::StatusOr<Authenticator> authenticator = Authenticator::FromTokenFile(path);
  ASSERT_TRUE(authenticator.ok()) << authenticator.status();
  EXPECT_TRUE(authenticator->required());
  EXPECT_EQ(authenticator->token_count(), 2u);
  EXPECT_TRUE(authenticator->Accepts("first-token-0123456789"));
  EXPECT_TRUE(authenticator->Accepts("second-token-abcdefghij"));
  for (const char* wrong :
       {"", "first-token-012345678", "first-token-01234567890", "First-token-0123456789",
        "first-token-0123456789 ", "# cellpathd tokens", "second-token-abcdefghij\n"}) {
    EXPECT_FALSE(authenticator->Accepts(wrong)) << "'" << wrong << "'";
  }
  // A single token is a file of one line.
  WriteFile(path, "only-token-0123456789");
  ASSERT_TRUE(Authenticator::FromTokenFile(path).ok());
  EXPECT_TRUE(Authenticator::FromTokenFile(path)->Accepts("only-token-0123456789"));
}

TEST(AuthenticatorTest, BadTokensAreRefusedNamingTheLineButNotTheToken) {
  TempFolder folder;
  const std::string path = (folder.path() / "tokens").string();
  WriteFile(path, "good-token-0123456789\n# comment\nshort-secret\n");
  absl::StatusOr<Authenticator> authenticator = Authenticator::FromTokenFile(path);
  ASSERT_FALSE(authenticator.ok());
  EXPECT_NE(authenticator.status().message().find("line 3"), std::string::npos)
      << authenticator.status();
  EXPECT_EQ(authenticator.status().message().find("short-secret"), std::string::npos);
  WriteFile(path, "a token with spaces 0123456789\n");
  authenticator = Authenticator::FromTokenFile(path);
  ASSERT_FALSE(authenticator.ok());
  EXPECT_EQ(authenticator.status().message().find("spaces 0123"), std::string::npos);
  EXPECT_FALSE(Authenticator::FromTokenFile((folder.path() / "missing").string()).ok());
  EXPECT_FALSE(Authenticator().required());
  EXPECT_FALSE(Authenticator::FromTokens({}).ok());
}

// The token check of every cellpath.v1 method: none, a wrong one and a malformed header are
// UNAUTHENTICATED without any token in the message; the right one passes.
TEST(TokenTest, EveryCellpathMethodNeedsTheTokenAndNoMessageRepeatsOne) {
  TempFolder folder;
  const std::string kToken = "right-token-4f1c2a9e7d3b", kOther = "other-token-0a1b2c3d4e5f";
  const std::string kWrong = "wrong-token-77aa88bb99cc";
  // The paper cell alone: ListCells loads every cell.
  ServerOptions options = TestServer::DefaultOptions(testing::CopyPaperCell(folder));
  options.security.token_file = (folder.path() / "tokens").string();
  WriteFile(options.security.token_file, "# two tokens\n" + kToken + "\n" + kOther + "\n");
  TestServer server(options, TestClientCredentials{});
  ASSERT_NE(server.channel(), nullptr);

  // Metadata to send: none, a wrong token, no scheme, a lower-case scheme with the right token.
  struct Case {
    std::string name, header;
    bool accepted;
  };
  const std::vector<Case> cases = {{"none", "", false},
                                   {"wrong", "Bearer " + kWrong, false},
                                   {"no scheme", kToken, false},
                                   {"basic", "Basic " + kToken, false},
                                   {"right", "Bearer " + kToken, true},
                                   {"second", "bearer " + kOther, true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto prepare = [&](grpc::ClientContext* context) {
      context->set_deadline(std::chrono::system_clock::now() + kCallDeadline);
      if (!c.header.empty()) context->AddMetadata("authorization", c.header);
    };
    std::vector<std::pair<std::string, grpc::Status>> statuses;
    {
      grpc::ClientContext context;
      prepare(&context);
      v1::ListCellsResponse response;
      statuses.emplace_back("ListCells",
                            server.cells().ListCells(&context, v1::ListCellsRequest(), &response));
    }
    {
      grpc::ClientContext context;
      prepare(&context);
      v1::GetCellRequest request;
      request.set_cell_id("paper");
      v1::GetCellResponse response;
      statuses.emplace_back("GetCell", server.cells().GetCell(&context, request, &response));
    }
    {
      grpc::ClientContext context;
      prepare(&context);
      v1::SolveInverseKinematicsRequest request;
      request.set_cell_id("paper");
      request.set_frame(v1::FRAME_BASE);
      v1::ToolPose* pose = request.mutable_tcp_pose();
      pose->mutable_position()->set_x_mm(560);
      pose->mutable_position()->set_y_mm(15);
      pose->mutable_position()->set_z_mm(704);
      pose->mutable_paper_angles()->set_alpha_deg(5);
      pose->mutable_paper_angles()->set_beta_deg(-30);
      pose->mutable_paper_angles()->set_gamma_deg(10);
      v1::SolveInverseKinematicsResponse response;
      statuses.emplace_back("SolveInverseKinematics", server.kinematics().SolveInverseKinematics(
                                                          &context, request, &response));
    }
    {
      grpc::ClientContext context;
      prepare(&context);
      statuses.emplace_back(
          "PlanToolpath",
          Plan(server.trajectories(), CellToolpathRequest("paper", "table1"), {}, &context).status);
    }
    {
      grpc::ClientContext context;
      prepare(&context);
      v1::ValidateTrajectoryResponse response;
      auto writer = server.trajectories().ValidateTrajectory(&context, &response);
      v1::ValidateTrajectoryRequest request;
      request.mutable_settings()->set_cell_id("paper");
      writer->Write(request);
      writer->WritesDone();
      statuses.emplace_back("ValidateTrajectory", writer->Finish());
    }
    for (const auto& [method, status] : statuses) {
      SCOPED_TRACE(method);
      if (c.accepted) {
        EXPECT_NE(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << status.error_message();
        // ValidateTrajectory without samples is refused for that, after the token passed.
        if (method != "ValidateTrajectory") {
          EXPECT_TRUE(status.ok()) << status.error_message();
        }
        continue;
      }
      EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << status.error_message();
      EXPECT_FALSE(status.error_message().empty());
      for (const std::string& token : {kToken, kOther, kWrong}) {
        EXPECT_EQ(status.error_message().find(token), std::string::npos) << status.error_message();
      }
    }
  }
}

TEST(TokenTest, HealthCheckingNeedsNoToken) {
  TempFolder folder;
  ServerOptions options = TestServer::DefaultOptions();
  options.security.token_file = (folder.path() / "tokens").string();
  WriteFile(options.security.token_file, "health-token-0123456789\n");
  TestServer server(options, TestClientCredentials{});
  EXPECT_EQ(Knock(server.channel()).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(HealthStatus(server.channel()), 1);
}

// ---------------------------------------------------------------------------------------------
// TLS and client certificates.

TEST(TlsTest, PlanToolpathThroughTlsEqualsThePlaintextOne) {
  const TestCertificates& certificates = Certificates();
  ASSERT_TRUE(certificates.ok);
  TestServer tls(TlsOptions(certificates), Client(Tls(certificates.ca)));
  const v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  const PlanResult secure = Plan(tls.trajectories(), request);
  const PlanResult plain = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(secure.status.ok()) << secure.status.error_message();
  ASSERT_TRUE(plain.status.ok()) << plain.status.error_message();
  EXPECT_GT(secure.samples.sample_count(), 100);
  EXPECT_EQ(secure.header.SerializeAsString(), plain.header.SerializeAsString());
  EXPECT_EQ(secure.samples.SerializeAsString(), plain.samples.SerializeAsString());
  EXPECT_EQ(secure.summary.SerializeAsString(), plain.summary.SerializeAsString());
  ASSERT_EQ(secure.events.size(), plain.events.size());
  for (size_t i = 0; i < secure.events.size(); ++i) {
    EXPECT_EQ(secure.events[i].SerializeAsString(), plain.events[i].SerializeAsString()) << i;
  }
  // It is TLS: a plaintext client gets nothing, nor one that trusts another CA; the server's
  // certificate names localhost as well.
  EXPECT_EQ(Knock(PlaintextChannel(tls.address())).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(Knock(tls.NewChannel(Client(Tls(certificates.other_ca)))).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(Reaches(grpc::CreateChannel("localhost:" + std::to_string(tls.server().port()),
                                          Tls(certificates.ca))));
}

TEST(TlsTest, ClientCertificatesAreRequiredAndVerifiedWithTlsClientCa) {
  const TestCertificates& certificates = Certificates();
  ASSERT_TRUE(certificates.ok);
  ServerOptions options = TlsOptions(certificates);
  options.security.tls_client_ca = certificates.ca;
  TestServer server(
      options, Client(Tls(certificates.ca, certificates.client_cert, certificates.client_key)));
  EXPECT_TRUE(Reaches(server.channel()));
  const grpc::Status none = Knock(server.NewChannel(Client(Tls(certificates.ca))));
  EXPECT_EQ(none.error_code(), grpc::StatusCode::UNAVAILABLE) << none.error_message();
  const grpc::Status wrong_ca = Knock(server.NewChannel(
      Client(Tls(certificates.ca, certificates.other_client_cert, certificates.other_client_key))));
  EXPECT_EQ(wrong_ca.error_code(), grpc::StatusCode::UNAVAILABLE) << wrong_ca.error_message();
  // Without --tls-client-ca a client certificate is neither needed nor checked.
  TestServer open(TlsOptions(certificates), Client(Tls(certificates.ca)));
  EXPECT_TRUE(Reaches(open.channel()));
}

// ---------------------------------------------------------------------------------------------
// Reflection.

TEST(ReflectionTest, OffByDefaultOnWhenAskedFor) {
  ServerOptions options = TestServer::DefaultOptions();
  options.security = SecurityOptions();  // cellpathd's defaults
  TestServer quiet(options, TestClientCredentials{});
  std::vector<std::string> names;
  EXPECT_EQ(ReflectionServices(quiet.channel(), &names).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_TRUE(names.empty());
  EXPECT_TRUE(Reaches(quiet.channel()));

  options.security.reflection = true;
  TestServer talkative(options, TestClientCredentials{});
  ASSERT_TRUE(ReflectionServices(talkative.channel(), &names).ok());
  EXPECT_NE(std::find(names.begin(), names.end(), "cellpath.v1.TrajectoryService"), names.end());
  // Switched on for that server only: the first still has none.
  names.clear();
  EXPECT_EQ(ReflectionServices(quiet.channel(), &names).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
}

// ---------------------------------------------------------------------------------------------
// The cellpathd binary.

TEST(CellpathdSecurityTest, ListeningBeyondLoopbackWithoutTlsNeedsInsecure) {
  const cellpath::testing::CellpathdExit refused = cellpath::testing::RunCellpathd(
      CELLPATHD, {"--listen", "0.0.0.0:0", "--cells", kSourceCells}, Scaled(10000));
  EXPECT_NE(refused.exit_code, 0) << refused.output;
  EXPECT_NE(refused.exit_code, -1) << "cellpathd started: " << refused.output;
  EXPECT_NE(refused.output.find("beyond loopback"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("--insecure"), std::string::npos) << refused.output;

  cellpath::testing::CellpathdProcess insecure(CELLPATHD, kSourceCells,
                                               {"--listen", "0.0.0.0:0", "--insecure"});
  ASSERT_GT(insecure.port(), 0);
  EXPECT_TRUE(Reaches(PlaintextChannel(insecure.address())));

  const TestCertificates& certificates = Certificates();
  ASSERT_TRUE(certificates.ok);
  cellpath::testing::CellpathdProcess tls(
      CELLPATHD, kSourceCells,
      {"--listen", "0.0.0.0:0", "--tls-cert", certificates.server_cert, "--tls-key",
       certificates.server_key});
  ASSERT_GT(tls.port(), 0);
  EXPECT_TRUE(Reaches(grpc::CreateChannel(tls.address(), Tls(certificates.ca))));
}

TEST(CellpathdSecurityTest, BadSecurityFlagsStopTheStartWithAMessage) {
  const auto run = [](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--cells", kSourceCells};
    args.insert(args.end(), extra.begin(), extra.end());
    return cellpath::testing::RunCellpathd(CELLPATHD, args, Scaled(10000));
  };
  const TestCertificates& certificates = Certificates();
  ASSERT_TRUE(certificates.ok);
  cellpath::testing::CellpathdExit r = run({"--tls-cert", certificates.server_cert});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--tls-cert needs --tls-key"), std::string::npos) << r.output;
  r = run({"--token-file", "/nonexistent/tokens"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--token-file"), std::string::npos) << r.output;
  r = run({"--tls-cert", certificates.server_cert, "--tls-key", certificates.client_key});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot listen"), std::string::npos) << r.output;
}

TEST(CellpathdSecurityTest, ReflectionIsOffUnlessReflectionIsGiven) {
  cellpath::testing::CellpathdProcess plain(CELLPATHD, kSourceCells);
  ASSERT_GT(plain.port(), 0);
  std::vector<std::string> names;
  EXPECT_EQ(ReflectionServices(PlaintextChannel(plain.address()), &names).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_EQ(HealthStatus(PlaintextChannel(plain.address())), 1);

  cellpath::testing::CellpathdProcess reflecting(CELLPATHD, kSourceCells, {"--reflection"});
  ASSERT_GT(reflecting.port(), 0);
  ASSERT_TRUE(ReflectionServices(PlaintextChannel(reflecting.address()), &names).ok());
  for (const char* expected : {"cellpath.v1.CellService", "cellpath.v1.TrajectoryService",
                               "cellpath.v1.KinematicsService", "grpc.health.v1.Health"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

// ---------------------------------------------------------------------------------------------
// No absolute server path in what a client receives.

TEST(ScrubPathsTest, PathsUnderTheRootBecomeRelativeOthersNeutral) {
  const std::vector<std::string> roots = {"/srv/cells", "/srv/cells/nested/", "/opt/other"};
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"URDF file '/srv/cells/paper/robot/kr6.urdf' cannot be read",
       "URDF file 'paper/robot/kr6.urdf' cannot be read"},
      {"/srv/cells/paper/cell.yaml:12: robot.urdf must be a string",
       "paper/cell.yaml:12: robot.urdf must be a string"},
      {"octomap_path '/srv/cells/nested/x/env.bt' does not exist",
       "octomap_path 'x/env.bt' does not exist"},
      {"cells root \"/srv/cells\" is empty", "cells root \"<cells root>\" is empty"},
      {"mesh '/srv/cells2/meshes/link1.stl': bad",
       "mesh '<outside the cells root>/link1.stl': bad"},
      {"cannot open [/home/user/secret/meshes/a b.stl]",
       "cannot open [<outside the cells root>/a b.stl]"},
      {"mesh file:///usr/share/meshes/x.dae, and (/etc/passwd) x=/var/tmp/",
       "mesh file://<outside the cells root>/x.dae, and (<outside the cells root>/passwd) "
       "x=<outside the cells root>/tmp"},
      {"/opt/other/cell/urdf: bad", "cell/urdf: bad"},
      {"mesh 'package://cellpath_meshes/tools/holder.stl' at 80 mm/s, 1/2 of a / b",
       "mesh 'package://cellpath_meshes/tools/holder.stl' at 80 mm/s, 1/2 of a / b"},
      {"no path here", "no path here"},
      {"", ""}};
  for (const auto& [message, expected] : cases) {
    EXPECT_EQ(ScrubPaths(message, roots), expected) << message;
  }
}

TEST(ScrubPathsTest, ToGrpcStatusScrubsTheRootsOfLiveServersOnly) {
  const absl::Status status =
      absl::NotFoundError("URDF file '/tmp/cellpath_scrub_root/paper/robot/kr6.urdf' missing");
  {
    MessageRoot root("/tmp/cellpath_scrub_root");
    EXPECT_EQ(ToGrpcStatus(status).error_message(), "URDF file 'paper/robot/kr6.urdf' missing");
    EXPECT_EQ(ToGrpcStatus(status).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  EXPECT_EQ(ToGrpcStatus(status).error_message(),
            "URDF file '<outside the cells root>/kr6.urdf' missing");
}

// Slashes that begin an absolute path in `message`, once the scrub's own labels are removed:
// a '/' that follows neither a word character nor ':' or '/' (units, relative paths and
// URIs do), followed by a name.
bool HasAbsolutePath(std::string message) {
  for (const std::string& label :
       {std::string(kOutsideRootLabel) + "/", std::string("<cells root>")}) {
    for (size_t at; (at = message.find(label)) != std::string::npos;)
      message.erase(at, label.size());
  }
  static const std::regex kAbsolute(R"((^|[^A-Za-z0-9_.:/\-])/[^\s/'"])");
  return std::regex_search(message, kAbsolute);
}

TEST(ScrubPathsTest, NoFileErrorAClientReceivesNamesAnAbsoluteServerPath) {
  TempFolder folder;
  const fs::path root = testing::CopyPaperCell(folder);
  const fs::path paper = root / "paper";
  const std::string yaml = ReadTextFile((paper / "cell.yaml").string());
  const auto variant = [&](const std::string& name, const std::string& from,
                           const std::string& to) {
    fs::copy(paper, root / name, fs::copy_options::recursive);
    std::string text = yaml;
    if (!from.empty()) {
      const size_t at = text.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      text.replace(at, from.size(), to);
    }
    WriteFile(root / name / "cell.yaml", text);
  };
  // A missing URDF; a URDF that is not XML; a mesh of the cell that is not a mesh; a mesh in
  // a package folder outside the root that is not one; a package folder that does not exist;
  // a cell.yaml that is not YAML; a missing OctoMap; a missing cell toolpath file.
  variant("missing_urdf", "", "");
  fs::remove(root / "missing_urdf" / "robot" / "kr6_r900.urdf");
  variant("bad_urdf", "", "");
  WriteFile(root / "bad_urdf" / "robot" / "kr6_r900.urdf", "<robot name='x'><link name=");
  variant("bad_mesh", "mesh: package://cellpath_meshes/workpieces/paper_blank.stl",
          "mesh: blank.stl");
  WriteFile(root / "bad_mesh" / "blank.stl", "");
  variant("bad_package_mesh", "cellpath_meshes: ../../meshes",
          "cellpath_meshes: ../../meshes\n    outside: ../../outside");
  {
    std::string text = ReadTextFile((root / "bad_package_mesh" / "cell.yaml").string());
    const std::string from = "mesh: package://cellpath_meshes/workpieces/paper_blank.stl";
    text.replace(text.find(from), from.size(), "mesh: package://outside/blank.stl");
    // A binary STL header that promises 1000 triangles and holds none.
    WriteFile(folder.path() / "outside" / "blank.stl",
              std::string(80, 'x') + std::string("\xe8\x03\x00\x00", 4));
    WriteFile(root / "bad_package_mesh" / "cell.yaml", text);
  }
  variant("missing_package", "cellpath_meshes: ../../meshes", "cellpath_meshes: ../../nowhere");
  variant("bad_yaml", "", "");
  WriteFile(root / "bad_yaml" / "cell.yaml", "name: bad_yaml\nrobot: [unclosed\n  urdf: {\n");
  variant("missing_octomap", "allowed_collisions: []",
          "environment:\n  octomap: environment/missing.bt\n\nallowed_collisions: []");
  variant("bad_octomap", "allowed_collisions: []",
          "environment:\n  octomap: environment/bad.bt\n\nallowed_collisions: []");
  WriteFile(root / "bad_octomap" / "environment" / "bad.bt", "# Octomap OcTree binary file\nx\n");
  variant("outside_octomap", "cellpath_meshes: ../../meshes",
          "cellpath_meshes: ../../meshes\n    outside: ../../outside");
  {
    std::string text = ReadTextFile((root / "outside_octomap" / "cell.yaml").string());
    const std::string from = "allowed_collisions: []";
    text.replace(text.find(from), from.size(),
                 "environment:\n  octomap: package://outside/bad.bt\n\nallowed_collisions: []");
    WriteFile(root / "outside_octomap" / "cell.yaml", text);
    WriteFile(folder.path() / "outside" / "bad.bt", "not an octomap\n");
  }
  variant("missing_toolpath", "file: toolpaths/table3.csv", "file: toolpaths/gone.csv");
  fs::remove(root / "missing_toolpath" / "toolpaths" / "table3.csv");
  WriteFile(paper / "toolpaths" / "bad.csv", "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n1,2\n");

  ServerOptions options = TestServer::DefaultOptions(root.string());
  TestServer server(options, TestClientCredentials{});
  ASSERT_NE(server.channel(), nullptr);
  std::vector<std::pair<std::string, std::string>> messages;  // what, message
  const auto get = [&](const std::string& cell) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
    v1::GetCellRequest request;
    request.set_cell_id(cell);
    v1::GetCellResponse response;
    const grpc::Status status = server.cells().GetCell(&context, request, &response);
    EXPECT_FALSE(status.ok()) << cell;
    messages.emplace_back("GetCell " + cell, status.error_message());
  };
  for (const char* cell :
       {"missing_urdf", "bad_urdf", "bad_mesh", "bad_package_mesh", "missing_package", "bad_yaml",
        "missing_octomap", "bad_octomap", "outside_octomap", "nope"}) {
    get(cell);
  }
  v1::ListCellsResponse listed;
  ASSERT_TRUE(ListCells(server.channel(), "", &listed).ok());
  int load_errors = 0;
  for (const v1::CellSummary& cell : listed.cells()) {
    if (cell.load_error().empty()) continue;
    ++load_errors;
    messages.emplace_back("ListCells " + cell.cell_id(), cell.load_error());
  }
  // A listing never loads a cell: it shows the failed loads of the nine cells tried above
  // (missing_toolpath was not tried yet).
  EXPECT_EQ(load_errors, 9);
  const auto plan = [&](const std::string& what, v1::PlanToolpathRequest request) {
    const PlanResult result = Plan(server.trajectories(), request, kCallDeadline);
    EXPECT_FALSE(result.status.ok()) << what;
    messages.emplace_back("PlanToolpath " + what, result.status.error_message());
  };
  for (const char* path : {"toolpaths/missing.csv", "toolpaths/bad.csv", "/etc/passwd",
                           "../bad_mesh/blank.stl", "toolpaths", "cell.yaml"}) {
    v1::PlanToolpathRequest request;
    request.set_cell_id("paper");
    request.set_toolpath_path(path);
    plan(std::string("toolpath_path ") + path, request);
  }
  plan("missing cell toolpath", CellToolpathRequest("missing_toolpath", "table3"));

  ASSERT_GE(messages.size(), 20u);
  const std::string root_text = fs::canonical(root).string();
  for (const auto& [what, message] : messages) {
    SCOPED_TRACE(what);
    EXPECT_FALSE(message.empty());
    EXPECT_EQ(message.find(root_text), std::string::npos) << message;
    EXPECT_EQ(message.find(folder.path().string()), std::string::npos) << message;
    EXPECT_EQ(message.find(CELLPATH_SOURCE_DIR), std::string::npos) << message;
    EXPECT_FALSE(HasAbsolutePath(message)) << message;
  }
  // Files are named relative to the cells root.
  const auto message_of = [&](const std::string& what) {
    for (const auto& [w, m] : messages) {
      if (w == what) return m;
    }
    return std::string();
  };
  EXPECT_NE(message_of("GetCell bad_urdf").find("'bad_urdf/robot/kr6_r900.urdf'"),
            std::string::npos)
      << message_of("GetCell bad_urdf");
  EXPECT_NE(message_of("GetCell bad_octomap").find("'bad_octomap/environment/bad.bt'"),
            std::string::npos)
      << message_of("GetCell bad_octomap");
  // ... and files outside it by their name alone.
  EXPECT_NE(message_of("GetCell outside_octomap").find("'<outside the cells root>/bad.bt'"),
            std::string::npos)
      << message_of("GetCell outside_octomap");
}

}  // namespace
}  // namespace cellpath::server
