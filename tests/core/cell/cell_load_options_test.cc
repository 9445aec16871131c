// Loading a cell as CellLoadOptions say (PreparedCell::Load, BuildScene, LoadCell): the
// meshes in one sandbox worker (the same scene as in process), a hostile mesh refused or
// stopped with a clean error, the interrupt honoured between the stages and inside a mesh
// parse and CollisionWorld::Create, and the files read reported, failed loads included.

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/str_replace.h"
#include "core/cell/cell.h"
#include "core/cell/prepared_cell.h"
#include "core/common/interrupt.h"
#include "core/scene/mesh_sandbox.h"
#include "tests/core/scene/hostile_meshes.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kSource = CELLPATH_SOURCE_DIR;
const std::chrono::milliseconds kStopBound(2000 * CELLPATH_SLOWDOWN);

std::unique_ptr<MeshSandbox> MakeSandbox(MeshSandboxLimits limits = {}) {
  absl::StatusOr<std::unique_ptr<MeshSandbox>> sandbox =
      MeshSandbox::Create(DefaultMeshWorkerPath(), limits);
  EXPECT_TRUE(sandbox.ok()) << sandbox.status();
  return sandbox.ok() ? std::move(*sandbox) : nullptr;
}

::testing::AssertionResult NoChildren() {
  const pid_t pid = ::waitpid(-1, nullptr, WNOHANG);
  if (pid == -1 && errno == ECHILD) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "a child process is left: waitpid gave " << pid;
}

bool Has(const std::vector<std::string>& files, const std::string& path) {
  return std::find(files.begin(), files.end(), path) != files.end();
}

// A copy of the paper cell in a temporary folder (meshes from the repository), whose
// workpiece is the file `workpiece` with `content` when given.
class CellCopy {
 public:
  explicit CellCopy(const std::string& tag, const std::string& workpiece = "",
                    const std::string& content = "") {
    dir_ = fs::temp_directory_path() / ("cell_load_" + tag + "_" + std::to_string(::getpid())) /
           "paper";
    fs::remove_all(dir_.parent_path());
    fs::create_directories(dir_);
    fs::copy(kSource + "/cells/paper/robot", dir_ / "robot", fs::copy_options::recursive);
    fs::copy(kSource + "/cells/paper/toolpaths", dir_ / "toolpaths", fs::copy_options::recursive);
    std::ifstream in(kSource + "/cells/paper/cell.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = absl::StrReplaceAll(
        text.str(), {{"cellpath_meshes: ../../meshes", "cellpath_meshes: " + kSource + "/meshes"}});
    if (!workpiece.empty()) {
      yaml = absl::StrReplaceAll(
          yaml, {{"package://cellpath_meshes/workpieces/paper_blank.stl", workpiece}});
      std::ofstream(dir_ / workpiece, std::ios::binary) << content;
    }
    std::ofstream(dir_ / "cell.yaml") << yaml;
  }
  ~CellCopy() { fs::remove_all(dir_.parent_path()); }
  std::string dir() const { return dir_.string(); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

TEST(CellLoadOptionsTest, ASandboxedLoadGivesTheSameSceneInOneWorker) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  const std::string paper = kSource + "/cells/paper";
  absl::StatusOr<std::unique_ptr<const PreparedCell>> here = PreparedCell::Load(paper);
  ASSERT_TRUE(here.ok()) << here.status();
  CellLoadOptions options;
  options.sandbox = sandbox.get();
  std::vector<std::string> files;
  options.files_read = &files;
  const std::int64_t started = sandbox->started_workers();
  absl::StatusOr<std::unique_ptr<const PreparedCell>> there = PreparedCell::Load(paper, options);
  ASSERT_TRUE(there.ok()) << there.status();
  EXPECT_EQ(sandbox->started_workers(), started + 1);  // the cell's 12 meshes, one worker
  EXPECT_EQ(sandbox->live_workers(), 0);
  const SceneDescription& a = (*here)->scene();
  const SceneDescription& b = (*there)->scene();
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(a.bodies[i].name, b.bodies[i].name);
    EXPECT_EQ(a.bodies[i].mesh.vertices, b.bodies[i].mesh.vertices) << a.bodies[i].name;
    EXPECT_EQ(a.bodies[i].mesh.triangles, b.bodies[i].mesh.triangles) << a.bodies[i].name;
  }
  EXPECT_EQ((*here)->UncheckedPairs(), (*there)->UncheckedPairs());
  // Every file of the cell, and every mesh read, reported once.
  for (const std::string& file : (*there)->files()) EXPECT_TRUE(Has(files, file)) << file;
  EXPECT_TRUE(Has(files, kSource + "/meshes/kr6_r900/link_3.stl"));
  std::vector<std::string> sorted = files;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  EXPECT_TRUE(NoChildren());
}

