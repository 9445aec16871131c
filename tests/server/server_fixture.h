#pragma once
// Test helpers: a real cellpathd server (CellpathServer) on 127.0.0.1 with a free port,
// clients through the generated stubs, and the in-process core pipeline to compare with.

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "cellpath/v1/cell_service.grpc.pb.h"
#include "cellpath/v1/kinematics_service.grpc.pb.h"
#include "cellpath/v1/trajectory_service.grpc.pb.h"
#include "server/server.h"

namespace cellpath::server {

/// The grpc.health.v1 status the server reports for `service` ("" = the whole server):
/// 1 SERVING, 2 NOT_SERVING, −1 when the call fails (health_reflection_test.cc).
int HealthStatus(std::shared_ptr<grpc::Channel> channel, const std::string& service = "");

}  // namespace cellpath::server

namespace cellpath::server::testing {

inline const std::string kSourceCells = std::string(CELLPATH_SOURCE_DIR) + "/cells";

/// How the clients of a TestServer reach it (security_test.cc: TLS, client certificates).
struct TestClientCredentials {
  /// Null: plaintext.
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  /// TLS: the name the server's certificate must carry (empty: the address's host).
  std::string server_name;
};

/// A server over `cells` on a free loopback port, with stubs.
class TestServer {
 public:
  /// Plaintext, no token, with server reflection (health_reflection_test.cc lists the
  /// services through the shared server; cellpathd's default is off).
  explicit TestServer(const std::string& cells = kSourceCells, ServerLimits limits = {})
      : TestServer(DefaultOptions(cells, limits), TestClientCredentials{}) {}

  /// A server with `options` on 127.0.0.1 and a free port (whatever options.listen says),
  /// its channel and stubs reaching it with `client`.
  explicit TestServer(ServerOptions options, TestClientCredentials client = {})
      : client_(std::move(client)) {
    options.listen = "127.0.0.1:0";
    absl::StatusOr<std::unique_ptr<CellpathServer>> server = CellpathServer::Start(options);
    EXPECT_TRUE(server.ok()) << server.status();
    if (!server.ok()) return;
    server_ = std::move(*server);
    address_ = "127.0.0.1:" + std::to_string(server_->port());
    channel_ = NewChannel();
    cells_ = v1::CellService::NewStub(channel_);
    trajectories_ = v1::TrajectoryService::NewStub(channel_);
    kinematics_ = v1::KinematicsService::NewStub(channel_);
  }

  static ServerOptions Options(const std::string& cells = kSourceCells, ServerLimits limits = {}) {
    return DefaultOptions(cells, limits);
  }
  static ServerOptions DefaultOptions(const std::string& cells = kSourceCells,
                                      ServerLimits limits = {}) {
    ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.cells = cells;
    options.limits = limits;
    options.security.reflection = true;
    return options;
  }

  /// A new channel with the server's client credentials.
  std::shared_ptr<grpc::Channel> NewChannel() const { return NewChannel(client_); }

  /// A new channel with other credentials.
  std::shared_ptr<grpc::Channel> NewChannel(const TestClientCredentials& client) const {
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(-1);
    if (!client.server_name.empty()) arguments.SetSslTargetNameOverride(client.server_name);
    return grpc::CreateCustomChannel(
        address_,
        client.credentials != nullptr ? client.credentials : grpc::InsecureChannelCredentials(),
        arguments);
  }

  CellpathServer& server() { return *server_; }
  const std::string& address() const { return address_; }
  v1::CellService::Stub& cells() { return *cells_; }
  v1::TrajectoryService::Stub& trajectories() { return *trajectories_; }
  v1::KinematicsService::Stub& kinematics() { return *kinematics_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }

