// Hostile meshes on a real server (issue 10, item 1): a request's own workpiece mesh
// (options.workpiece.mesh) and a cell's mesh are parsed under limits (core/scene/
// mesh_sandbox.h). Each hostile mesh gets a clear status naming it, quickly; the server
// stays healthy, serves a good request right after, and no mesh worker is left running.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_replace.h"
#include "tests/core/scene/hostile_meshes.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

namespace fs = std::filesystem;
namespace hostile = cellpath::testing;  // the meshes of tests/core/scene/hostile_meshes.h
using Clock = std::chrono::steady_clock;
using testing::CellToolpathRequest;
using testing::Plan;
using testing::PlanResult;

const std::chrono::milliseconds kQuick(2000 * CELLPATH_SLOWDOWN);
// A parse stopped by a CPU limit of 1 s (2 s for a worker) on a busy machine.
const std::chrono::milliseconds kSlowStop(10000 * CELLPATH_SLOWDOWN);

// A server over `cells` with these mesh limits, on a free loopback port.
class MeshServer {
 public:
  explicit MeshServer(const std::string& cells = testing::kSourceCells,
                      core::MeshSandboxLimits limits = {}, double cell_load_s = 120) {
    ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.cells = cells;
    options.mesh_limits = limits;
    options.cell_cache.load_budget_s = cell_load_s;
    absl::StatusOr<std::unique_ptr<CellpathServer>> server = CellpathServer::Start(options);
    EXPECT_TRUE(server.ok()) << server.status();
    if (!server.ok()) return;
    server_ = std::move(*server);
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(-1);
    channel_ = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(server_->port()),
                                         grpc::InsecureChannelCredentials(), arguments);
    stub_ = v1::TrajectoryService::NewStub(channel_);
    // Loaded before the clock runs in ExpectHealthy.
    EXPECT_TRUE(server_->cells().Get("paper").ok());
  }

  CellpathServer& server() { return *server_; }
  v1::TrajectoryService::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }

  // The server has stopped the work (no handler running, no mesh worker alive), is healthy
  // and plans a good request at once. The client may see its deadline before the handler has
  // killed and reaped its worker: that takes a few milliseconds more.
  void ExpectHealthy(const std::string& after) {
    SCOPED_TRACE("after " + after);
    const Clock::time_point until = Clock::now() + kQuick;
    while (
        (server_->active_trajectory_calls() != 0 || server_->mesh_sandbox().live_workers() != 0) &&
        Clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_EQ(server_->active_trajectory_calls(), 0);
    EXPECT_EQ(server_->mesh_sandbox().live_workers(), 0);
    const Clock::time_point start = Clock::now();
    const PlanResult good = Plan(*stub_, CellToolpathRequest("paper", "table1"));
    EXPECT_TRUE(good.status.ok()) << good.status.error_message();
    EXPECT_TRUE(good.summary.pass());
    EXPECT_LT(Clock::now() - start, std::chrono::seconds(1 * CELLPATH_SLOWDOWN));
    EXPECT_EQ(HealthStatus(channel_), 1);
  }

 private:
  std::unique_ptr<CellpathServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::TrajectoryService::Stub> stub_;
};

v1::PlanToolpathRequest WithMesh(const std::string& name, const std::string& content) {
  v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table1");
  v1::Mesh* mesh = request.mutable_options()->mutable_workpiece()->mutable_mesh();
  mesh->set_file_name(name);
  mesh->set_content(content);
  return request;
}