TEST(CellLoadOptionsTest, AHostileCellMeshIsACleanErrorAndTheFilesAreReported) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  // The finding: a PLY without end_header as a cell mesh hung the load, in or out of process
  // (now refused by the format check before any parse).
  const CellCopy cell("wedge", "wedge.ply", testing::PlyWithoutEndHeader());
  for (const MeshSandbox* with :
       {static_cast<const MeshSandbox*>(nullptr), static_cast<const MeshSandbox*>(sandbox.get())}) {
    CellLoadOptions options;
    options.sandbox = with;
    std::vector<std::string> files;
    options.files_read = &files;
    const absl::StatusOr<std::unique_ptr<const PreparedCell>> loaded =
        PreparedCell::Load(cell.dir(), options);
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(loaded.status().message().find(
                  "cell 'paper': body 'workpiece': wedge.ply: line 4: the PLY header ends "
                  "without an end_header line"),
              std::string::npos)
        << loaded.status();
    // What a cache needs to retry once the cell is fixed: cell.yaml, the URDF, the files
    // cell.yaml names, the robot's meshes (named by the URDF) and the bad one.
    EXPECT_TRUE(Has(files, cell.file("cell.yaml")));
    EXPECT_TRUE(Has(files, cell.file("robot/kr6_r900.urdf")));
    EXPECT_TRUE(Has(files, kSource + "/meshes/kr6_r900/link_6.stl"));
    EXPECT_TRUE(Has(files, cell.file("wedge.ply")));
    EXPECT_TRUE(Has(files, cell.file("toolpaths/table3.csv")));
  }
  // A mesh that crashes the parser (past the format checks) is an error of the cell too.
  const CellCopy crash("crash", "chain.dae", testing::InstanceChainCollada(50000));
  CellLoadOptions options;
  options.sandbox = sandbox.get();
  const absl::StatusOr<std::unique_ptr<const PreparedCell>> crashed =
      PreparedCell::Load(crash.dir(), options);
  ASSERT_FALSE(crashed.ok());
  EXPECT_NE(crashed.status().message().find(
                "body 'workpiece': chain.dae: the mesh parser crashed (SIGSEGV"),
            std::string::npos)
      << crashed.status();
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(CellLoadOptionsTest, AFailedLoadCellReportsTheFilesItLookedFor) {
  const CellCopy cell("missing");
  std::ofstream(cell.file("cell.yaml"), std::ios::app)
      << "\nenvironment: {octomap: scans/missing.bt}\n";
  CellLoadOptions options;
  std::vector<std::string> files;
  options.files_read = &files;
  const absl::StatusOr<Cell> loaded = LoadCell(cell.dir(), options);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kNotFound) << loaded.status();
  // The missing file too: creating it must make a cache retry.
  EXPECT_TRUE(Has(files, cell.file("scans/missing.bt")));
  EXPECT_TRUE(Has(files, cell.file("cell.yaml")));
  EXPECT_TRUE(Has(files, cell.file("robot/kr6_r900.urdf")));
}

TEST(CellLoadOptionsTest, TheInterruptStopsALoadInsideASlowMesh) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  // The slow mesh is link_6's (the URDF's), so that files_read names it only once BuildScene
  // is about to read it (LoadCell names the files of cell.yaml).
  const CellCopy cell("slow");
  const std::string urdf = cell.file("robot/kr6_r900.urdf");
  std::stringstream text;
  text << std::ifstream(urdf).rdbuf();
  std::ofstream(urdf) << absl::StrReplaceAll(
      text.str(), {{"package://cellpath_meshes/kr6_r900/link_6.stl", "slow.obj"}});
  std::ofstream(cell.file("slow.obj")) << testing::SlowObj();
  CellLoadOptions options;
  options.sandbox = sandbox.get();
  std::vector<std::string> files;
  options.files_read = &files;
  // Cancelled 200 ms after the load has reached the slow mesh (files_read names a mesh just
  // before it is read), so that it fires inside that mesh's parse.
  const std::string slow = cell.file("slow.obj");
  Clock::time_point reached = Clock::time_point::max();
  const Interrupt cancel(Clock::time_point::max(), [&] {
    if (reached == Clock::time_point::max() && Has(files, slow)) reached = Clock::now();
    return reached != Clock::time_point::max() &&
           Clock::now() > reached + std::chrono::milliseconds(200);
  });
  options.interrupt = &cancel;
  const absl::StatusOr<std::unique_ptr<const PreparedCell>> loaded =
      PreparedCell::Load(cell.dir(), options);
  ASSERT_NE(reached, Clock::time_point::max());
  EXPECT_LT(Clock::now() - reached, kStopBound);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kCancelled) << loaded.status();
  EXPECT_NE(loaded.status().message().find("body 'link_6': slow.obj: the request was "
                                           "cancelled during the mesh parse"),
            std::string::npos)
      << loaded.status();
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(CellLoadOptionsTest, AFiredInterruptStopsEachStage) {
  const Interrupt past(Clock::now() - std::chrono::seconds(1));
  CellLoadOptions options;
  options.interrupt = &past;
  const std::string paper = kSource + "/cells/paper";
  EXPECT_EQ(PreparedCell::Load(paper, options).status().code(),
            absl::StatusCode::kDeadlineExceeded);
  absl::StatusOr<Cell> cell = LoadCell(paper);
  ASSERT_TRUE(cell.ok());
  const absl::StatusOr<SceneDescription> scene = BuildScene(*cell, options);
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kDeadlineExceeded) << scene.status();
  EXPECT_NE(scene.status().message().find("cell 'paper': the deadline passed before the cell "
                                          "load finished"),
            std::string::npos)
      << scene.status();
  absl::StatusOr<SceneDescription> built = BuildScene(*cell);
  ASSERT_TRUE(built.ok());
  const absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(cell->robot, *built, nullptr, &past);
  EXPECT_EQ(world.status().code(), absl::StatusCode::kDeadlineExceeded) << world.status();
  // A scene without bodies has only the self-collision sampling left to stop.
  const absl::StatusOr<std::unique_ptr<CollisionWorld>> empty =
      CollisionWorld::Create(cell->robot, SceneDescription{}, nullptr, &past);
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kDeadlineExceeded) << empty.status();
  EXPECT_TRUE(CollisionWorld::Create(cell->robot, SceneDescription{}).ok());
}

}  // namespace
}  // namespace cellpath::core