 private:
  TestClientCredentials client_;
  std::unique_ptr<CellpathServer> server_;
  std::string address_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CellService::Stub> cells_;
  std::unique_ptr<v1::TrajectoryService::Stub> trajectories_;
  std::unique_ptr<v1::KinematicsService::Stub> kinematics_;
};

/// The server over the repository's cells/, shared by the tests of one executable.
inline TestServer& SharedServer() {
  static TestServer* server = new TestServer();
  return *server;
}

/// Everything a PlanToolpath stream delivered.
struct PlanResult {
  grpc::Status status;
  v1::PlanHeader header;
  /// Every chunk's samples, their columns appended (sample_count: the total; with the
  /// chunks' waypoint positions and corners).
  v1::SampleChunk samples;
  std::vector<v1::Event> events;
  v1::PlanSummary summary;
  int headers = 0, chunks = 0, summaries = 0;
  size_t max_chunk = 0;
  bool ordered = true;  // header first, summary last, chunks contiguous
};

inline PlanResult Plan(v1::TrajectoryService::Stub& stub, const v1::PlanToolpathRequest& request,
                       std::chrono::milliseconds deadline = std::chrono::milliseconds(0),
                       grpc::ClientContext* context_in = nullptr) {
  PlanResult result;
  grpc::ClientContext own;
  grpc::ClientContext& context = context_in != nullptr ? *context_in : own;
  if (deadline.count() > 0) context.set_deadline(std::chrono::system_clock::now() + deadline);
  std::unique_ptr<grpc::ClientReader<v1::PlanToolpathResponse>> reader =
      stub.PlanToolpath(&context, request);
  v1::PlanToolpathResponse message;
  while (reader->Read(&message)) {
    switch (message.content_case()) {
      case v1::PlanToolpathResponse::kHeader:
        result.ordered = result.ordered && result.headers == 0 && result.chunks == 0;
        result.header = message.header();
        ++result.headers;
        break;
      case v1::PlanToolpathResponse::kSampleChunk: {
        const v1::SampleChunk& chunk = message.sample_chunk();
        const int total = result.samples.sample_count() + chunk.sample_count();
        result.ordered = result.ordered && result.headers == 1 && result.summaries == 0 &&
                         chunk.first_sample_index() == result.samples.sample_count() &&
                         chunk.times_s_size() == chunk.sample_count();
        result.max_chunk = std::max(result.max_chunk, static_cast<size_t>(chunk.sample_count()));
        result.samples.MergeFrom(chunk);  // appends every column
        result.samples.set_first_sample_index(0);
        result.samples.set_sample_count(total);
        ++result.chunks;
      } break;
      case v1::PlanToolpathResponse::kEvent:
        result.ordered = result.ordered && result.summaries == 0;
        result.events.push_back(message.event());
        break;
      case v1::PlanToolpathResponse::kSummary:
        result.summary = message.summary();
        // The corners came with the chunks (merged into `samples`): where a whole summary
        // has them.
        result.ordered = result.ordered && result.summary.trajectory().corners_size() == 0 &&
                         result.summary.corner_count() == result.samples.corners_size();
        *result.summary.mutable_trajectory()->mutable_corners() = result.samples.corners();
        ++result.summaries;
        break;
      case v1::PlanToolpathResponse::CONTENT_NOT_SET:
        result.ordered = false;
        break;
    }
  }
  result.status = reader->Finish();
  return result;
}

inline v1::PlanToolpathRequest CellToolpathRequest(const std::string& cell,
                                                   const std::string& toolpath) {
  v1::PlanToolpathRequest request;
  request.set_cell_id(cell);
  request.set_cell_toolpath_name(toolpath);
  return request;
}

inline v1::PlanToolpathRequest FileRequest(const std::string& cell, const std::string& name,
                                           const std::string& content) {
  v1::PlanToolpathRequest request;
  request.set_cell_id(cell);
  request.mutable_toolpath_file()->set_file_name(name);
  request.mutable_toolpath_file()->set_content(content);
  return request;
}

/// A pose CSV of `moves` 1 mm moves zig-zagging over the paper cell's blank (base frame).
inline std::string LongPoseCsv(int moves) {
  std::string csv =
      "# frame: base\n# feed_mm_per_s: 80\nx_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n";
  csv.reserve(static_cast<size_t>(moves) * 40);
  for (int i = 0; i <= moves; ++i) {
    const double x = 560.0 + (i % 30), y = 15.0 + 0.5 * ((i / 30) % 40);
    csv += std::to_string(x) + "," + std::to_string(y) + ",704,5,-30,10\n";
  }
  return csv;
}

/// A fresh folder under the system's temp folder, removed with the object.
class TempFolder {
 public:
  TempFolder() {
    std::random_device device;
    path_ = std::filesystem::temp_directory_path() /
            ("cellpath_server_test_" + std::to_string(device()) + std::to_string(device()));
    std::filesystem::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code error;
    std::filesystem::remove_all(path_, error);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// A cells root in `folder` with a copy of cells/paper (its meshes reached through a
/// symbolic link `meshes` beside the root, as the cell's ../../meshes package says).
inline std::string CopyPaperCell(const TempFolder& folder) {
  namespace fs = std::filesystem;
  const fs::path root = folder.path() / "cells";
  fs::create_directories(root);
  fs::copy(kSourceCells + "/paper", root / "paper", fs::copy_options::recursive);
  fs::create_directory_symlink(fs::path(CELLPATH_SOURCE_DIR) / "meshes", folder.path() / "meshes");
  return root.string();
}

/// The text of the file at `path` (empty when it cannot be read).
inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// A binary STL of a rippled 0.1 m square sheet cut into cells² squares of two triangles.
inline void WriteSheetStl(const std::filesystem::path& path, int cells) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = "cellpath test sheet";
  out.write(header, sizeof header);
  const std::uint32_t count = static_cast<std::uint32_t>(2 * cells * cells);
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  const float step = 0.1f / static_cast<float>(cells);
  const auto corner = [&](int i, int j) {
    return std::array<float, 3>{
        step * static_cast<float>(i) - 0.05f, step * static_cast<float>(j) - 0.05f,
        static_cast<float>(0.002 * std::sin(0.37 * i) * std::cos(0.23 * j))};
  };
  const float normal[3] = {0, 0, 1};
  const std::uint16_t attributes = 0;
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const std::array<std::array<float, 3>, 4> p = {corner(i, j), corner(i + 1, j),
                                                     corner(i + 1, j + 1), corner(i, j + 1)};
      for (const std::array<int, 3>& t : {std::array{0, 1, 2}, std::array{0, 2, 3}}) {
        out.write(reinterpret_cast<const char*>(normal), sizeof normal);
        for (int k : t) {
          out.write(reinterpret_cast<const char*>(p[static_cast<size_t>(k)].data()),
                    3 * sizeof(float));
        }
        out.write(reinterpret_cast<const char*>(&attributes), sizeof attributes);
      }
    }
  }
}

/// A copy of the cell `paper` under `root` named `id` whose workpiece is a sheet of
/// 2·cells² triangles (a large one takes seconds to load: its collision tree is built).
inline void AddSheetCell(const std::string& root, const std::string& id, int cells) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(root) / id;
  fs::copy(fs::path(root) / "paper", folder, fs::copy_options::recursive);
  WriteSheetStl(folder / "sheet.stl", cells);
  std::string yaml = ReadFile(folder / "cell.yaml");
  const std::string mesh = "package://cellpath_meshes/workpieces/paper_blank.stl";
  yaml.replace(yaml.find(mesh), mesh.size(), "sheet.stl");
  WriteFile(folder / "cell.yaml", yaml);
}

}  // namespace cellpath::server::testing