TEST(HostileMeshTest, EachHostileRequestMeshIsAnInvalidArgumentNamingIt) {
  core::MeshSandboxLimits limits;
  limits.cpu_seconds = 1;
  MeshServer server(testing::kSourceCells, limits);
  struct Case {
    std::string name, content, fragment;
    bool parsed = false;  // past the format checks: stopped in its worker
  };
  const std::vector<Case> cases = {
      // The findings: a crash, a wedge, 4 GB of memory, each from a few bytes.
      {"deep.dae", hostile::NestedCollada(8000), "XML elements nested more than 256 deep"},
      {"deeper.dae", hostile::NestedCollada(100000), "XML elements nested more than 256 deep"},
      {"wedge.ply", hostile::PlyWithoutEndHeader(), "the PLY header ends without an end_header"},
      {"huge.ply", hostile::PlyClaimingVertices(std::uint64_t{1} << 30),
       "declares 1073741824 vertices, more than the 10000000 allowed"},
      {"short.ply", hostile::BinaryPly(-6), "binary PLY element 'face' 0 of 1 is cut off"},
      {"long.ply", hostile::BinaryPly(4), "the binary PLY elements end here"},
      {"list.ply", hostile::BinaryPly(0, "uint", 0xfffffff0u), "is cut off"},
      // OBJ states no counts: assimp's own checks, in a worker.
      {"billion.obj", hostile::ObjWithIndex(1000000000), "vertex index out of range", true},
      {"negative.obj", hostile::ObjWithIndex(-5), "vertex index out of range", true},
      {"zero.obj", hostile::ObjWithIndex(0), "Invalid face index", true},
      {"facets.stl", hostile::StlClaimingFacets(0xffffffffu),
       "binary STL header states 4294967295 facets"},
      // Past the format checks: a crash and a CPU hog, stopped in their worker.
      {"chain.dae", hostile::InstanceChainCollada(50000),
       "the mesh parser crashed (SIGSEGV; e.g. a file nested too deeply)", true},
      {"slow.obj", hostile::SlowObj(), " s of CPU (its limit)", true},
      {"fan.dae", hostile::InstanceFanCollada(30), "", true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::int64_t started = server.server().mesh_sandbox().started_workers();
    const Clock::time_point start = Clock::now();
    const PlanResult r = Plan(server.stub(), WithMesh(c.name, c.content));
    EXPECT_LT(Clock::now() - start, c.parsed ? kSlowStop : kQuick);
    // The format checks refuse without a process.
    EXPECT_EQ(server.server().mesh_sandbox().started_workers() > started, c.parsed);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << r.status.error_message();
    EXPECT_NE(r.status.error_message().find("options.workpiece.mesh: " + c.name + ": "),
              std::string::npos)
        << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.fragment), std::string::npos)
        << r.status.error_message();
    server.ExpectHealthy(c.name);
  }
}

TEST(HostileMeshTest, ASlowMeshUnderADeadlineIsDeadlineExceededAndItsWorkerIsGone) {
  MeshServer server;
  const std::int64_t started = server.server().mesh_sandbox().started_workers();
  const Clock::time_point start = Clock::now();
  const PlanResult r =
      Plan(server.stub(), WithMesh("slow.obj", hostile::SlowObj()), std::chrono::milliseconds(100));
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << r.status.error_message();
  EXPECT_LT(Clock::now() - start, kQuick);
  EXPECT_EQ(server.server().mesh_sandbox().started_workers(), started + 1);
  server.ExpectHealthy("the deadline");
}

