#include "core/cell/cell.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "absl/strings/match.h"
#include "core/robot/ik_solver.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;

std::string SourceDir() { return CELLPATH_SOURCE_DIR; }
std::string PaperDir() { return SourceDir() + "/cells/paper"; }

::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (absl::StrContains(text, part)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

const Cell& PaperCell() {
  static const Cell* cell = [] {
    absl::StatusOr<Cell> loaded = LoadCell(PaperDir());
    if (!loaded.ok()) {
      ADD_FAILURE() << loaded.status();
      return new Cell;
    }
    return new Cell(std::move(*loaded));
  }();
  return *cell;
}

TEST(CellTest, LoadsThePaperCell) {
  absl::StatusOr<Cell> cell = LoadCell(PaperDir());
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_EQ(cell->name, "paper");
  EXPECT_FALSE(cell->description.empty());
  EXPECT_EQ(cell->directory, fs::path(PaperDir()).lexically_normal().string());
  EXPECT_EQ(cell->urdf, PaperDir() + "/robot/kr6_r900.urdf");
  EXPECT_EQ(cell->packages.size(), 1u);
  EXPECT_EQ(cell->packages.at("cellpath_meshes"),
            fs::path(SourceDir() + "/meshes").lexically_normal().string());
  EXPECT_TRUE(cell->X_WB.isApprox(Isometry3::Identity(), 1e-15));

  // Robot: the URDF's chain, velocities from the URDF, accelerations and jerks from the cell.
  const RobotModel& robot = cell->robot;
  EXPECT_EQ(robot.base_link(), "base_link");
  EXPECT_EQ(robot.flange_link(), "tool0");
  const double velocity_deg[kDof] = {360, 300, 360, 381, 388, 615};
  const double lower_deg[kDof] = {-170, -190, -120, -185, -120, -350};
  const double upper_deg[kDof] = {170, 45, 156, 185, 120, 350};
  const double acceleration_deg[kDof] = {3600, 3000, 3600, 3810, 3880, 6150};
  for (int i = 0; i < kDof; ++i) {
    SCOPED_TRACE(i);
    const ChainJoint& joint = robot.joints()[i];
    EXPECT_EQ(joint.name, "joint_a" + std::to_string(i + 1));
    EXPECT_NEAR(joint.limits.lower, lower_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(joint.limits.upper, upper_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(joint.limits.velocity, velocity_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(joint.limits.acceleration, acceleration_deg[i] * kDeg, 1e-12);
    EXPECT_NEAR(joint.limits.jerk, acceleration_deg[i] / 0.02 * kDeg, 1e-9);
  }

  // Tool: TCP 200 mm out on the flange z axis, its z axis opposite to the flange's.
  EXPECT_EQ(cell->tool.name, "spindle_d10_ball_nose");
  EXPECT_LT((cell->tool.X_FT.translation() - Vector3(0, 0, 0.200)).norm(), 1e-15);
  EXPECT_LT((cell->tool.X_FT.linear() * Vector3::UnitZ() + Vector3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((cell->tool.X_FT.linear() * Vector3::UnitX() - Vector3::UnitX()).norm(), 1e-15);
  ASSERT_EQ(cell->tool.parts.size(), 2u);
  EXPECT_EQ(cell->tool.parts[0].name, "holder");
  EXPECT_EQ(cell->tool.parts[0].role, ToolPartRole::kHolder);
  EXPECT_EQ(cell->tool.parts[0].mesh, SourceDir() + "/meshes/tools/spindle_holder.stl");
  EXPECT_EQ(cell->tool.parts[1].name, "cutter");
  EXPECT_EQ(cell->tool.parts[1].role, ToolPartRole::kCutter);
  EXPECT_EQ(cell->tool.parts[1].mesh, SourceDir() + "/meshes/tools/spindle_cutter.stl");

  // Motion defaults in SI.
  EXPECT_DOUBLE_EQ(cell->motion.feed, 0.100);
  EXPECT_DOUBLE_EQ(cell->motion.tolerance, 0.0005);
  EXPECT_DOUBLE_EQ(cell->motion.angular_tolerance, 0.5 * kDeg);
  EXPECT_DOUBLE_EQ(cell->motion.angular_feed, 120 * kDeg);
  EXPECT_DOUBLE_EQ(cell->motion.path_acceleration, 1.0);
  EXPECT_DOUBLE_EQ(cell->motion.path_jerk, 10.0);
  EXPECT_DOUBLE_EQ(cell->motion.angular_acceleration, 1440 * kDeg);
  EXPECT_DOUBLE_EQ(cell->motion.angular_jerk, 14400 * kDeg);
  EXPECT_DOUBLE_EQ(cell->motion.period, 0.004);
  EXPECT_FALSE(cell->motion.feed_override.has_value());

  ASSERT_EQ(cell->toolpaths.size(), 4u);
  const char* names[] = {"table1", "table2a", "table2b", "table3"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(cell->toolpaths[i].name, names[i]);
    EXPECT_EQ(cell->toolpaths[i].file, PaperDir() + "/toolpaths/" + names[i] + ".csv");
    EXPECT_FALSE(cell->toolpaths[i].description.empty());
  }
}

TEST(CellTest, PaperToolpathsParse) {
  const Cell& cell = PaperCell();
  ASSERT_EQ(cell.toolpaths.size(), 4u);
  const std::size_t counts[] = {2, 3, 3, 8};
  for (std::size_t i = 0; i < cell.toolpaths.size(); ++i) {
    absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(cell.toolpaths[i].file);
    ASSERT_TRUE(toolpath.ok()) << toolpath.status();
    EXPECT_EQ(toolpath->waypoints.size(), counts[i]);
    EXPECT_EQ(toolpath->frame, "base");
  }
}

// Every mesh URI of the URDF resolves, through the cell's packages, to an existing STL, and
// every link of the robot has one.
TEST(CellTest, UrdfMeshesResolveToExistingFiles) {
  const Cell& cell = PaperCell();
  const std::string urdf = ReadText(cell.urdf);
  const std::regex mesh_uri("filename=\"([^\"]+)\"");
  std::set<std::string> files;
  for (auto it = std::sregex_iterator(urdf.begin(), urdf.end(), mesh_uri);
       it != std::sregex_iterator(); ++it) {
    const std::string uri = (*it)[1];
    EXPECT_TRUE(absl::StartsWith(uri, "package://cellpath_meshes/kr6_r900/")) << uri;
    absl::StatusOr<std::string> path = ResolveUri(cell, uri);
    ASSERT_TRUE(path.ok()) << path.status();
    EXPECT_TRUE(fs::is_regular_file(*path)) << *path;
    files.insert(fs::path(*path).filename().string());
  }
  ASSERT_FALSE(cell.robot.links().empty());
  for (const LinkAttachment& link : cell.robot.links()) {
    EXPECT_EQ(files.count(link.name + ".stl"), 1u) << link.name;
  }
  EXPECT_EQ(files.size(), 8u);  // base_link, link_1..link_6, tool0
}

struct PaperPose {
  double x, y, z, alpha, beta, gamma;
};

Isometry3 FlangePose(const Cell& cell, const PaperPose& pose) {
  PoseVector r;
  r.x = pose.x * 1e-3;
  r.y = pose.y * 1e-3;
  r.z = pose.z * 1e-3;
  r.alpha = pose.alpha * kDeg;
  r.beta = pose.beta * kDeg;
  r.gamma = pose.gamma * kDeg;
  return cell.X_WB.inverse() * PoseFromVector(r) * cell.tool.X_FT.inverse();
}

// Smallest distance [rad] of q to a joint limit.
double LimitMargin(const RobotModel& robot, const Joints& q) {
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& limits = robot.joints()[i].limits;
    margin = std::min({margin, q[i] - limits.lower, limits.upper - q[i]});
  }
  return margin;
}

// The solution with the largest limit margin among those away from the wrist singularity.
bool BestSolution(const Cell& cell, const IkSolver& ik, const Isometry3& X_BF, double min_wrist,
                  IkSolution* best, double* best_margin) {
  IkSolutions solutions;
  ik.SolveAll(X_BF, &solutions);
  *best_margin = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < solutions.count; ++i) {
    const IkSolution& s = solutions.solutions[i];
    const Isometry3 X = cell.robot.ForwardKinematics(s.q);
    EXPECT_LT((X.translation() - X_BF.translation()).norm(), 1e-9);
    EXPECT_LT((X.linear() - X_BF.linear()).norm(), 1e-9);
    if (std::abs(s.q[4]) < min_wrist) continue;
    const double margin = LimitMargin(cell.robot, s.q);
    if (margin > *best_margin) {
      *best_margin = margin;
      *best = s;
    }
  }
  return *best_margin > -std::numeric_limits<double>::infinity();
}

const std::vector<PaperPose>& PaperPoses() {
  static const std::vector<PaperPose> poses = {
      // Table 1
      {550, 30, 700, 30, -25, -10},
      {590, 10, 710, -20, -30, -5},
      // Table 2(a) and 2(b)
      {570.0, 20.0, 710.0, 5, -25, -5},
      {590.0, 20.0, 710.0, 5, -25, -5},
      {572.7, 30.0, 710.0, 5, -25, -5},
      {604.1, 34.1, 710.0, 5, -25, -5},
      // Table 3
      {550.0, 10.0, 700.0, 5, -25, 10},
      {590.0, 10.0, 704.0, 5, -45, 10},
      {590.0, 26.0, 708.0, 15, -45, 15},
      {582.0, 42.0, 708.0, 25, -40, 15},
      {570.0, 30.0, 708.0, 20, -35, 15},
      {558.0, 42.0, 704.0, 25, -30, 15},
      {550.0, 26.0, 700.0, 15, -25, 15},
  };
  return poses;
}

// The tool length (200 mm) puts every pose of Tables 1-3 well inside the robot's joint
// ranges and away from the wrist singularity. Independently, a Python FK/IK of the URDF
// numbers found for these poses (front, elbow up, q4 near 0): margins ≥ 44.6 deg (A5),
// |q5| ≥ 47.0 deg, elbow ≥ 67.9 deg from stretched, wrist centre ≥ 0.39 m from axis 1.
TEST(CellTest, PaperPosesAreReachableWithMargin) {
  const Cell& cell = PaperCell();
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(cell.robot);
  const IkSolver& ik = *ik_owner;
  for (const PaperPose& pose : PaperPoses()) {
    SCOPED_TRACE(::testing::Message() << pose.x << ", " << pose.y << ", " << pose.z << ", "
                                      << pose.alpha << ", " << pose.beta << ", " << pose.gamma);
    IkSolution best;
    double margin = 0;
    ASSERT_TRUE(BestSolution(cell, ik, FlangePose(cell, pose), 40 * kDeg, &best, &margin));
    EXPECT_GT(margin, 40 * kDeg);
    EXPECT_GE(std::abs(best.q[4]), 40 * kDeg);
  }
}

// Golden joint values from the independent Python FK/IK of the URDF numbers (front, elbow
// up, wrist q5 > 0 branch), in degrees.
TEST(CellTest, PaperPosesMatchAnIndependentInverseKinematics) {
  const Cell& cell = PaperCell();
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(cell.robot);
  const IkSolver& ik = *ik_owner;
  struct Golden {
    PaperPose pose;
    double q_deg[kDof];
  };
  const Golden golden[] = {
      {{550, 30, 700, 30, -25, -10},
       {12.649812, -89.879584, 85.803027, -33.588029, 75.135508, 179.145777}},
      {{590, 10, 710, -20, -30, -5},
       {-11.668859, -87.308262, 80.663369, 24.509029, 70.567083, 165.896569}},
      {{590.0, 10.0, 704.0, 5, -45, 10},
       {1.060402, -96.499254, 94.564393, -5.860144, 47.026554, -168.787475}},
  };
  for (const Golden& g : golden) {
    IkSolutions solutions;
    ik.SolveAll(FlangePose(cell, g.pose), &solutions);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < solutions.count; ++i) {
      double error = 0;
      for (int j = 0; j < kDof; ++j) {
        error = std::max(error, std::abs(solutions.solutions[i].q[j] / kDeg - g.q_deg[j]));
      }
      best = std::min(best, error);
    }
    EXPECT_LT(best, 1e-5) << "no solution matches the golden joints";
  }
}

// Random poses over an envelope wider than the paper's (x 540–614 mm, y 0–52 mm, z 690–720
// mm, α −25…35°, β −50…−20°, γ −20…20°) stay reachable with margin (the Python check of
// 20000 such poses found ≥ 33.5° to every limit and |q5| ≥ 37.7°).
TEST(CellTest, RandomPosesAroundThePaperPosesAreReachable) {
  const Cell& cell = PaperCell();
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(cell.robot);
  const IkSolver& ik = *ik_owner;
  std::mt19937 random(7);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(random);
  };
  double worst_margin = std::numeric_limits<double>::infinity();
  double worst_wrist = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 2000; ++trial) {
    const PaperPose pose{uniform(540, 614), uniform(0, 52),    uniform(690, 720),
                         uniform(-25, 35),  uniform(-50, -20), uniform(-20, 20)};
    IkSolution best;
    double margin = 0;
    ASSERT_TRUE(BestSolution(cell, ik, FlangePose(cell, pose), 30 * kDeg, &best, &margin)) << trial;
    worst_margin = std::min(worst_margin, margin);
    worst_wrist = std::min(worst_wrist, std::abs(best.q[4]));
  }
  EXPECT_GT(worst_margin, 30 * kDeg);
  EXPECT_GT(worst_wrist, 30 * kDeg);
}

// ---------------------------------------------------------------------------------------------
// ResolveUri

TEST(ResolveUriTest, ResolvesPackagesRelativeAbsoluteAndFileUris) {
  Cell cell;
  cell.directory = "/cells/demo";
  cell.packages["meshes"] = "/data/meshes";
  EXPECT_EQ(ResolveUri(cell, "package://meshes/robot/link_1.stl").value(),
            "/data/meshes/robot/link_1.stl");
  EXPECT_EQ(ResolveUri(cell, "toolpaths/a.csv").value(), "/cells/demo/toolpaths/a.csv");
  EXPECT_EQ(ResolveUri(cell, "../shared/b.csv").value(), "/cells/shared/b.csv");
  EXPECT_EQ(ResolveUri(cell, "/abs/c.stl").value(), "/abs/c.stl");
  EXPECT_EQ(ResolveUri(cell, "file:///abs/d.stl").value(), "/abs/d.stl");
  EXPECT_EQ(ResolveUri(cell, "file://e.stl").value(), "/cells/demo/e.stl");
}

TEST(ResolveUriTest, RejectsBadUris) {
  Cell cell;
  cell.directory = "/cells/demo";
  cell.packages["meshes"] = "/data/meshes";
  struct Case {
    const char* uri;
    absl::StatusCode code;
    const char* message;
  };
  const Case cases[] = {
      {"", absl::StatusCode::kInvalidArgument, "empty file name or URI"},
      {"package://other/x.stl", absl::StatusCode::kNotFound,
       "unknown package 'other' in 'package://other/x.stl' (packages: meshes)"},
      {"package://meshes", absl::StatusCode::kInvalidArgument, "malformed package URI"},
      {"package://meshes/", absl::StatusCode::kInvalidArgument, "malformed package URI"},
      {"package:///x.stl", absl::StatusCode::kInvalidArgument, "malformed package URI"},
      {"http://example.com/x.stl", absl::StatusCode::kInvalidArgument, "unsupported URI scheme"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<std::string> path = ResolveUri(cell, c.uri);
    ASSERT_FALSE(path.ok()) << c.uri;
    EXPECT_EQ(path.status().code(), c.code) << c.uri << ": " << path.status();
    EXPECT_TRUE(Contains(path.status().message(), c.message));
  }
}

// ---------------------------------------------------------------------------------------------
// Bad cells, written to a temporary folder.

// Line numbers used by the error cases below are those of this text.
constexpr char kGoodCell[] = R"(name: test
robot:
  urdf: URDF
  packages:
    cellpath_meshes: MESHES
  base_link: base_link
  flange_link: tool0
  placement:
    xyz_mm: [100, 0, 0]
    rpy_deg: [0, 0, 90]
  joints:
    joint_a1: {acceleration_deg_per_s2: 100, jerk_deg_per_s3: 1000, position_margin_deg: 2}
tool:
  name: t
  tcp:
    xyz_mm: [0, 0, 200]
    rpy_deg: [180, 0, 0]
  parts:
    - {name: holder, mesh: package://cellpath_meshes/tools/spindle_holder.stl, length_unit: m, placement: {xyz_mm: [0, 0, 1]}, role: holder}
motion:
  feed_mm_per_s: 50
toolpaths:
  - {name: t, file: t.csv}
workpiece:
  name: blank
  mesh: package://cellpath_meshes/workpieces/paper_blank.stl
  length_unit: m
  placement: {xyz_mm: [577, 26, 695], rpy_deg: [0, 0, 0]}
fixtures:
  - {name: vise, mesh: package://cellpath_meshes/fixtures/paper_vise.stl, length_unit: mm, placement: {xyz_mm: [577, 26, 655]}}
  - {name: table, box: {size_mm: [400, 300, 20]}, placement: {xyz_mm: [577, 26, -10]}}
  - {name: post, cylinder: {radius_mm: 50, length_mm: 300}, placement: {xyz_mm: [-500, 0, 150]}}
  - {name: ball, sphere: {radius_mm: 25}, placement: {xyz_mm: [-500, 0, 400]}}
allowed_collisions:
  - [link_1, fixture/post]
  - [tool/holder, workpiece]
clearance_mm: 3
validation:
  wrist_singularity_deg: 4
  shoulder_singularity_mm: 40
  elbow_singularity_deg: 3
  min_singular_value: 0.02
  position_margin_deg: 1
)";

class CellFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() /
                 ("cellpath_cell_test_" + std::to_string(::getpid()) + "_" + TestName());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    std::ofstream(directory_ / "t.csv") << "1,2,3,4,5,6\n";
  }
  void TearDown() override { fs::remove_all(directory_); }

  static std::string TestName() {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    return name;
  }

  static std::string GoodText() {
    std::string text = kGoodCell;
    text.replace(text.find("URDF"), 4, PaperDir() + "/robot/kr6_r900.urdf");
    text.replace(text.find("MESHES"), 6, SourceDir() + "/meshes");
    return text;
  }

  absl::StatusOr<Cell> LoadText(const std::string& text) {
    std::ofstream(directory_ / "cell.yaml", std::ios::binary) << text;
    return LoadCell(directory_.string());
  }

  fs::path directory_;
};

TEST_F(CellFolderTest, GoodCellLoads) {
  absl::StatusOr<Cell> cell = LoadText(GoodText());
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_EQ(cell->name, "test");
  EXPECT_EQ(cell->directory, directory_.string());
  EXPECT_LT((cell->X_WB.translation() - Vector3(0.1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((cell->X_WB.linear() * Vector3::UnitX() - Vector3::UnitY()).norm(), 1e-15);
  EXPECT_NEAR(cell->robot.joints()[0].limits.acceleration, 100 * kDeg, 1e-12);
  EXPECT_NEAR(cell->robot.joints()[0].limits.jerk, 1000 * kDeg, 1e-12);
  // Joints the cell does not mention keep the defaults of RobotModelOptions.
  EXPECT_DOUBLE_EQ(cell->robot.joints()[1].limits.acceleration,
                   RobotModelOptions{}.default_acceleration);
  EXPECT_DOUBLE_EQ(cell->motion.feed, 0.05);
  EXPECT_DOUBLE_EQ(cell->motion.tolerance, MotionOptions{}.tolerance);
  ASSERT_EQ(cell->toolpaths.size(), 1u);
  EXPECT_EQ(cell->toolpaths[0].file, (directory_ / "t.csv").string());
  EXPECT_TRUE(cell->toolpaths[0].description.empty());

  // Tool part unit and placement on the flange.
  ASSERT_EQ(cell->tool.parts.size(), 1u);
  EXPECT_EQ(cell->tool.parts[0].length_unit, 1.0);
  EXPECT_TRUE(cell->tool.parts[0].length_unit_given);
  EXPECT_LT((cell->tool.parts[0].X_FP.translation() - Vector3(0, 0, 0.001)).norm(), 1e-15);

  // Workpiece, fixtures (mesh and primitives, in SI), allowed pairs, clearance, validation.
  EXPECT_EQ(cell->workpiece.name, "blank");
  EXPECT_EQ(cell->workpiece.mesh, SourceDir() + "/meshes/workpieces/paper_blank.stl");
  EXPECT_LT((cell->workpiece.X_WP.translation() - Vector3(0.577, 0.026, 0.695)).norm(), 1e-15);
  ASSERT_EQ(cell->fixtures.size(), 4u);
  EXPECT_EQ(cell->fixtures[0].name, "vise");
  EXPECT_EQ(cell->fixtures[0].shape, FixtureShape::kMesh);
  EXPECT_EQ(cell->fixtures[0].length_unit, 1e-3);
  EXPECT_TRUE(cell->fixtures[0].length_unit_given);
  EXPECT_EQ(cell->fixtures[1].shape, FixtureShape::kBox);
  EXPECT_TRUE(cell->fixtures[1].size.isApprox(Vector3(0.4, 0.3, 0.02), 1e-15));
  EXPECT_LT((cell->fixtures[1].X_WF.translation() - Vector3(0.577, 0.026, -0.01)).norm(), 1e-15);
  EXPECT_EQ(cell->fixtures[2].shape, FixtureShape::kCylinder);
  EXPECT_DOUBLE_EQ(cell->fixtures[2].radius, 0.05);
  EXPECT_DOUBLE_EQ(cell->fixtures[2].length, 0.3);
  EXPECT_EQ(cell->fixtures[3].shape, FixtureShape::kSphere);
  EXPECT_DOUBLE_EQ(cell->fixtures[3].radius, 0.025);
  EXPECT_TRUE(cell->environment.octomap.empty());
  ASSERT_EQ(cell->allowed_collisions.size(), 2u);
  EXPECT_EQ(cell->allowed_collisions[0].body_a, "link_1");
  EXPECT_EQ(cell->allowed_collisions[0].body_b, "fixture/post");
  EXPECT_EQ(cell->allowed_collisions[0].line, 35);
  EXPECT_EQ(cell->allowed_collisions[1].body_b, "workpiece");
  const ValidationSettings& v = cell->validation;
  EXPECT_DOUBLE_EQ(v.clearance, 0.003);
  EXPECT_DOUBLE_EQ(v.wrist_singularity, 4 * kDeg);
  EXPECT_DOUBLE_EQ(v.shoulder_singularity, 0.04);
  EXPECT_DOUBLE_EQ(v.elbow_singularity, 3 * kDeg);
  EXPECT_DOUBLE_EQ(v.min_singular_value, 0.02);
  EXPECT_DOUBLE_EQ(v.position_margin, 1 * kDeg);
  EXPECT_DOUBLE_EQ(v.joint_position_margins[0], 2 * kDeg);  // the joint's own margin
  for (int i = 1; i < kDof; ++i) EXPECT_DOUBLE_EQ(v.joint_position_margins[i], 1 * kDeg);
}

TEST_F(CellFolderTest, ValidationDefaultsAndOctomap) {
  std::ofstream(directory_ / "scan.bt") << "not read by LoadCell";
  const std::string text = "name: bare\nrobot:\n  urdf: " + PaperDir() +
                           "/robot/kr6_r900.urdf\nenvironment:\n  octomap: scan.bt\n"
                           "  placement: {xyz_mm: [0, 0, 10]}\n"
                           "allowed_collisions: [[base_link, environment]]\n";
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_EQ(cell->environment.octomap, (directory_ / "scan.bt").string());
  EXPECT_LT((cell->environment.X_WO.translation() - Vector3(0, 0, 0.01)).norm(), 1e-15);
  EXPECT_TRUE(cell->workpiece.name.empty());
  EXPECT_TRUE(cell->fixtures.empty());
  const ValidationSettings v = cell->validation;
  EXPECT_DOUBLE_EQ(v.clearance, 0.005);
  EXPECT_DOUBLE_EQ(v.wrist_singularity, 5 * kDeg);
  EXPECT_DOUBLE_EQ(v.shoulder_singularity, 0.05);
  EXPECT_DOUBLE_EQ(v.elbow_singularity, 5 * kDeg);
  EXPECT_DOUBLE_EQ(v.min_singular_value, 0.01);
  EXPECT_EQ(v.position_margin, 0.0);
  for (int i = 0; i < kDof; ++i) EXPECT_EQ(v.joint_position_margins[i], 0.0);
}

TEST_F(CellFolderTest, CellWithoutToolMotionOrToolpaths) {
  const std::string text = "name: bare\nrobot:\n  urdf: " + PaperDir() + "/robot/kr6_r900.urdf\n";
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_TRUE(cell->tool.name.empty());
  EXPECT_TRUE(cell->tool.X_FT.isApprox(Isometry3::Identity()));
  EXPECT_TRUE(cell->toolpaths.empty());
  EXPECT_EQ(cell->robot.flange_link(), "tool0");
}

// Issue 13, item 3: a joint without acceleration or jerk limits gets the RobotModelOptions
// defaults, and the cell one warning naming every such joint and the values used.
TEST_F(CellFolderTest, DefaultJointLimitsAreOneWarningNamingTheJointsAndValues) {
  // The good cell gives both limits for joint_a1 only.
  absl::StatusOr<Cell> cell = LoadText(GoodText());
  ASSERT_TRUE(cell.ok()) << cell.status();
  ASSERT_EQ(cell->warnings.size(), 1u);
  const std::string& warning = cell->warnings[0];
  EXPECT_TRUE(Contains(warning,
                       "robot.joints gives no acceleration_deg_per_s2 for joint_a2, joint_a3, "
                       "joint_a4, joint_a5, joint_a6 and no jerk_deg_per_s3 for joint_a2, "
                       "joint_a3, joint_a4, joint_a5, joint_a6"));
  EXPECT_TRUE(Contains(warning, "573 deg/s^2 (10 rad/s^2)"));
  EXPECT_TRUE(Contains(warning, "5730 deg/s^3 (100 rad/s^3)"));
  EXPECT_TRUE(Contains(warning, "validation.require_limits"));
  EXPECT_FALSE(Contains(warning, "joint_a1"));

  // A joint with one of the two keys is named for the other only.
  std::string text = GoodText();
  const std::string a1 = "joint_a1: {acceleration_deg_per_s2: 100, jerk_deg_per_s3: 1000, ";
  ASSERT_NE(text.find(a1), std::string::npos);
  text.replace(text.find(a1), a1.size(), "joint_a1: {acceleration_deg_per_s2: 100, ");
  cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  ASSERT_EQ(cell->warnings.size(), 1u);
  EXPECT_TRUE(Contains(cell->warnings[0],
                       "no acceleration_deg_per_s2 for joint_a2, joint_a3, "
                       "joint_a4, joint_a5, joint_a6 and no jerk_deg_per_s3 "
                       "for joint_a1, joint_a2,"));

  // All limits given: no warning.
  text = GoodText();
  std::string joints;
  for (int i = 2; i <= kDof; ++i) {
    joints += "    joint_a" + std::to_string(i) +
              ": {acceleration_deg_per_s2: 100, jerk_deg_per_s3: 1000}\n";
  }
  const std::string after_a1 = "position_margin_deg: 2}\n";
  text.insert(text.find(after_a1) + after_a1.size(), joints);
  cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_TRUE(cell->warnings.empty()) << cell->warnings[0];
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(cell->robot.joints()[i].limits.acceleration, 100 * kDeg, 1e-12);
    EXPECT_NEAR(cell->robot.joints()[i].limits.jerk, 1000 * kDeg, 1e-12);
  }
  // With validation.require_limits, the same cell loads as it is.
  text.replace(text.find("validation:\n"), 12, "validation:\n  require_limits: true\n");
  cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_TRUE(cell->validation.require_limits);
  EXPECT_TRUE(cell->warnings.empty());
}

TEST_F(CellFolderTest, RequireLimitsRefusesACellWithDefaultLimitsNamingJointsAndKeys) {
  std::string text = GoodText();
  text.replace(text.find("validation:\n"), 12, "validation:\n  require_limits: true\n");
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_FALSE(cell.ok());
  EXPECT_EQ(cell.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(cell.status().message(),
                       "cell.yaml:39: validation.require_limits is set, but robot.joints gives no "
                       "acceleration_deg_per_s2 for joint_a2, joint_a3, joint_a4, joint_a5, "
                       "joint_a6 and no jerk_deg_per_s3 for joint_a2, joint_a3, joint_a4, "
                       "joint_a5, joint_a6"));
  // require_limits: false is the default: a warning.
  text = GoodText();
  text.replace(text.find("validation:\n"), 12, "validation:\n  require_limits: false\n");
  cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  EXPECT_FALSE(cell->validation.require_limits);
  EXPECT_EQ(cell->warnings.size(), 1u);
  // A value that is not a boolean names the field.
  text = GoodText();
  text.replace(text.find("validation:\n"), 12, "validation:\n  require_limits: yes please\n");
  cell = LoadText(text);
  ASSERT_FALSE(cell.ok());
  EXPECT_TRUE(Contains(cell.status().message(),
                       "cell.yaml:39: validation.require_limits must be true or false, got the "
                       "value 'yes please'"));
  // A bare cell: every joint named.
  cell = LoadText("name: bare\nrobot:\n  urdf: " + PaperDir() +
                  "/robot/kr6_r900.urdf\nvalidation: {require_limits: true}\n");
  ASSERT_FALSE(cell.ok());
  EXPECT_TRUE(Contains(cell.status().message(),
                       "cell.yaml:4: validation.require_limits is set, but robot.joints gives no "
                       "acceleration_deg_per_s2 for joint_a1, joint_a2, joint_a3, joint_a4, "
                       "joint_a5, joint_a6 and no jerk_deg_per_s3 for joint_a1,"));
}

TEST_F(CellFolderTest, EstimatedLimitsAreAWarningSayingHow) {
  std::string text = GoodText();
  text.replace(text.find("  joints:\n"), 10,
               "  estimated_limits: 0.1 s from rest to the rated speed\n  joints:\n");
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_TRUE(cell.ok()) << cell.status();
  ASSERT_EQ(cell->warnings.size(), 2u);  // and the defaults of joints 2-6
  EXPECT_TRUE(Contains(cell->warnings[0], "default joint limits"));
  EXPECT_TRUE(Contains(cell->warnings[1],
                       "estimated joint limits: the accelerations and jerks of robot.joints are "
                       "estimates, not the robot maker's data (robot.estimated_limits: 0.1 s "
                       "from rest to the rated speed)"));
  text.replace(text.find("0.1 s from rest to the rated speed"), 34, "''");
  cell = LoadText(text);
  ASSERT_FALSE(cell.ok());
  EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml:11: robot.estimated_limits must say"));
}

// The cells of cells/ give every limit: no default-limit warning. Their accelerations and
// jerks are estimates (their cell.yaml says how), which is said.
TEST(CellTest, TheShippedCellsGiveEveryLimitAndSayTheyAreEstimates) {
  for (const char* name : {"paper", "violations", "deburring"}) {
    SCOPED_TRACE(name);
    absl::StatusOr<Cell> cell = LoadCell(SourceDir() + "/cells/" + name);
    ASSERT_TRUE(cell.ok()) << cell.status();
    ASSERT_EQ(cell->warnings.size(), 1u);
    EXPECT_TRUE(Contains(cell->warnings[0], "estimated joint limits"));
    EXPECT_FALSE(Contains(cell->warnings[0], "default"));
  }
}

TEST_F(CellFolderTest, MissingFolderAndFile) {
  absl::StatusOr<Cell> cell = LoadCell((directory_ / "absent").string());
  ASSERT_FALSE(cell.ok());
  EXPECT_EQ(cell.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Contains(cell.status().message(), "cell folder 'absent' not found"));

  cell = LoadCell(directory_.string());  // no cell.yaml written
  ASSERT_FALSE(cell.ok());
  EXPECT_EQ(cell.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml not found in cell folder"));
}

// The robot loader's errors keep their code and get the cell file's line and key in front.
TEST_F(CellFolderTest, RobotErrorsNameTheCellLine) {
  std::string text = GoodText();
  text.replace(text.find("flange_link: tool0"), 18, "flange_link: nowhere");
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_FALSE(cell.ok());
  EXPECT_EQ(cell.status().code(), absl::StatusCode::kNotFound) << cell.status();
  EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml:3: robot.urdf: "));
  EXPECT_TRUE(Contains(cell.status().message(), "'nowhere'"));
}

TEST_F(CellFolderTest, TooLargeFileIsResourceExhausted) {
  absl::StatusOr<Cell> cell = LoadText(GoodText() + "#" + std::string(kMaxCellFileBytes, 'x'));
  ASSERT_FALSE(cell.ok());
  EXPECT_EQ(cell.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml: is "));
}

TEST_F(CellFolderTest, GarbageNeverCrashes) {
  std::mt19937 random(99);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::string good = GoodText();
  for (int trial = 0; trial < 200; ++trial) {
    std::string text;
    if (trial % 2 == 0) {
      text.resize(random() % 500);
      for (char& c : text) c = static_cast<char>(byte(random));
    } else {
      text = good;
      for (int e = 0; e < 3; ++e) text[random() % text.size()] = static_cast<char>(byte(random));
    }
    absl::StatusOr<Cell> cell = LoadText(text);
    if (!cell.ok()) {
      EXPECT_NE(cell.status().code(), absl::StatusCode::kInternal) << cell.status();
      EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml")) << cell.status();
    }
  }
}

struct CellErrorCase {
  const char* name;
  const char* old_text;  // replaced in the good cell; empty: the whole file is new_text
  const char* new_text;
  absl::StatusCode code;
  const char* message;
};

// Names the case in test listings (ctest shows the parameter).
void PrintTo(const CellErrorCase& c, std::ostream* os) { *os << c.name; }

class CellErrorTest : public CellFolderTest, public ::testing::WithParamInterface<CellErrorCase> {};

TEST_P(CellErrorTest, FailsWithCodeAndMessage) {
  const CellErrorCase& c = GetParam();
  std::string text = GoodText();
  if (std::string(c.old_text).empty()) {
    text = c.new_text;
  } else {
    const std::size_t at = text.find(c.old_text);
    ASSERT_NE(at, std::string::npos) << c.old_text;
    text.replace(at, std::string(c.old_text).size(), c.new_text);
  }
  absl::StatusOr<Cell> cell = LoadText(text);
  ASSERT_FALSE(cell.ok()) << text;
  EXPECT_EQ(cell.status().code(), c.code) << cell.status();
  EXPECT_TRUE(Contains(cell.status().message(), c.message));
}

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;
constexpr auto kNotFound = absl::StatusCode::kNotFound;

// Issue 10: a mesh scale or a cylinder length of 1e308 hung the load of a cell (the scene
// tessellated or scaled it); a URDF joint cycle grew memory without end. Each is an error of
// LoadCell now, naming cell.yaml's robot.urdf line and the link or joint.
TEST_F(CellFolderTest, ABadUrdfOfACellIsAnErrorNamingTheLinkOrJoint) {
  std::ifstream in(PaperDir() + "/robot/kr6_r900.urdf");
  std::stringstream original;
  original << in.rdbuf();
  const std::string collision_mesh = "kr6_r900/link_2.stl\"/></geometry>\n    </collision>";
  ASSERT_NE(original.str().find(collision_mesh), std::string::npos);
  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {collision_mesh, "kr6_r900/link_2.stl\" scale=\"1e308 1 1\"/></geometry>\n    </collision>",
       "link 'link_2' <collision> #1 has a mesh scale whose x magnitude must be within"},
      {collision_mesh,
       "kr6_r900/link_2.stl\"/></geometry>\n    </collision>\n    <collision><geometry>"
       "<cylinder radius=\"0.05\" length=\"1e308\"/></geometry></collision>",
       "link 'link_2' <collision> #2 has a cylinder length that must be within"},
      {collision_mesh,
       "kr6_r900/link_2.stl\"/></geometry>\n    </collision>\n    <collision><geometry><bogus/>"
       "</geometry></collision>",
       "link 'link_2' <collision> #2 has an unknown geometry <bogus>"},
      {"</robot>",
       "<joint name=\"loop\" type=\"fixed\"><parent link=\"link_4\"/><child link=\"link_2\"/>"
       "</joint>\n</robot>",
       "joint 'loop' closes a cycle"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    std::string urdf = original.str();
    urdf.replace(urdf.find(c.from), c.from.size(), c.to);
    std::ofstream(directory_ / "robot.urdf") << urdf;
    std::string text = GoodText();
    const std::string path = PaperDir() + "/robot/kr6_r900.urdf";
    text.replace(text.find(path), path.size(), (directory_ / "robot.urdf").string());
    absl::StatusOr<Cell> cell = LoadText(text);
    ASSERT_FALSE(cell.ok());
    EXPECT_EQ(cell.status().code(), absl::StatusCode::kInvalidArgument) << cell.status();
    EXPECT_TRUE(Contains(cell.status().message(), "cell.yaml:3: robot.urdf: URDF '"));
    EXPECT_TRUE(Contains(cell.status().message(), c.message));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Errors, CellErrorTest,
    ::testing::Values(
        CellErrorCase{"NotAMapping", "", "- a\n- b\n", kInvalid,
                      "cell.yaml:1: the file must be a mapping of keys"},
        CellErrorCase{"EmptyFile", "", "", kInvalid, "the file must be a mapping of keys"},
        // Issue 10: every number within its range (core/common/input_ranges.h).
        CellErrorCase{"PlacementHuge", "xyz_mm: [100, 0, 0]", "xyz_mm: [100, 1e300, 0]", kInvalid,
                      "cell.yaml:9: robot.placement.xyz_mm[1] must be within ±100000 mm, got "
                      "1e+300"},
        CellErrorCase{"RpyHuge", "rpy_deg: [0, 0, 90]", "rpy_deg: [0, 0, 1e20]", kInvalid,
                      "cell.yaml:10: robot.placement.rpy_deg[2] must be within ±36000 deg"},
        CellErrorCase{"CylinderLengthHuge", "length_mm: 300", "length_mm: 1e308", kInvalid,
                      "cell.yaml:32: fixtures[2].cylinder.length_mm must be within [0.001, "
                      "200000] mm, got 1e+308"},
        CellErrorCase{"SphereRadiusHuge", "radius_mm: 25", "radius_mm: 1e300", kInvalid,
                      "cell.yaml:33: fixtures[3].sphere.radius_mm must be within"},
        CellErrorCase{"BoxSizeHuge", "[400, 300, 20]", "[400, 3e8, 20]", kInvalid,
                      "cell.yaml:31: fixtures[1].box.size_mm[1] must be within"},
        CellErrorCase{"BoxSizeTiny", "[400, 300, 20]", "[400, 300, 1e-300]", kInvalid,
                      "cell.yaml:31: fixtures[1].box.size_mm[2] must be within"},
        CellErrorCase{"FeedTiny", "feed_mm_per_s: 50", "feed_mm_per_s: 1e-300", kInvalid,
                      "cell.yaml:21: motion.feed_mm_per_s must be within [0.001, 100000] mm/s, "
                      "got 1e-300"},
        CellErrorCase{"FeedDenormal", "feed_mm_per_s: 50", "feed_mm_per_s: 4.9e-324", kInvalid,
                      "cell.yaml:21: motion.feed_mm_per_s must not be a denormal number"},
        CellErrorCase{"PeriodLong", "  feed_mm_per_s: 50\n",
                      "  feed_mm_per_s: 50\n  period_s: 10\n", kInvalid,
                      "cell.yaml:22: motion.period_s must be within [0.0001, 1] s, got 10"},
        CellErrorCase{"ToleranceDenormal", "  feed_mm_per_s: 50\n",
                      "  feed_mm_per_s: 50\n  tolerance_mm: 1e-310\n", kInvalid,
                      "cell.yaml:22: motion.tolerance_mm must not be a denormal number"},
        CellErrorCase{"AccelerationHuge", "acceleration_deg_per_s2: 100",
                      "acceleration_deg_per_s2: 1e300", kInvalid,
                      "cell.yaml:12: robot.joints.joint_a1.acceleration_deg_per_s2 must be within"},
        CellErrorCase{"WristThresholdHuge", "wrist_singularity_deg: 4",
                      "wrist_singularity_deg: 1000", kInvalid,
                      "cell.yaml:39: validation.wrist_singularity_deg must be within [0, 90] deg"},
        CellErrorCase{"ClearanceHuge", "clearance_mm: 3", "clearance_mm: 1e9", kInvalid,
                      "cell.yaml:37: clearance_mm must be within [0, 1000] mm"},
        CellErrorCase{"YamlSyntax", "  joints:\n", "  joints: [\n", kInvalid, "invalid YAML"},
        CellErrorCase{"UnknownTopLevelKey", "name: test\n", "name: test\nrobots: 1\n", kInvalid,
                      "cell.yaml:2: unknown key 'robots'"},
        CellErrorCase{"UnknownNestedKey", "    xyz_mm: [100, 0, 0]", "    xyz: [100, 0, 0]",
                      kInvalid, "cell.yaml:9: robot.placement: unknown key 'xyz'"},
        CellErrorCase{"DuplicateKey", "name: test\n", "name: test\nname: again\n", kInvalid,
                      "cell.yaml:2: name is given twice"},
        CellErrorCase{"MissingName", "name: test\n", "", kInvalid, "missing required key 'name'"},
        CellErrorCase{"MissingRobot", "", "name: x\n", kInvalid,
                      "cell.yaml:1: missing required key 'robot'"},
        CellErrorCase{"MissingUrdf", "  urdf: ", "  #urdf: ", kInvalid,
                      "missing required key 'robot.urdf'"},
        CellErrorCase{"UnknownRobotKey", "  urdf: ", "  urdf_file: ", kInvalid,
                      "cell.yaml:3: robot: unknown key 'urdf_file'"},
        CellErrorCase{"MissingTcp", "  tcp:\n    xyz_mm: [0, 0, 200]\n    rpy_deg: [180, 0, 0]\n",
                      "", kInvalid, "missing required key 'tool.tcp'"},
        CellErrorCase{"MissingToolpathFile", "{name: t, file: t.csv}", "{name: t}", kInvalid,
                      "cell.yaml:23: missing required key 'toolpaths[0].file'"},
        CellErrorCase{"NameNotAString", "name: test", "name: [a, b]", kInvalid,
                      "cell.yaml:1: name must be a string, got a list"},
        CellErrorCase{"RobotNotAMapping", "", "name: x\nrobot: 5\n", kInvalid,
                      "cell.yaml:2: robot must be a mapping, got the value '5'"},
        CellErrorCase{"XyzTwoNumbers", "[100, 0, 0]", "[100, 0]", kInvalid,
                      "cell.yaml:9: robot.placement.xyz_mm must be a list of 3 numbers, got a "
                      "list of 2"},
        CellErrorCase{"XyzNotANumber", "[100, 0, 0]", "[100, abc, 0]", kInvalid,
                      "cell.yaml:9: robot.placement.xyz_mm[1] must be a finite number, got "
                      "'abc'"},
        CellErrorCase{"RpyNotAList", "rpy_deg: [0, 0, 90]", "rpy_deg: 90", kInvalid,
                      "cell.yaml:10: robot.placement.rpy_deg must be a list of 3 numbers, got "
                      "the value '90'"},
        CellErrorCase{"QuotedNumber", "feed_mm_per_s: 50", "feed_mm_per_s: \"50\"", kInvalid,
                      "cell.yaml:21: motion.feed_mm_per_s must be a number, got the value '50'"},
        CellErrorCase{"FeedZero", "feed_mm_per_s: 50", "feed_mm_per_s: 0", kInvalid,
                      "cell.yaml:21: motion.feed_mm_per_s must be > 0, got 0"},
        CellErrorCase{"FeedNan", "feed_mm_per_s: 50", "feed_mm_per_s: .nan", kInvalid,
                      "cell.yaml:21: motion.feed_mm_per_s must be a finite number, got '.nan'"},
        CellErrorCase{"FeedInfinite", "feed_mm_per_s: 50", "feed_mm_per_s: 1e999", kInvalid,
                      "motion.feed_mm_per_s must be a finite number, got '1e999'"},
        CellErrorCase{"ToleranceNegative", "  feed_mm_per_s: 50\n",
                      "  feed_mm_per_s: 50\n  tolerance_mm: -1\n", kInvalid,
                      "cell.yaml:22: motion.tolerance_mm must be > 0, got -1"},
        CellErrorCase{"PeriodZero", "  feed_mm_per_s: 50\n", "  feed_mm_per_s: 50\n  period_s: 0\n",
                      kInvalid, "cell.yaml:22: motion.period_s must be > 0, got 0"},
        CellErrorCase{"UnknownMotionKey", "  feed_mm_per_s: 50\n", "  feed: 50\n", kInvalid,
                      "cell.yaml:21: motion: unknown key 'feed'"},
        CellErrorCase{"AccelerationZero", "acceleration_deg_per_s2: 100",
                      "acceleration_deg_per_s2: 0", kInvalid,
                      "cell.yaml:12: robot.joints.joint_a1.acceleration_deg_per_s2 must be > 0, "
                      "got 0"},
        CellErrorCase{"JerkNegative", "jerk_deg_per_s3: 1000", "jerk_deg_per_s3: -1000", kInvalid,
                      "cell.yaml:12: robot.joints.joint_a1.jerk_deg_per_s3 must be > 0, got "
                      "-1000"},
        CellErrorCase{"UnknownJointLimitKey", "jerk_deg_per_s3: 1000", "jerk_deg_per_s2: 1000",
                      kInvalid,
                      "cell.yaml:12: robot.joints.joint_a1: unknown key 'jerk_deg_per_s2'"},
        CellErrorCase{"JointNotInUrdf", "    joint_a1:", "    joint_a7:", kInvalid,
                      "cell.yaml:12: robot.joints.joint_a7 is not a joint of the robot's chain in "
                      "kr6_r900.urdf (joints: joint_a1, joint_a2"},
        CellErrorCase{"JointsNotAMapping",
                      "    joint_a1: {acceleration_deg_per_s2: 100, jerk_deg_per_s3: 1000, "
                      "position_margin_deg: 2}",
                      "    - joint_a1", kInvalid,
                      "cell.yaml:12: robot.joints must be a mapping, got a list"},
        CellErrorCase{"UrdfMissing", "kr6_r900.urdf", "none.urdf", kNotFound,
                      "cell.yaml:3: robot.urdf file not found: '"},
        CellErrorCase{"UrdfRelativeMissing", "  urdf: ", "  urdf: robot/none.urdf\n  #", kNotFound,
                      "cell.yaml:3: robot.urdf file not found: 'robot/none.urdf'"},
        CellErrorCase{"PackageFolderMissing", "    cellpath_meshes: ",
                      "    cellpath_meshes: /no/such/folder\n    other: ", kNotFound,
                      "cell.yaml:5: robot.packages.cellpath_meshes folder not found: "
                      "'/no/such/folder'"},
        CellErrorCase{"MeshMissing", "spindle_holder.stl", "nothing.stl", kNotFound,
                      "cell.yaml:19: tool.parts[0].mesh file not found: "
                      "'package://cellpath_meshes/tools/nothing.stl'"},
        CellErrorCase{"UnknownPackage", "package://cellpath_meshes/tools", "package://other/tools",
                      kNotFound, "cell.yaml:19: tool.parts[0].mesh: unknown package 'other'"},
        CellErrorCase{"BadRole", "role: holder", "role: spindle", kInvalid,
                      "cell.yaml:19: tool.parts[0].role must be 'holder' or 'cutter', got "
                      "'spindle'"},
        CellErrorCase{"DuplicatePart", "role: holder}\n",
                      "role: holder}\n    - {name: holder, mesh: package://cellpath_meshes/"
                      "tools/spindle_cutter.stl, role: cutter}\n",
                      kInvalid, "cell.yaml:20: tool.parts[1].name is not unique: 'holder'"},
        CellErrorCase{"PartsNotAList", "  parts:\n    - {", "  parts:\n    {", kInvalid,
                      "cell.yaml:19: tool.parts must be a list, got a mapping"},
        CellErrorCase{"ToolNameMissing", "  name: t\n", "", kInvalid,
                      "missing required key 'tool.name'"},
        CellErrorCase{"ToolpathFileMissing", "file: t.csv", "file: missing.csv", kNotFound,
                      "cell.yaml:23: toolpaths[0].file file not found: 'missing.csv'"},
        CellErrorCase{"DuplicateToolpath", "  - {name: t, file: t.csv}\n",
                      "  - {name: t, file: t.csv}\n  - {name: t, file: t.csv}\n", kInvalid,
                      "cell.yaml:24: toolpaths[1].name is not unique: 't'"},
        CellErrorCase{"ToolpathsNotAList", "  - {name: t, file: t.csv}\n", "  name: t\n", kInvalid,
                      "cell.yaml:23: toolpaths must be a list, got a mapping"},
        CellErrorCase{"ToolpathUnknownKey", "{name: t, file: t.csv}",
                      "{name: t, file: t.csv, feed: 3}", kInvalid,
                      "cell.yaml:23: toolpaths[0]: unknown key 'feed'"},
        CellErrorCase{"UnknownWorkpieceKey", "  length_unit: m\n", "  units: m\n", kInvalid,
                      "cell.yaml:27: workpiece: unknown key 'units'"},
        CellErrorCase{"WorkpieceMeshMissing", "workpieces/paper_blank.stl", "workpieces/none.stl",
                      kNotFound,
                      "cell.yaml:26: workpiece.mesh file not found: "
                      "'package://cellpath_meshes/workpieces/none.stl'"},
        CellErrorCase{"WorkpieceWithoutMesh",
                      "  mesh: package://cellpath_meshes/workpieces/paper_blank.stl\n", "",
                      kInvalid,
                      "cell.yaml:25: workpiece must have exactly one of 'mesh', 'box', "
                      "'cylinder', 'sphere', got 0"},
        CellErrorCase{"FixtureMeshMissing", "fixtures/paper_vise.stl", "fixtures/none.stl",
                      kNotFound,
                      "cell.yaml:30: fixtures[0].mesh file not found: "
                      "'package://cellpath_meshes/fixtures/none.stl'"},
        CellErrorCase{"WrongLengthUnit", "  length_unit: m\n", "  length_unit: cm\n", kInvalid,
                      "cell.yaml:27: workpiece.length_unit must be 'mm', 'm' or 'in', got 'cm'"},
        CellErrorCase{"LengthUnitNotAString", "  length_unit: m\n", "  length_unit: [m]\n",
                      kInvalid, "cell.yaml:27: workpiece.length_unit must be a string, got a list"},
        CellErrorCase{"ToolPartWrongLengthUnit", "length_unit: m,", "length_unit: ft,", kInvalid,
                      "cell.yaml:19: tool.parts[0].length_unit must be 'mm', 'm' or 'in', got "
                      "'ft'"},
        CellErrorCase{"ToolPartPlacementUnknownKey", "placement: {xyz_mm: [0, 0, 1]}",
                      "placement: {xyz: [0, 0, 1]}", kInvalid,
                      "cell.yaml:19: tool.parts[0].placement: unknown key 'xyz'"},
        CellErrorCase{"FixtureTwoShapes",
                      "{name: table, box:", "{name: table, sphere: {radius_mm: 1}, box:", kInvalid,
                      "cell.yaml:31: fixtures[1] must have exactly one of 'mesh', 'box', "
                      "'cylinder', 'sphere', got 2"},
        CellErrorCase{"FixtureNoShape", "box: {size_mm: [400, 300, 20]}, ", "", kInvalid,
                      "cell.yaml:31: fixtures[1] must have exactly one of"},
        CellErrorCase{"FixtureUnknownKey", "{name: table, box:", "{name: table, colour: red, box:",
                      kInvalid, "cell.yaml:31: fixtures[1]: unknown key 'colour'"},
        CellErrorCase{"BoxSizeZero", "[400, 300, 20]", "[400, 0, 20]", kInvalid,
                      "cell.yaml:31: fixtures[1].box.size_mm must be > 0 in x, y and z, got 0 "
                      "in y"},
        CellErrorCase{"BoxUnknownKey", "box: {size_mm:", "box: {size:", kInvalid,
                      "cell.yaml:31: fixtures[1].box: unknown key 'size'"},
        CellErrorCase{"CylinderMissingLength", ", length_mm: 300", "", kInvalid,
                      "missing required key 'fixtures[2].cylinder.length_mm'"},
        CellErrorCase{"SphereRadiusNegative", "radius_mm: 25", "radius_mm: -25", kInvalid,
                      "cell.yaml:33: fixtures[3].sphere.radius_mm must be > 0, got -25"},
        CellErrorCase{"DuplicateFixture", "{name: ball,", "{name: vise,", kInvalid,
                      "cell.yaml:33: fixtures[3].name is not unique: 'vise'"},
        CellErrorCase{"LengthUnitOnPrimitive",
                      "{name: table, box:", "{name: table, length_unit: mm, box:", kInvalid,
                      "cell.yaml:31: fixtures[1].length_unit applies only to a mesh"},
        CellErrorCase{"AllowedPairUnknownBody", "[link_1, fixture/post]",
                      "[link_1, fixture/nothing]", kInvalid,
                      "cell.yaml:35: allowed_collisions[0] ['link_1', 'fixture/nothing'] names an "
                      "unknown body 'fixture/nothing' (bodies: "},
        CellErrorCase{"AllowedPairNotAPair", "[tool/holder, workpiece]", "[tool/holder]", kInvalid,
                      "cell.yaml:36: allowed_collisions[1] must be a pair [body_a, body_b], got a "
                      "list of 1"},
        CellErrorCase{"AllowedPairSameBody", "[tool/holder, workpiece]", "[workpiece, workpiece]",
                      kInvalid,
                      "cell.yaml:36: allowed_collisions[1] ['workpiece', 'workpiece'] "
                      "names the same body twice"},
        CellErrorCase{"AllowedEnvironmentWithoutOctomap", "[tool/holder, workpiece]",
                      "[tool/holder, environment]", kInvalid,
                      "cell.yaml:36: allowed_collisions[1] ['tool/holder', 'environment'] names "
                      "an unknown body 'environment'"},
        CellErrorCase{"AllowedCollisionsNotAList",
                      "allowed_collisions:\n  - [link_1, fixture/post]\n"
                      "  - [tool/holder, workpiece]\n",
                      "allowed_collisions: {a: b}\n", kInvalid,
                      "cell.yaml:34: allowed_collisions must be a list of [body_a, body_b] pairs, "
                      "got a mapping"},
        CellErrorCase{"NegativeClearance", "clearance_mm: 3", "clearance_mm: -1", kInvalid,
                      "cell.yaml:37: clearance_mm must be >= 0, got -1"},
        CellErrorCase{"ClearanceNotANumber", "clearance_mm: 3", "clearance_mm: [3]", kInvalid,
                      "cell.yaml:37: clearance_mm must be a number, got a list"},
        CellErrorCase{"UnknownValidationKey", "  min_singular_value: 0.02", "  min_sv: 0.02",
                      kInvalid, "cell.yaml:42: validation: unknown key 'min_sv'"},
        CellErrorCase{"ValidationNegative", "wrist_singularity_deg: 4", "wrist_singularity_deg: -4",
                      kInvalid,
                      "cell.yaml:39: validation.wrist_singularity_deg must be >= 0, got -4"},
        CellErrorCase{"JointMarginNegative", "position_margin_deg: 2}", "position_margin_deg: -2}",
                      kInvalid,
                      "cell.yaml:12: robot.joints.joint_a1.position_margin_deg must be >= 0, got "
                      "-2"},
        CellErrorCase{"OctomapWrongExtension", "clearance_mm: 3\n",
                      "clearance_mm: 3\nenvironment: {octomap: scan.pcd}\n", kInvalid,
                      "cell.yaml:38: environment.octomap must be an OctoMap file (.bt or .ot), "
                      "got 'scan.pcd'"},
        CellErrorCase{"OctomapMissing", "clearance_mm: 3\n",
                      "clearance_mm: 3\nenvironment: {octomap: scan.bt}\n", kNotFound,
                      "cell.yaml:38: environment.octomap file not found: 'scan.bt'"},
        CellErrorCase{"UnknownEnvironmentKey", "clearance_mm: 3\n",
                      "clearance_mm: 3\nenvironment: {octomap: scan.bt, frame: x}\n", kInvalid,
                      "cell.yaml:38: environment: unknown key 'frame'"}),
    [](const ::testing::TestParamInfo<CellErrorCase>& param) {
      return std::string(param.param.name);
    });

}  // namespace
}  // namespace cellpath::core
