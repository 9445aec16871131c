// The paper cell's collision scene in a CollisionWorld: the paper's poses clear the blank, the
// vise and the robot itself.

#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/robot/ik_solver.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct TablePose {
  double x, y, z, alpha, beta, gamma;
};

// The poses of Table 3 are clear of the workpiece, the vise and the robot itself by more than
// the cell's clearance margin (the path is an air cut above the blank).
TEST(SceneCollisionTest, PaperTable3PosesAreCollisionFree) {
  absl::StatusOr<Cell> cell_or = LoadCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
  ASSERT_TRUE(cell_or.ok()) << cell_or.status();
  const Cell& cell = *cell_or;
  absl::StatusOr<SceneDescription> scene = BuildScene(cell);
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(cell.robot, *scene);
  ASSERT_TRUE(world.ok()) << world.status();
  // The generated link meshes leave room between non-adjacent links: no pair is dropped
  // as always colliding.
  EXPECT_TRUE((*world)->always_colliding_pairs().empty());
  CollisionChecker checker(**world);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(cell.robot);
  const IkSolver& ik = *ik_owner;
  const TablePose poses[] = {
      {550.0, 10.0, 700.0, 5, -25, 10},  {590.0, 10.0, 704.0, 5, -45, 10},
      {590.0, 26.0, 708.0, 15, -45, 15}, {582.0, 42.0, 708.0, 25, -40, 15},
      {570.0, 30.0, 708.0, 20, -35, 15}, {558.0, 42.0, 704.0, 25, -30, 15},
      {550.0, 26.0, 700.0, 15, -25, 15},
  };
  for (const TablePose& pose : poses) {
    SCOPED_TRACE(::testing::Message() << pose.x << ", " << pose.y << ", " << pose.z);
    PoseVector r;
    r.x = pose.x * 1e-3;
    r.y = pose.y * 1e-3;
    r.z = pose.z * 1e-3;
    r.alpha = pose.alpha * kDeg;
    r.beta = pose.beta * kDeg;
    r.gamma = pose.gamma * kDeg;
    const Isometry3 X_BF = cell.X_WB.inverse() * PoseFromVector(r) * cell.tool.X_FT.inverse();
    IkSolutions solutions;
    ik.SolveAll(X_BF, &solutions);
    // The front, elbow-up branch with the wrist away from its singularity (as planned).
    int checked = 0;
    for (int i = 0; i < solutions.count; ++i) {
      const Joints& q = solutions.solutions[i].q;
      if (std::abs(q[4]) < 40 * kDeg || !cell.robot.WithinLimits(q, -30 * kDeg)) continue;
      std::vector<Contact> contacts;
      checker.CheckState(q, cell.validation.clearance, &contacts);
      for (const Contact& c : contacts) {
        ADD_FAILURE() << (*world)->bodies()[c.body_a].name << " - "
                      << (*world)->bodies()[c.body_b].name << " at " << c.distance * 1e3
                      << " mm, q = " << q.transpose() / kDeg;
      }
      ++checked;
    }
    EXPECT_GT(checked, 0);
  }
}

}  // namespace
}  // namespace cellpath::core
