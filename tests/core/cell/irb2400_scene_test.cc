// The ABB IRB 2400 of ../shared/fixtures as a cell: its URDF with package:// mesh URIs, its
// real binary STL collision meshes, and its self-collision at the zero pose (adjacent links
// allowed by default). Skips when ../shared is absent.

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

const std::string kPackage =
    std::string(CELLPATH_SHARED_DIR) + "/fixtures/robots/abb_irb2400_support";

TEST(Irb2400SceneTest, RealMeshesLoadAndZeroPoseIsSelfCollisionFree) {
  if (!std::filesystem::exists(kPackage + "/urdf/irb2400.urdf")) {
    GTEST_SKIP() << "../shared/fixtures is absent: " << kPackage;
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "cellpath_irb2400_cell";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cell.yaml") << "name: irb2400\n"
                                      "robot:\n"
                                      "  urdf: package://abb_irb2400_support/urdf/irb2400.urdf\n"
                                      "  packages:\n"
                                      "    abb_irb2400_support: "
                                   << kPackage << "\n  flange_link: tool0\n";
  absl::StatusOr<Cell> cell = LoadCell(dir.string());
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_TRUE(scene.ok()) << scene.status();
  // base_link, link_1 … link_6: each with its collision STL (link_2 uses link_2_whole.stl).
  ASSERT_EQ(scene->bodies.size(), 7u);
  for (const BodyDescription& body : scene->bodies) {
    EXPECT_GT(body.mesh.triangles.size(), 50u) << body.name;
    const auto bounds = body.mesh.Bounds();
    const double size = (bounds[1] - bounds[0]).norm();
    EXPECT_GT(size, 0.05) << body.name;
    EXPECT_LT(size, 1.5) << body.name;
  }
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(cell->robot, *scene);
  ASSERT_TRUE(world.ok()) << world.status();
  EXPECT_FALSE((*world)->checked_pairs().empty());
  CollisionChecker checker(**world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), 0.0, &contacts);
  for (const Contact& c : contacts) {
    ADD_FAILURE() << (*world)->bodies()[c.body_a].name << " touches "
                  << (*world)->bodies()[c.body_b].name;
  }
  // The pair the meshes make touch in every configuration (link_4's mesh reaches over the
  // wrist to link_6) is found and reported, not checked.
  std::vector<std::string> always;
  for (const auto& [a, b] : (*world)->always_colliding_pairs()) {
    always.push_back((*world)->bodies()[a].name + "-" + (*world)->bodies()[b].name);
  }
  EXPECT_EQ(always, std::vector<std::string>{"link_4-link_6"});
  // The check is not vacuous: some configurations within the limits make the arm touch
  // itself (e.g. the forearm folded onto the base).
  std::mt19937 rng(7);
  int colliding = 0;
  for (int i = 0; i < 300; ++i) {
    Joints q;
    for (int j = 0; j < kDof; ++j) {
      const JointLimits& l = cell->robot.joints()[j].limits;
      q[j] = std::uniform_real_distribution<double>(l.lower, l.upper)(rng);
    }
    contacts.clear();
    checker.CheckState(q, 0.0, &contacts);
    colliding += contacts.empty() ? 0 : 1;
  }
  EXPECT_GT(colliding, 0);
  RecordProperty("self_colliding_random_configurations", colliding);
}

}  // namespace
}  // namespace cellpath::core
