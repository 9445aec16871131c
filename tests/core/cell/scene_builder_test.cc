// BuildScene: the collision scene of a cell (core/cell/scene_builder.cc).

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "absl/strings/match.h"
#include "core/cell/cell.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

std::string SourceDir() { return CELLPATH_SOURCE_DIR; }
std::string PaperDir() { return SourceDir() + "/cells/paper"; }

::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (absl::StrContains(text, part)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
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

const BodyDescription* FindBody(const SceneDescription& scene, const std::string& name) {
  for (const BodyDescription& body : scene.bodies) {
    if (body.name == name) return &body;
  }
  return nullptr;
}

// World bounds of a static body (kWorldFrame).
std::array<Vector3, 2> WorldBounds(const BodyDescription& body) {
  return body.mesh.Transformed(body.X_FB).Bounds();
}

TEST(BuildSceneTest, PaperCellHasLinksToolWorkpieceAndVise) {
  const Cell& cell = PaperCell();
  absl::StatusOr<SceneDescription> scene = BuildScene(cell);
  ASSERT_TRUE(scene.ok()) << scene.status();

  // Every link of the KR 6 R900 URDF has one collision mesh: base_link, link_1..link_6 and
  // the flange adapter tool0.
  const std::vector<std::string> expected = {
      "base_link", "link_1", "link_2",      "link_3",      "link_4",    "link_5",
      "link_6",    "tool0",  "tool/holder", "tool/cutter", "workpiece", "fixture/vise"};
  std::vector<std::string> names;
  for (const BodyDescription& body : scene->bodies) names.push_back(body.name);
  EXPECT_EQ(names, expected);
  EXPECT_EQ(SceneBodyNames(cell), expected);
  for (const BodyDescription& body : scene->bodies) {
    SCOPED_TRACE(body.name);
    EXPECT_GT(body.mesh.triangles.size(), 0u);
    EXPECT_FALSE(body.mesh.vertices.empty());
  }
  EXPECT_TRUE(scene->X_WB.isApprox(cell.X_WB));
  EXPECT_TRUE(scene->octomap_path.empty());
  EXPECT_TRUE(scene->allowed_pairs.empty());

  // Robot links ride on their joint frames, placed by the URDF (X_FB = X_FL·X_LG).
  for (const LinkAttachment& link : cell.robot.links()) {
    const BodyDescription* body = FindBody(*scene, link.name);
    ASSERT_NE(body, nullptr) << link.name;
    EXPECT_EQ(body->kind, BodyKind::kRobotLink);
    EXPECT_EQ(body->frame, link.frame);
    EXPECT_TRUE(body->X_FB.isApprox(link.X_FL * link.collisions[0].X_LG, 1e-15));
  }
  EXPECT_EQ(FindBody(*scene, "base_link")->frame, kBaseFrame);
  EXPECT_EQ(FindBody(*scene, "link_6")->frame, 5);
  // The base link mesh is in metres: about 0.3 m across, 0.205 m tall.
  const std::array<Vector3, 2> base = FindBody(*scene, "base_link")->mesh.Bounds();
  EXPECT_NEAR(base[1].z() - base[0].z(), 0.205, 0.005);

  // Tool parts on frame 5 at the flange; the cutter tip (mesh z 0.200) is the TCP.
  const BodyDescription* holder = FindBody(*scene, "tool/holder");
  const BodyDescription* cutter = FindBody(*scene, "tool/cutter");
  ASSERT_TRUE(holder != nullptr && cutter != nullptr);
  EXPECT_EQ(holder->kind, BodyKind::kToolHolder);
  EXPECT_EQ(cutter->kind, BodyKind::kToolCutter);
  EXPECT_EQ(holder->frame, kDof - 1);
  EXPECT_EQ(cutter->frame, kDof - 1);
  EXPECT_TRUE(cutter->X_FB.isApprox(cell.robot.X_6F(), 1e-15));
  EXPECT_NEAR(cutter->mesh.Bounds()[1].z(), 0.200, 1e-4);

  // The blank: 120 x 80 x 40 mm, top face at z 695 mm under the paper's poses (x 550-604,
  // y 10-42, z 700-710 mm), on the vise.
  const BodyDescription* workpiece = FindBody(*scene, "workpiece");
  const BodyDescription* vise = FindBody(*scene, "fixture/vise");
  ASSERT_TRUE(workpiece != nullptr && vise != nullptr);
  EXPECT_EQ(workpiece->kind, BodyKind::kWorkpiece);
  EXPECT_EQ(workpiece->frame, kWorldFrame);
  EXPECT_EQ(vise->kind, BodyKind::kFixture);
  EXPECT_EQ(vise->frame, kWorldFrame);
  const std::array<Vector3, 2> blank = WorldBounds(*workpiece);
  EXPECT_LT((blank[0] - Vector3(0.517, -0.014, 0.655)).norm(), 1e-6);
  EXPECT_LT((blank[1] - Vector3(0.637, 0.066, 0.695)).norm(), 1e-6);
  EXPECT_LT(blank[0].x(), 0.550);
  EXPECT_GT(blank[1].x(), 0.604);
  EXPECT_LT(blank[0].y(), 0.010);
  EXPECT_GT(blank[1].y(), 0.042);
  EXPECT_LE(blank[1].z(), 0.700 - 0.005 + 1e-9);  // ≥ 5 mm below the lowest tool tip
  const std::array<Vector3, 2> fixture = WorldBounds(*vise);
  EXPECT_NEAR(fixture[0].z(), 0.0, 1e-6);        // stands on the floor
  EXPECT_LT(fixture[1].z(), blank[1].z());       // jaws below the blank's top
  EXPECT_GT(fixture[0].x(), base[1].x() + 0.3);  // far from the robot's base
}

// ---------------------------------------------------------------------------------------------
// Cells written to a temporary folder.

class SceneFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    directory_ =
        fs::temp_directory_path() / ("cellpath_scene_test_" + std::to_string(::getpid()) + name);
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }

  // A cell with the paper robot (URDF `urdf`, default the paper's) and `rest` appended.
  absl::StatusOr<Cell> Load(const std::string& rest, const std::string& urdf = "") {
    const std::string text = "name: test\nrobot:\n  urdf: " +
                             (urdf.empty() ? PaperDir() + "/robot/kr6_r900.urdf" : urdf) +
                             "\n  packages: {cellpath_meshes: " + SourceDir() + "/meshes}\n" + rest;
    std::ofstream(directory_ / "cell.yaml", std::ios::binary) << text;
    return LoadCell(directory_.string());
  }

  // The paper URDF with `from` replaced by `to` (first occurrence), written to the folder.
  std::string EditedUrdf(const std::string& from, const std::string& to) {
    std::ifstream in(PaperDir() + "/robot/kr6_r900.urdf", std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    std::string xml = text.str();
    const std::size_t at = xml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) xml.replace(at, from.size(), to);
    const fs::path path = directory_ / "robot.urdf";
    std::ofstream(path, std::ios::binary) << xml;
    return path.string();
  }

  void CopyMesh(const std::string& from, const std::string& to) {
    fs::copy_file(SourceDir() + "/meshes/" + from, directory_ / to,
                  fs::copy_options::overwrite_existing);
  }

  fs::path directory_;
};

