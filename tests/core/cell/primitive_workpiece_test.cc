// Box, cylinder and sphere workpieces (cell.yaml workpiece.box / cylinder / sphere, issue 13
// item 5): parsed by the fixtures' parser, built into the collision scene, and seen by real
// FCL queries where they are and not elsewhere.

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/cell/cell.h"
#include "core/geometry/pose.h"
#include "core/robot/ik_solver.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;

std::string SourceDir() { return CELLPATH_SOURCE_DIR; }

// A cell folder with the paper cell's robot and tool and the given workpiece block.
class PrimitiveWorkpieceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    for (char& c : name) c = c == '/' ? '_' : c;
    directory_ = fs::temp_directory_path() /
                 ("cellpath_primitive_workpiece_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }

  absl::StatusOr<Cell> Load(const std::string& workpiece) {
    const std::string text = absl::StrCat(
        "name: primitive\nrobot:\n  urdf: ", SourceDir(),
        "/cells/paper/robot/kr6_r900.urdf\n  packages: {cellpath_meshes: ", SourceDir(),
        "/meshes}\n  base_link: base_link\n  flange_link: tool0\n"
        "tool:\n  name: spindle\n  tcp: {xyz_mm: [0, 0, 200], rpy_deg: [180, 0, 0]}\n"
        "  parts:\n"
        "    - {name: holder, mesh: package://cellpath_meshes/tools/spindle_holder.stl, "
        "role: holder}\n"
        "    - {name: cutter, mesh: package://cellpath_meshes/tools/spindle_cutter.stl, "
        "role: cutter}\n",
        workpiece);
    std::ofstream(directory_ / "cell.yaml", std::ios::binary) << text;
    return LoadCell(directory_.string());
  }

  fs::path directory_;
};

// "[x, y, z]" in millimetres of a point in metres.
std::string Millimetres(const Vector3& p) {
  return absl::StrFormat("[%.9f, %.9f, %.9f]", p.x() * 1e3, p.y() * 1e3, p.z() * 1e3);
}

// The first pose of the paper's Table 3 and a solution of it within the limits, away from the
// wrist singularity (as the scene test of the paper cell takes it).
Joints Table3FirstPose(const Cell& cell) {
  PoseVector r;
  r.x = 0.550;
  r.y = 0.010;
  r.z = 0.700;
  r.alpha = 5 * kDeg;
  r.beta = -25 * kDeg;
  r.gamma = 10 * kDeg;
  const Isometry3 X_BF = cell.X_WB.inverse() * PoseFromVector(r) * cell.tool.X_FT.inverse();
  IkSolutions solutions;
  MakeIkSolver(cell.robot)->SolveAll(X_BF, &solutions);
  for (int i = 0; i < solutions.count; ++i) {
    const Joints& q = solutions.solutions[i].q;
    if (std::abs(q[4]) >= 40 * kDeg && cell.robot.WithinLimits(q, -30 * kDeg)) return q;
  }
  ADD_FAILURE() << "no solution of the first pose of Table 3";
  return Joints::Zero();
}

struct Shape {
  const char* name;
  const char* yaml;  // the workpiece's shape key, e.g. "box: {size_mm: [20, 20, 20]}"
  FixtureShape shape;
  double half_extent;  // [m] the farthest point of the shape from its centre
};

void PrintTo(const Shape& shape, std::ostream* os) { *os << shape.name; }

class PrimitiveWorkpieceShapeTest : public PrimitiveWorkpieceTest,
                                    public ::testing::WithParamInterface<Shape> {};