TEST(HostileMeshTest, AHundredConcurrentOffendersHoldNoWorker) {
  MeshServer server(testing::kSourceCells, {});
  // 100 wedges at once: each refused by the format check, no process started.
  const std::int64_t started = server.server().mesh_sandbox().started_workers();
  std::vector<std::thread> clients;
  std::atomic<int> refused{0};
  for (int i = 0; i < 100; ++i) {
    clients.emplace_back([&] {
      const PlanResult r =
          Plan(server.stub(), WithMesh("wedge.ply", hostile::PlyWithoutEndHeader()));
      if (r.status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) ++refused;
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(refused.load(), 100);
  EXPECT_EQ(server.server().mesh_sandbox().started_workers(), started);
  server.ExpectHealthy("100 wedges");

  // 100 slow meshes at once, each with a 3 s deadline (× CELLPATH_SLOWDOWN): they wait for one of
  // the two workers, never more run, and every one ends at its deadline (ExpectHealthy: on the
  // server too, its worker killed).
  const std::int64_t before = server.server().mesh_sandbox().started_workers();
  std::atomic<bool> done{false};
  std::atomic<int> most{0};
  std::thread monitor([&] {
    while (!done) {
      most = std::max(most.load(), server.server().mesh_sandbox().live_workers());
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  clients.clear();
  std::atomic<int> stopped{0};
  const std::string slow = hostile::SlowObj();
  for (int i = 0; i < 100; ++i) {
    clients.emplace_back([&] {
      const PlanResult r = Plan(server.stub(), WithMesh("slow.obj", slow),
                                std::chrono::milliseconds(3000 * CELLPATH_SLOWDOWN));
      if (r.status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) ++stopped;
    });
  }
  // Meanwhile a request without a mesh is served at once: the slow meshes wait for the
  // sandbox on threads of their own, not on the workers.
  // (Once most of the flood has arrived: each request carries a mesh of its own.)
  const Clock::time_point arrived_by = Clock::now() + kQuick;
  while (server.server().admission().calls() < 50 && Clock::now() < arrived_by) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const Clock::time_point good_start = Clock::now();
  const PlanResult good = Plan(server.stub(), testing::CellToolpathRequest("paper", "table3"));
  EXPECT_TRUE(good.status.ok()) << good.status.error_message();
  EXPECT_LT(Clock::now() - good_start, std::chrono::milliseconds(1000 * CELLPATH_SLOWDOWN));
  EXPECT_GT(server.server().admission().calls(), 40);  // the flood was still in flight
  for (std::thread& t : clients) t.join();
  done = true;
  monitor.join();
  EXPECT_EQ(stopped.load(), 100);
  EXPECT_GT(server.server().mesh_sandbox().started_workers(), before);  // some did parse
  EXPECT_LE(most.load(), core::MeshSandboxLimits{}.max_workers);
  server.ExpectHealthy("100 slow meshes");
}

// A copy of the paper cell under `root` as `id`, its workpiece the file `name` (`content`).
void HostileCell(const std::string& root, const std::string& id, const std::string& name,
                 const std::string& content) {
  const fs::path dir = fs::path(root) / id;
  fs::copy(fs::path(root) / "paper", dir, fs::copy_options::recursive);
  std::ifstream in(dir / "cell.yaml");
  std::stringstream yaml;
  yaml << in.rdbuf();
  in.close();
  std::ofstream(dir / "cell.yaml") << absl::StrReplaceAll(
      yaml.str(), {{"package://cellpath_meshes/workpieces/paper_blank.stl", name}});
  std::ofstream(dir / name, std::ios::binary) << content;
}

TEST(HostileMeshTest, AHostileCellMeshIsACleanErrorAndItsLoadStops) {
  testing::TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  HostileCell(root, "wedge", "wedge.ply", hostile::PlyWithoutEndHeader());
  HostileCell(root, "crash", "chain.dae", hostile::InstanceChainCollada(50000));
  HostileCell(root, "slow", "slow.obj", hostile::SlowObj());
  core::MeshSandboxLimits limits;
  limits.cpu_seconds = 1;
  MeshServer server(root, limits);
  struct Case {
    std::string cell, fragment;
  };
  const Case cases[] = {
      {"wedge", "body 'workpiece': wedge.ply: line 4: the PLY header ends without an end_header"},
      {"crash", "body 'workpiece': chain.dae: the mesh parser crashed (SIGSEGV"},
      {"slow", "body 'workpiece': slow.obj: the mesh parser was stopped after"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.cell);
    const Clock::time_point start = Clock::now();
    const PlanResult r = Plan(server.stub(), CellToolpathRequest(c.cell, "table1"));
    EXPECT_LT(Clock::now() - start, kSlowStop);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.fragment), std::string::npos)
        << r.status.error_message();
    server.ExpectHealthy(c.cell);
  }
  // Under the default CPU limit (30 s), the request's deadline ends the call at once; the
  // load goes on (other requests may wait for the same cell) until the load budget stops it
  // inside the slow mesh, its worker killed, and the failure is kept.
  const double load_budget_s = 3 * CELLPATH_SLOWDOWN;  // the paper cell loads within it
  MeshServer patient(root, {}, load_budget_s);
  const Clock::time_point start = Clock::now();
  const PlanResult r =
      Plan(patient.stub(), CellToolpathRequest("slow", "table1"), std::chrono::milliseconds(300));
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << r.status.error_message();
  EXPECT_LT(Clock::now() - start, kQuick);
  const Clock::time_point until = Clock::now() + kQuick;
  while (patient.server().active_calls() != 0 && Clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(patient.server().active_calls(), 0);
  const PlanResult good = Plan(patient.stub(), CellToolpathRequest("paper", "table1"));
  EXPECT_TRUE(good.status.ok()) << good.status.error_message();
  const Clock::time_point stopped_by =
      start + std::chrono::milliseconds(static_cast<int>(load_budget_s * 1000)) + kSlowStop;
  while (patient.server().mesh_sandbox().live_workers() != 0 && Clock::now() < stopped_by) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const PlanResult failed = Plan(patient.stub(), CellToolpathRequest("slow", "table1"));
  EXPECT_EQ(failed.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION)
      << failed.status.error_message();
  EXPECT_NE(failed.status.error_message().find("--cell-load-s"), std::string::npos)
      << failed.status.error_message();
  patient.ExpectHealthy("the load budget");
}

}  // namespace
}  // namespace cellpath::server