TEST_F(SceneFolderTest, PrimitivesUnitsPlacementsAndSeveralCollisionsPerLink) {
  // link_2 gets a second <collision>: a box 0.1 m off its origin.
  const std::string urdf = EditedUrdf(
      "<geometry><mesh filename=\"package://cellpath_meshes/kr6_r900/link_2.stl\"/></geometry>\n"
      "    </collision>",
      "<geometry><mesh filename=\"package://cellpath_meshes/kr6_r900/link_2.stl\"/></geometry>\n"
      "    </collision>\n    <collision><origin xyz=\"0.1 0 0\"/><geometry>"
      "<box size=\"0.2 0.1 0.05\"/></geometry></collision>");
  CopyMesh("workpieces/paper_blank.stl", "blank_mm.stl");  // declared in mm: 1000x smaller
  absl::StatusOr<Cell> cell = Load(R"(tool:
  name: t
  tcp: {xyz_mm: [0, 0, 200]}
  parts:
    - {name: cutter, mesh: package://cellpath_meshes/tools/spindle_cutter.stl, role: cutter,
       placement: {xyz_mm: [0, 0, 10]}}
workpiece: {name: b, mesh: blank_mm.stl, length_unit: mm, placement: {xyz_mm: [500, 0, 100]}}
fixtures:
  - {name: table, box: {size_mm: [400, 300, 20]}, placement: {xyz_mm: [500, 0, -10]}}
  - {name: post, cylinder: {radius_mm: 50, length_mm: 300}, placement: {xyz_mm: [-500, 0, 150]}}
  - {name: ball, sphere: {radius_mm: 25}, placement: {xyz_mm: [-500, 0, 400]}}
allowed_collisions: [[link_2, fixture/post], [tool/cutter, fixture/ball]]
)",
                                   urdf);
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_TRUE(scene.ok()) << scene.status();

  const BodyDescription* mesh = FindBody(*scene, "link_2/0");
  const BodyDescription* box = FindBody(*scene, "link_2/1");
  ASSERT_TRUE(mesh != nullptr && box != nullptr);
  EXPECT_EQ(FindBody(*scene, "link_2"), nullptr);
  EXPECT_EQ(box->kind, BodyKind::kRobotLink);
  EXPECT_EQ(box->frame, 1);
  const std::array<Vector3, 2> box_bounds = box->mesh.Bounds();
  EXPECT_LT((box_bounds[0] - Vector3(-0.1, -0.05, -0.025)).norm(), 1e-12);
  EXPECT_LT((box_bounds[1] - Vector3(0.1, 0.05, 0.025)).norm(), 1e-12);
  for (const LinkAttachment& link : cell->robot.links()) {
    if (link.name != "link_2") continue;
    ASSERT_EQ(link.collisions.size(), 2u);
    EXPECT_TRUE(box->X_FB.isApprox(link.X_FL * link.collisions[1].X_LG, 1e-15));
    EXPECT_LT((box->X_FB.translation() - link.X_FL * Vector3(0.1, 0, 0)).norm(), 1e-15);
  }

  // A bare link name stands for all its bodies.
  const std::set<std::pair<std::string, std::string>> pairs(scene->allowed_pairs.begin(),
                                                            scene->allowed_pairs.end());
  const std::set<std::pair<std::string, std::string>> expected_pairs = {
      {"link_2/0", "fixture/post"}, {"link_2/1", "fixture/post"}, {"tool/cutter", "fixture/ball"}};
  EXPECT_EQ(pairs, expected_pairs);

  // Tool part placed on the flange.
  const BodyDescription* cutter = FindBody(*scene, "tool/cutter");
  ASSERT_NE(cutter, nullptr);
  EXPECT_TRUE(cutter->X_FB.isApprox(
      cell->robot.X_6F() * TransformFromXyzRpy(Vector3(0, 0, 0.01), Vector3::Zero()), 1e-15));

  // The workpiece mesh read in mm: 0.12 m across becomes 0.12 mm.
  const std::array<Vector3, 2> blank = WorldBounds(*FindBody(*scene, "workpiece"));
  EXPECT_NEAR(blank[1].x() - blank[0].x(), 0.12e-3, 1e-9);
  EXPECT_NEAR(blank[1].z(), 0.100, 1e-9);

  // Primitives centred at their placement.
  const std::array<Vector3, 2> table = WorldBounds(*FindBody(*scene, "fixture/table"));
  EXPECT_LT((table[0] - Vector3(0.3, -0.15, -0.02)).norm(), 1e-12);
  EXPECT_LT((table[1] - Vector3(0.7, 0.15, 0.0)).norm(), 1e-12);
  const std::array<Vector3, 2> post = WorldBounds(*FindBody(*scene, "fixture/post"));
  EXPECT_NEAR(post[0].z(), 0.0, 1e-12);
  EXPECT_NEAR(post[1].z(), 0.3, 1e-12);
  EXPECT_NEAR(post[1].x(), -0.45, 1e-3);
  const std::array<Vector3, 2> ball = WorldBounds(*FindBody(*scene, "fixture/ball"));
  EXPECT_NEAR(ball[1].z(), 0.425, 1e-3);
  EXPECT_NEAR(ball[0].z(), 0.375, 1e-3);
  for (const BodyDescription& body : scene->bodies)
    EXPECT_EQ(body.frame == kWorldFrame,
              absl::StartsWith(body.name, "fixture/") || body.name == "workpiece")
        << body.name;
}