// The primitive placed on a vertex of the holder (world position from an independent FK:
// flange pose, part placement, the holder's mesh) is in contact with the holder; the same
// primitive 20 mm beyond the clearance below the cutter tip, along the tool axis, is clear of
// every body. Real FCL through BuildScene and CollisionWorld.
TEST_P(PrimitiveWorkpieceShapeTest, CollidesWithTheToolWhereItIsAndNotElsewhere) {
  const Shape& shape = GetParam();
  // Load once to find the pose, then place the workpiece there.
  absl::StatusOr<Cell> probe = Load(absl::StrCat("workpiece: {name: stock, ", shape.yaml, "}\n"));
  ASSERT_TRUE(probe.ok()) << probe.status();
  EXPECT_EQ(probe->workpiece.shape, shape.shape);
  EXPECT_TRUE(probe->workpiece.mesh.empty());
  const Joints q = Table3FirstPose(*probe);
  absl::StatusOr<SceneDescription> probe_scene = BuildScene(*probe);
  ASSERT_TRUE(probe_scene.ok()) << probe_scene.status();
  const BodyDescription* holder = nullptr;
  for (const BodyDescription& body : probe_scene->bodies) {
    if (body.name == "tool/holder") holder = &body;
  }
  ASSERT_NE(holder, nullptr);
  ASSERT_FALSE(holder->mesh.vertices.empty());
  const Isometry3 X_WF = probe->X_WB * probe->robot.ForwardKinematics(q);
  const Vector3 p_W_vertex = X_WF * probe->tool.parts[0].X_FP * holder->mesh.vertices[0];
  const Isometry3 X_WT = X_WF * probe->tool.X_FT;
  const Vector3 z_T = X_WT.linear().col(2);
  const double clearance = probe->validation.clearance;
  const Vector3 p_W_below = X_WT.translation() - (shape.half_extent + clearance + 0.020) * z_T;

  struct Place {
    const char* where;
    Vector3 p_W;
    bool touches;
  };
  for (const Place& place : {Place{"on a holder vertex", p_W_vertex, true},
                             Place{"below the cutter tip", p_W_below, false}}) {
    SCOPED_TRACE(place.where);
    absl::StatusOr<Cell> cell =
        Load(absl::StrCat("workpiece: {name: stock, ", shape.yaml,
                          ", placement: {xyz_mm: ", Millimetres(place.p_W), "}}\n"));
    ASSERT_TRUE(cell.ok()) << cell.status();
    EXPECT_LT((cell->workpiece.X_WP.translation() - place.p_W).norm(), 1e-9);
    absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
    ASSERT_TRUE(scene.ok()) << scene.status();
    const BodyDescription* workpiece = nullptr;
    for (const BodyDescription& body : scene->bodies) {
      if (body.name == "workpiece") workpiece = &body;
    }
    ASSERT_NE(workpiece, nullptr);
    EXPECT_EQ(workpiece->kind, BodyKind::kWorkpiece);
    EXPECT_EQ(workpiece->frame, kWorldFrame);
    ASSERT_FALSE(workpiece->mesh.vertices.empty());
    // The primitive's mesh lies within its extent of its centre, and reaches it.
    double farthest = 0;
    for (const Vector3& v : workpiece->mesh.vertices) farthest = std::max(farthest, v.norm());
    EXPECT_LE(farthest, shape.half_extent + 1e-12);
    EXPECT_GT(farthest, 0.5 * shape.half_extent);
    absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
        CollisionWorld::Create(cell->robot, *scene);
    ASSERT_TRUE(world.ok()) << world.status();
    CollisionChecker checker(**world);
    std::vector<Contact> contacts;
    checker.CheckState(q, clearance, &contacts);
    bool holder_touches = false;
    int workpiece_contacts = 0;
    for (const Contact& c : contacts) {
      const std::string a = (*world)->bodies()[c.body_a].name;
      const std::string b = (*world)->bodies()[c.body_b].name;
      if (a != "workpiece" && b != "workpiece") continue;
      ++workpiece_contacts;
      if ((a == "tool/holder" || b == "tool/holder") && c.distance <= 0) holder_touches = true;
    }
    if (place.touches) {
      EXPECT_TRUE(holder_touches);
    } else {
      EXPECT_EQ(workpiece_contacts, 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, PrimitiveWorkpieceShapeTest,
    ::testing::Values(Shape{"Box", "box: {size_mm: [20, 16, 12]}", FixtureShape::kBox,
                            0.5 * std::sqrt(0.020 * 0.020 + 0.016 * 0.016 + 0.012 * 0.012)},
                      Shape{"Cylinder", "cylinder: {radius_mm: 8, length_mm: 20}",
                            FixtureShape::kCylinder, std::sqrt(0.008 * 0.008 + 0.010 * 0.010)},
                      Shape{"Sphere", "sphere: {radius_mm: 9}", FixtureShape::kSphere, 0.009}),
    [](const ::testing::TestParamInfo<Shape>& param) { return std::string(param.param.name); });

TEST_F(PrimitiveWorkpieceTest, SizesAreInMetresAndTheMeshIsTheFixturesPrimitive) {
  absl::StatusOr<Cell> box = Load(
      "workpiece: {name: stock, box: {size_mm: [120, 80, 40]}, placement: {xyz_mm: [577, 26, "
      "675]}}\n");
  ASSERT_TRUE(box.ok()) << box.status();
  EXPECT_EQ(box->workpiece.name, "stock");
  EXPECT_EQ(box->workpiece.shape, FixtureShape::kBox);
  EXPECT_TRUE(box->workpiece.size.isApprox(Vector3(0.12, 0.08, 0.04), 1e-15));
  absl::StatusOr<SceneDescription> scene = BuildScene(*box);
  ASSERT_TRUE(scene.ok()) << scene.status();
  for (const BodyDescription& body : scene->bodies) {
    if (body.name != "workpiece") continue;
    const std::array<Vector3, 2> bounds = body.mesh.Transformed(body.X_FB).Bounds();
    EXPECT_TRUE(bounds[0].isApprox(Vector3(0.517, -0.014, 0.655), 1e-12)) << bounds[0];
    EXPECT_TRUE(bounds[1].isApprox(Vector3(0.637, 0.066, 0.695), 1e-12)) << bounds[1];
  }
  absl::StatusOr<Cell> cylinder =
      Load("workpiece: {name: bar, cylinder: {radius_mm: 25, length_mm: 300}}\n");
  ASSERT_TRUE(cylinder.ok()) << cylinder.status();
  EXPECT_EQ(cylinder->workpiece.shape, FixtureShape::kCylinder);
  EXPECT_DOUBLE_EQ(cylinder->workpiece.radius, 0.025);
  EXPECT_DOUBLE_EQ(cylinder->workpiece.length, 0.3);
  absl::StatusOr<Cell> sphere = Load("workpiece: {name: ball, sphere: {radius_mm: 40}}\n");
  ASSERT_TRUE(sphere.ok()) << sphere.status();
  EXPECT_EQ(sphere->workpiece.shape, FixtureShape::kSphere);
  EXPECT_DOUBLE_EQ(sphere->workpiece.radius, 0.04);
}

// Bad sizes and shapes are refused naming the cell.yaml line and the field, with the
// fixtures' messages and ranges.
TEST_F(PrimitiveWorkpieceTest, BadSizesAndShapesNameTheField) {
  struct Case {
    const char* workpiece;
    const char* message;
  };
  const Case cases[] = {
      {"workpiece: {name: s, box: {size_mm: [20, 0, 20]}}",
       "cell.yaml:13: workpiece.box.size_mm must be > 0 in x, y and z, got 0 in y"},
      {"workpiece: {name: s, box: {size_mm: [20, 20, 300000]}}",
       "cell.yaml:13: workpiece.box.size_mm[2] must be"},
      {"workpiece: {name: s, box: {size_mm: [20, 20]}}",
       "cell.yaml:13: workpiece.box.size_mm must be a list of 3 numbers, got a list of 2"},
      {"workpiece: {name: s, box: {size: [1, 2, 3]}}", "cell.yaml:13: workpiece.box: unknown key"},
      {"workpiece: {name: s, box: {}}", "missing required key 'workpiece.box.size_mm'"},
      {"workpiece: {name: s, cylinder: {radius_mm: 5}}",
       "missing required key 'workpiece.cylinder.length_mm'"},
      {"workpiece: {name: s, cylinder: {radius_mm: -5, length_mm: 10}}",
       "cell.yaml:13: workpiece.cylinder.radius_mm must be > 0, got -5"},
      {"workpiece: {name: s, cylinder: {radius_mm: 5, length_mm: 0.0001}}",
       "cell.yaml:13: workpiece.cylinder.length_mm must be"},
      {"workpiece: {name: s, sphere: {radius_mm: 0}}",
       "cell.yaml:13: workpiece.sphere.radius_mm must be > 0, got 0"},
      {"workpiece: {name: s, sphere: {radius_mm: abc}}",
       "cell.yaml:13: workpiece.sphere.radius_mm must be a finite number, got 'abc'"},
      {"workpiece: {name: s, sphere: 5}",
       "cell.yaml:13: workpiece.sphere must be a mapping, got the value '5'"},
      {"workpiece: {name: s, sphere: {radius_mm: 5}, box: {size_mm: [1, 1, 1]}}",
       "cell.yaml:13: workpiece must have exactly one of 'mesh', 'box', 'cylinder', 'sphere', "
       "got 2"},
      {"workpiece: {name: s}",
       "cell.yaml:13: workpiece must have exactly one of 'mesh', 'box', 'cylinder', 'sphere', "
       "got 0"},
      {"workpiece: {name: s, length_unit: mm, sphere: {radius_mm: 5}}",
       "cell.yaml:13: workpiece.length_unit applies only to a mesh"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.workpiece);
    absl::StatusOr<Cell> cell = Load(absl::StrCat(c.workpiece, "\n"));
    ASSERT_FALSE(cell.ok());
    EXPECT_EQ(cell.status().code(), absl::StatusCode::kInvalidArgument) << cell.status();
    EXPECT_TRUE(absl::StrContains(cell.status().message(), c.message)) << cell.status();
  }
}

}  // namespace
}  // namespace cellpath::core