TEST_F(SceneFolderTest, OctomapPathAndPlacementPassThrough) {
  std::ofstream(directory_ / "scan.ot") << "not read by BuildScene";
  absl::StatusOr<Cell> cell = Load(
      "environment: {octomap: scan.ot, placement: {xyz_mm: [1, 2, 3], rpy_deg: [0, 0, 90]}}\n"
      "allowed_collisions: [[environment, base_link]]\n");
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ(scene->octomap_path, (directory_ / "scan.ot").string());
  EXPECT_LT((scene->X_WO.translation() - Vector3(0.001, 0.002, 0.003)).norm(), 1e-15);
  ASSERT_EQ(scene->allowed_pairs.size(), 1u);
  EXPECT_EQ(scene->allowed_pairs[0].first, "environment");
  EXPECT_EQ(SceneBodyNames(*cell).back(), "environment");
}

TEST_F(SceneFolderTest, MissingUrdfMeshNamesBodyAndFile) {
  const std::string urdf = EditedUrdf("kr6_r900/link_3.stl\"/></geometry>\n    </collision>",
                                      "kr6_r900/missing.stl\"/></geometry>\n    </collision>");
  absl::StatusOr<Cell> cell = Load("", urdf);
  ASSERT_TRUE(cell.ok()) << cell.status();  // LoadCell does not read URDF meshes
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kNotFound) << scene.status();
  EXPECT_TRUE(Contains(scene.status().message(),
                       "cell 'test': body 'link_3': mesh file not found: "
                       "'package://cellpath_meshes/kr6_r900/missing.stl'"));
}

TEST_F(SceneFolderTest, UnknownUrdfPackageNamesBody) {
  const std::string urdf = EditedUrdf(
      "package://cellpath_meshes/kr6_r900/link_4.stl\"/></geometry>\n"
      "    </collision>",
      "package://other/link_4.stl\"/></geometry>\n    </collision>");
  absl::StatusOr<Cell> cell = Load("", urdf);
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kNotFound) << scene.status();
  EXPECT_TRUE(
      Contains(scene.status().message(), "body 'link_4': mesh 'package://other/link_4.stl'"));
  EXPECT_TRUE(Contains(scene.status().message(), "unknown package 'other'"));
}

TEST_F(SceneFolderTest, MeshRemovedAfterLoadingNamesBodyAndFile) {
  CopyMesh("workpieces/paper_blank.stl", "blank.stl");
  absl::StatusOr<Cell> cell = Load("workpiece: {name: b, mesh: blank.stl}\n");
  ASSERT_TRUE(cell.ok()) << cell.status();
  fs::remove(directory_ / "blank.stl");
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kNotFound) << scene.status();
  EXPECT_TRUE(
      Contains(scene.status().message(), "cell 'test': body 'workpiece': mesh file not found"));
  EXPECT_TRUE(Contains(scene.status().message(), "blank.stl"));
}

TEST_F(SceneFolderTest, CorruptMeshNamesBodyAndFile) {
  std::ofstream(directory_ / "broken.stl", std::ios::binary) << "solid broken\nfacet normal";
  absl::StatusOr<Cell> cell = Load("fixtures: [{name: jig, mesh: broken.stl}]\n");
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kInvalidArgument) << scene.status();
  EXPECT_TRUE(Contains(scene.status().message(), "cell 'test': body 'fixture/jig': "));
  EXPECT_TRUE(Contains(scene.status().message(), "broken.stl"));
}

// A Cell built or edited in code: BuildScene checks the allowed pairs again.
TEST(BuildSceneTest, AllowedPairNamingAnUnknownBodyIsAnError) {
  Cell cell = PaperCell();
  cell.allowed_collisions.push_back({"link_1", "fixture/none", 0});
  absl::StatusOr<SceneDescription> scene = BuildScene(cell);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(scene.status().message(),
                       "cell 'paper': cell.yaml: allowed_collisions[0] ['link_1', 'fixture/none'] "
                       "names an unknown body 'fixture/none' (bodies: base_link, fixture/vise"));
  cell.allowed_collisions.back() = {"tool/holder", "workpiece", 0};
  scene = BuildScene(cell);
  ASSERT_TRUE(scene.ok()) << scene.status();
  ASSERT_EQ(scene->allowed_pairs.size(), 1u);
  EXPECT_EQ(scene->allowed_pairs[0],
            std::make_pair(std::string("tool/holder"), std::string("workpiece")));
}

}  // namespace
}  // namespace cellpath::core
