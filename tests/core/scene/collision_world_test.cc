// CollisionWorld / CollisionChecker with real FCL queries on the KR6 R900 chain of the paper
// cell (cells/paper/robot/kr6_r900.urdf) and primitive meshes placed at known positions.
// At q = 0 the KR6 frames are aligned with the base; their origins are (m): frame 0
// (0, 0, 0.4), frame 1 (0.025, 0, 0.4), frame 2 (0.48, 0, 0.4), frame 3 (0.48, 0, 0.435),
// frame 4 (0.9, 0, 0.435), frame 5 (0.98, 0, 0.435). Joint 1 turns about −z, joint 6 about −x.

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <unistd.h>
#include "tests/common/allocation_counter.h"
#include "tests/common/box_mesh.h"
#include "tests/common/checked_pairs.h"
#include "tests/common/paper_robot.h"
#include "tests/common/voxel_block.h"

#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"

using cellpath_allocation::allocations;

namespace cellpath::core {
namespace {

TriangleMesh Box(const Vector3& size) { return testing::BoxMesh(size); }

Isometry3 Translation(double x, double y, double z) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = Vector3(x, y, z);
  return X;
}

BodyDescription Body(const std::string& name, BodyKind kind, int frame, const Isometry3& X_FB,
                     const Vector3& size) {
  BodyDescription body;
  body.name = name;
  body.kind = kind;
  body.frame = frame;
  body.X_FB = X_FB;
  body.mesh = Box(size);
  return body;
}

class CollisionWorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = testing::LoadPaperRobot();
    ASSERT_NE(robot_, nullptr);
  }

  std::unique_ptr<CollisionWorld> Create(const SceneDescription& scene) {
    auto world = CollisionWorld::Create(*robot_, scene);
    EXPECT_TRUE(world.ok()) << world.status();
    return world.ok() ? *std::move(world) : nullptr;
  }

  static bool Checked(const CollisionWorld& world, const std::string& a, const std::string& b) {
    return testing::IsCheckedPair(world, a, b);
  }

  std::unique_ptr<RobotModel> robot_;
};

// A 20 mm cube on frame 5 above a 100 mm workpiece cube; joint 6 tilts the probe by 0.3 rad
// about x, so its lowest edge is 10·(cos 0.3 + sin 0.3) mm below the frame origin.
TEST_F(CollisionWorldTest, TwoBoxesGiveKnownDistanceAndWitnessPoints) {
  SceneDescription scene;
  scene.X_WB = Translation(0.1, 0.2, 0.0);
  scene.bodies.push_back(
      Body("probe", BodyKind::kRobotLink, 5, Isometry3::Identity(), Vector3::Constant(0.02)));
  scene.bodies.push_back(Body("workpiece", BodyKind::kWorkpiece, kWorldFrame,
                              Translation(1.08, 0.2, 0.345), Vector3::Constant(0.1)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_TRUE(Checked(*world, "probe", "workpiece"));
  CollisionChecker checker(*world);
  Joints q = Joints::Zero();
  q[5] = 0.3;
  std::vector<Contact> contacts;
  checker.CheckState(q, 0.05, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  const Contact& c = contacts[0];
  const double expected = (0.435 - 0.01 * (std::cos(0.3) + std::sin(0.3))) - 0.395;
  EXPECT_NEAR(c.distance, expected, 1e-9);
  const int probe = world->FindBody("probe");
  const Vector3 p_probe = c.body_a == probe ? c.p_a : c.p_b;
  const Vector3 p_work = c.body_a == probe ? c.p_b : c.p_a;
  EXPECT_NEAR((p_probe - p_work).norm(), expected, 1e-9);
  EXPECT_NEAR(p_work.z(), 0.395, 1e-9);  // on the workpiece's top face, in the world
  EXPECT_NEAR(p_probe.z(), 0.395 + expected, 1e-9);
  EXPECT_NEAR(p_probe.x(), p_work.x(), 1e-9);
  // The lowest edge runs along x, 10·(cos 0.3 − sin 0.3) mm beside the frame origin.
  EXPECT_NEAR(std::abs(p_probe.y() - 0.2), 0.01 * (std::cos(0.3) - std::sin(0.3)), 1e-9);
  EXPECT_GE(p_probe.x(), 1.08 - 0.01 - 1e-9);
  EXPECT_LE(p_probe.x(), 1.08 + 0.01 + 1e-9);

  // Below the distance as margin: nothing; the other way round the pair comes back.
  checker.CheckState(q, expected - 1e-4, &contacts);
  EXPECT_TRUE(contacts.empty());
}

TEST_F(CollisionWorldTest, PenetrationGivesContact) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("probe", BodyKind::kRobotLink, 5, Isometry3::Identity(), Vector3::Constant(0.02)));
  scene.bodies.push_back(Body("fixture", BodyKind::kFixture, kWorldFrame,
                              Translation(0.98, 0.0, 0.41), Vector3::Constant(0.05)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  CollisionChecker checker(*world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), 0.0, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].distance, 0.0);
  // The probe (z ∈ [0.425, 0.445]) dips 10 mm into the fixture (top face z = 0.435). FCL's
  // witness points of intersecting meshes lie on intersecting triangles, not necessarily at
  // one point: only check they are on the probe's side of the overlap.
  EXPECT_GE(contacts[0].p_a.z(), 0.425 - 1e-9);
  EXPECT_LE(contacts[0].p_a.z(), 0.445 + 1e-9);
}

TEST_F(CollisionWorldTest, AdjacentAndSameFrameLinksAreNotChecked) {
  SceneDescription scene;
  // Overlapping boxes around (0.48, 0, 0.42): links on frames 1, 2, 3 and a second on 2.
  const Vector3 size = Vector3::Constant(0.1);
  scene.bodies.push_back(
      Body("link_2", BodyKind::kRobotLink, 1, Translation(0.455, 0, 0.02), size));
  scene.bodies.push_back(Body("link_3", BodyKind::kRobotLink, 2, Translation(0, 0, 0.02), size));
  scene.bodies.push_back(
      Body("link_3b", BodyKind::kRobotLink, 2, Translation(0.01, 0, 0.02), size));
  scene.bodies.push_back(Body("link_4", BodyKind::kRobotLink, 3, Translation(0, 0, -0.015), size));
  scene.always_colliding_samples = 0;  // these boxes overlap in every pose: keep the pair
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_FALSE(Checked(*world, "link_2", "link_3"));   // frames 1, 2: adjacent
  EXPECT_FALSE(Checked(*world, "link_3", "link_3b"));  // same frame
  EXPECT_FALSE(Checked(*world, "link_3", "link_4"));   // frames 2, 3
  EXPECT_TRUE(Checked(*world, "link_2", "link_4"));    // frames 1, 3
  EXPECT_EQ(world->checked_pairs().size(), 1u);
  CollisionChecker checker(*world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), 0.01, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].distance, 0.0);
  EXPECT_EQ(world->bodies()[contacts[0].body_a].name, "link_2");
  EXPECT_EQ(world->bodies()[contacts[0].body_b].name, "link_4");
}

TEST_F(CollisionWorldTest, PairTouchingInEveryPoseIsReportedNotChecked) {
  SceneDescription scene;
  const Vector3 size = Vector3::Constant(0.1);
  scene.bodies.push_back(
      Body("link_2", BodyKind::kRobotLink, 1, Translation(0.455, 0, 0.02), size));
  scene.bodies.push_back(Body("link_4", BodyKind::kRobotLink, 3, Translation(0, 0, -0.015), size));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  ASSERT_EQ(world->always_colliding_pairs().size(), 1u);
  EXPECT_TRUE(world->checked_pairs().empty());
  scene.always_colliding_samples = 0;
  EXPECT_EQ(Create(scene)->checked_pairs().size(), 1u);
}

TEST_F(CollisionWorldTest, AllowedPairIsSkipped) {
  SceneDescription scene;
  const Vector3 size = Vector3::Constant(0.1);
  scene.bodies.push_back(
      Body("link_2", BodyKind::kRobotLink, 1, Translation(0.455, 0, 0.02), size));
  scene.bodies.push_back(Body("link_4", BodyKind::kRobotLink, 3, Translation(0, 0, -0.015), size));
  scene.allowed_pairs.emplace_back("link_4", "link_2");
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_TRUE(world->checked_pairs().empty());
  CollisionChecker checker(*world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), 0.01, &contacts);
  EXPECT_TRUE(contacts.empty());

  scene.allowed_pairs = {{"link_2", "no_such_link"}};
  auto failed = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(failed.status().message().find("no_such_link"), std::string::npos);
}

// Holder and cutter on frame 5, both dipping into the workpiece: only the holder reports.
TEST_F(CollisionWorldTest, CutterMayTouchWorkpieceHolderMayNot) {
  SceneDescription scene;
  scene.bodies.push_back(Body("tool/holder", BodyKind::kToolHolder, 5, Translation(0.05, 0, 0),
                              Vector3(0.1, 0.06, 0.06)));
  scene.bodies.push_back(Body("tool/cutter", BodyKind::kToolCutter, 5, Translation(0.13, 0, 0),
                              Vector3(0.06, 0.01, 0.01)));
  scene.bodies.push_back(
      Body("link_6", BodyKind::kRobotLink, 5, Isometry3::Identity(), Vector3::Constant(0.05)));
  scene.bodies.push_back(
      Body("link_5", BodyKind::kRobotLink, 4, Isometry3::Identity(), Vector3::Constant(0.05)));
  scene.bodies.push_back(
      Body("link_3", BodyKind::kRobotLink, 2, Isometry3::Identity(), Vector3::Constant(0.05)));
  scene.bodies.push_back(Body("workpiece", BodyKind::kWorkpiece, kWorldFrame,
                              Translation(1.11, 0, 0.435), Vector3(0.08, 0.2, 0.2)));
  scene.bodies.push_back(Body("fixture", BodyKind::kFixture, kWorldFrame, Translation(1.5, 0, 0),
                              Vector3::Constant(0.1)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_FALSE(Checked(*world, "tool/cutter", "workpiece"));
  EXPECT_TRUE(Checked(*world, "tool/holder", "workpiece"));
  EXPECT_TRUE(Checked(*world, "tool/cutter", "fixture"));
  EXPECT_TRUE(Checked(*world, "tool/holder", "fixture"));
  EXPECT_FALSE(Checked(*world, "tool/holder", "tool/cutter"));
  EXPECT_FALSE(Checked(*world, "tool/holder", "link_6"));
  EXPECT_FALSE(Checked(*world, "tool/holder", "link_5"));
  EXPECT_TRUE(Checked(*world, "tool/holder", "link_3"));
  EXPECT_TRUE(Checked(*world, "tool/cutter", "link_3"));
  EXPECT_FALSE(Checked(*world, "workpiece", "fixture"));
  CollisionChecker checker(*world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), 0.0, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  const std::string a = world->bodies()[contacts[0].body_a].name;
  const std::string b = world->bodies()[contacts[0].body_b].name;
  EXPECT_EQ(a, "tool/holder");
  EXPECT_EQ(b, "workpiece");
}

// A 40 mm cube on frame 0, 0.6 m out along x; joint 1 swings it about the vertical axis.
struct SweepContext {
  Joints q0, q1;
  double t0, t1;
};

Joints LinearState(const void* context, double t) {
  const auto& c = *static_cast<const SweepContext*>(context);
  const double u = (t - c.t0) / (c.t1 - c.t0);
  return c.q0 + u * (c.q1 - c.q0);
}

TEST_F(CollisionWorldTest, ThinPlatePassedBetweenSamplesIsFound) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_1", BodyKind::kRobotLink, 0, Translation(0.6, 0, 0), Vector3::Constant(0.04)));
  // A 1 mm plate in the x-z plane through the cube's path at q1 = 0.
  scene.bodies.push_back(Body("plate", BodyKind::kFixture, kWorldFrame, Translation(0.6, 0, 0.4),
                              Vector3(0.3, 0.001, 0.3)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  CollisionChecker checker(*world);
  // 0.2 rad in 4 ms (50 rad/s): the cube moves 120 mm between the two states.
  SweepContext sweep;
  sweep.q0 = Joints::Zero();
  sweep.q1 = Joints::Zero();
  sweep.q0[0] = -0.1;
  sweep.q1[0] = 0.1;
  sweep.t0 = 0;
  sweep.t1 = 0.004;
  std::vector<Contact> contacts;
  checker.CheckState(sweep.q0, 0.01, &contacts);
  EXPECT_TRUE(contacts.empty());
  checker.CheckState(sweep.q1, 0.01, &contacts);
  EXPECT_TRUE(contacts.empty());

  const std::vector<CheckedState> states = {{sweep.t0, sweep.q0}, {sweep.t1, sweep.q1}};
  MotionCheckResult result;
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result);
  ASSERT_EQ(result.findings.size(), 1u);
  const MotionCheckResult::Finding& finding = result.findings[0];
  EXPECT_EQ(finding.contact.distance, 0.0);
  EXPECT_GT(finding.t, 0.0);
  EXPECT_LT(finding.t, 0.004);
  EXPECT_GE(result.subdivisions, 1u);
  // The state at the reported time really touches the plate.
  checker.CheckState(LinearState(&sweep, finding.t), 0.0, &contacts);
  EXPECT_EQ(contacts.size(), 1u);
  EXPECT_EQ(result.closest.distance, 0.0);

  // Without state_at the joints are taken as linear between states: same answer here.
  checker.CheckMotion(states, nullptr, nullptr, 0.01, &result);
  EXPECT_EQ(result.findings.size(), 1u);
}

TEST_F(CollisionWorldTest, ThinPlateOffThePathIsProvenClearBySubdivision) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_1", BodyKind::kRobotLink, 0, Translation(0.6, 0, 0), Vector3::Constant(0.04)));
  // The same plate, but above the cube's path (cube top at z = 0.42, plate bottom 0.425).
  scene.bodies.push_back(Body("plate", BodyKind::kFixture, kWorldFrame, Translation(0.6, 0, 0.575),
                              Vector3(0.3, 0.001, 0.3)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  CollisionChecker checker(*world);
  SweepContext sweep{Joints::Zero(), Joints::Zero(), 0, 0.004};
  sweep.q0[0] = -0.1;
  sweep.q1[0] = 0.1;
  MotionCheckResult result;
  checker.CheckMotion({{sweep.t0, sweep.q0}, {sweep.t1, sweep.q1}}, &LinearState, &sweep, 0.001,
                      &result);
  EXPECT_TRUE(result.findings.empty());
  EXPECT_GE(result.subdivisions, 1u);
  // The clearance is a minimum over the states: at both ends the cube is about 40 mm from
  // the plate, beyond the margin (the default horizon), so only the bound is known; with a
  // horizon past it the ends' distance is measured (the 5 mm between them is not a state).
  EXPECT_FALSE(result.clearance.exact);
  EXPECT_EQ(result.clearance.at_least, 0.001);
  checker.CheckMotion({{sweep.t0, sweep.q0}, {sweep.t1, sweep.q1}}, &LinearState, &sweep, 0.001,
                      &result, nullptr, {0.1, 0});
  EXPECT_TRUE(result.findings.empty());
  ASSERT_TRUE(result.clearance.exact);
  double at_ends = 1;  // by an exact query at each end
  for (const Joints& q : {sweep.q0, sweep.q1}) {
    std::vector<Contact> contacts;
    checker.CheckState(q, 0.1, &contacts);
    ASSERT_EQ(contacts.size(), 1u);
    at_ends = std::min(at_ends, contacts[0].distance);
  }
  EXPECT_GT(at_ends, 0.03);
  EXPECT_LE(result.clearance.closest.distance, at_ends * 1.01 + 1e-4);
  EXPECT_GE(result.clearance.closest.distance, at_ends - 1e-9);
  EXPECT_LE(result.clearance.at_least, at_ends);
}

// 40 mm cube 55 mm above a wide workpiece, swung slowly by joint 1: distance stays 55 mm.
TEST_F(CollisionWorldTest, MotionFiftyMillimetresClearIsMostlySkippedByBound) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_1", BodyKind::kRobotLink, 0, Translation(0.6, 0, 0), Vector3::Constant(0.04)));
  scene.bodies.push_back(
      Body("link_5", BodyKind::kRobotLink, 4, Isometry3::Identity(), Vector3::Constant(0.04)));
  scene.bodies.push_back(Body("workpiece", BodyKind::kWorkpiece, kWorldFrame,
                              Translation(0.0, 0.0, 0.225), Vector3(2.0, 2.0, 0.2)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  CollisionChecker checker(*world);
  SweepContext sweep{Joints::Zero(), Joints::Zero(), 0, 0.4};
  sweep.q0[0] = 0.3;
  sweep.q1[0] = 0.5;
  std::vector<CheckedState> states;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.004 * k;
    states.push_back({t, LinearState(&sweep, t)});
  }
  MotionCheckResult result;
  // The check alone (no clearance horizon beyond the margin).
  const ClearanceHorizons margin_only{0, 0};
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result, nullptr, margin_only);
  EXPECT_TRUE(result.findings.empty());
  EXPECT_EQ(result.subdivisions, 0u);
  const size_t checks = states.size() * world->checked_pairs().size();
  // Every pair at every state is either queried or skipped.
  EXPECT_EQ(result.exact_queries + result.skipped_by_bound, checks);
  EXPECT_GT(result.skipped_by_bound, 8 * checks / 10)
      << "exact " << result.exact_queries << " of " << checks;
  EXPECT_FALSE(result.clearance.exact);
  EXPECT_EQ(result.clearance.at_least, 0.01);
  // With a horizon past 55 mm the minimum is measured, to 1%.
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result, nullptr, {0.1, 0});
  ASSERT_TRUE(result.clearance.exact);
  EXPECT_NEAR(result.clearance.closest.distance, 0.055, 0.01 * 0.055);
  EXPECT_GE(result.clearance.closest.distance, 0.055 - 1e-9);
  EXPECT_NEAR(std::abs(result.clearance.closest.p_a.z() - result.clearance.closest.p_b.z()),
              result.clearance.closest.distance, 1e-9);
  EXPECT_LE(result.clearance.at_least, 0.055);

  // After warm-up a check with nothing to report allocates nothing.
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result, nullptr, margin_only);
  const long before = allocations.load();
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result, nullptr, margin_only);
  EXPECT_EQ(allocations.load(), before);
  EXPECT_TRUE(result.findings.empty());
}

// A plate on frame 0 (0.6 m out, 2 mm thick) turned by joint 1 face first at a wall, in
// states 15 µm of motion apart, at several margins: every state where the state check finds
// the wall within the margin is a finding of the motion check. A query that FCL prunes at its
// cap proves only cap/(1 + its relative error), not the cap (thin plates have bounding
// volumes as tight as that): taking the cap as the bound skipped states within the margin.
TEST_F(CollisionWorldTest, EveryStateWithinTheMarginIsFoundWhenApproachingAWall) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_1", BodyKind::kRobotLink, 0, Translation(0.6, 0, 0), Vector3(0.04, 0.002, 0.04)));
  // Walls in the x-z plane on both sides of the cube's path (either way of turning).
  for (const double y : {-0.08, 0.08}) {
    scene.bodies.push_back(Body(y < 0 ? "wall_a" : "wall_b", BodyKind::kFixture, kWorldFrame,
                                Translation(0.6, y, 0.4), Vector3(0.3, 0.002, 0.3)));
  }
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  CollisionChecker checker(*world);
  // q1 from 0 to 0.13 rad: the plate's face (1 mm from its centre, 78 mm from a wall's)
  // moves 78 mm along its arc, to the wall.
  constexpr int kStates = 4000;
  SweepContext sweep{Joints::Zero(), Joints::Zero(), 0, 0.004 * kStates};
  sweep.q1[0] = 0.13;
  std::vector<CheckedState> states;
  for (int k = 0; k <= kStates; ++k) {
    const double t = 0.004 * k;
    states.push_back({t, LinearState(&sweep, t)});
  }
  std::vector<Contact> contacts;
  for (const double margin : {0.003, 0.01, 0.025, 0.04}) {
    MotionCheckResult result;
    checker.CheckMotion(states, &LinearState, &sweep, margin, &result);
    std::vector<bool> found(states.size(), false);
    for (const MotionCheckResult::Finding& f : result.findings) {
      const auto k = static_cast<size_t>(std::lround(f.t / 0.004));
      if (std::abs(f.t - 0.004 * static_cast<double>(k)) < 1e-12) found[k] = true;
    }
    int within = 0, missed = 0;
    for (size_t k = 0; k < states.size(); ++k) {
      checker.CheckState(states[k].q, margin, &contacts);
      if (contacts.empty()) continue;
      ++within;
      // A state exactly at the margin (within FCL's rounding) may go either way.
      if (!found[k] && contacts[0].distance < margin - 1e-9) ++missed;
    }
    EXPECT_GT(within, 100) << "margin " << margin;

    EXPECT_EQ(missed, 0) << "margin " << margin << ": " << within << " states within it";
  }
}

TEST_F(CollisionWorldTest, OctomapIsHitByALink) {
  // The 4×4×4 voxel block around (0.6, 0.1, 0.4) in the OctoMap frame.
  octomap::OcTree tree = testing::VoxelBlock();
  const std::string bt = testing::TempPath("collision_world_test", ".bt");
  const std::string ot = testing::TempPath("collision_world_test", ".ot");
  ASSERT_TRUE(tree.writeBinary(bt));
  ASSERT_TRUE(tree.write(ot));

  for (const std::string& path : {bt, ot}) {
    SceneDescription scene;
    scene.bodies.push_back(
        Body("link_1", BodyKind::kRobotLink, 0, Translation(0.6, 0, 0), Vector3::Constant(0.04)));
    scene.octomap_path = path;
    auto world = Create(scene);
    ASSERT_NE(world, nullptr);
    const int environment = world->FindBody("environment");
    ASSERT_GE(environment, 0);
    EXPECT_EQ(world->bodies()[environment].kind, BodyKind::kEnvironment);
    EXPECT_GT(world->bodies()[environment].triangles, 0);  // occupied leaves (pruned)
    EXPECT_EQ(world->checked_pairs().size(), 1u);
    EXPECT_GT(world->memory_bytes(), 0u);

    CollisionChecker checker(*world);
    std::vector<Contact> contacts;
    // At q = 0 the cube spans y ∈ [−0.02, 0.02]; the block starts at y = 0.08.
    checker.CheckState(Joints::Zero(), 0.1, &contacts);
    ASSERT_EQ(contacts.size(), 1u) << path;
    EXPECT_NEAR(contacts[0].distance, 0.06, 1e-5) << path;
    const int link = world->FindBody("link_1");
    const Vector3 p_link = contacts[0].body_a == link ? contacts[0].p_a : contacts[0].p_b;
    EXPECT_NEAR(p_link.y(), 0.02, 1e-5);  // on the cube's +y face, in the world

    // Joint 1 turns about −z: q1 = −0.17 brings the cube to y ≈ 0.1, into the block.
    SweepContext sweep{Joints::Zero(), Joints::Zero(), 0, 0.2};
    sweep.q1[0] = -0.3;
    std::vector<CheckedState> states;
    for (int k = 0; k <= 50; ++k) states.push_back({0.004 * k, LinearState(&sweep, 0.004 * k)});
    MotionCheckResult result;
    checker.CheckMotion(states, &LinearState, &sweep, 0.005, &result);
    ASSERT_FALSE(result.findings.empty()) << path;
    bool contact = false;
    for (const auto& finding : result.findings) contact |= finding.contact.distance == 0.0;
    EXPECT_TRUE(contact) << path;
    EXPECT_EQ(result.closest.distance, 0.0);
  }
  std::filesystem::remove(bt);
  std::filesystem::remove(ot);
}

TEST_F(CollisionWorldTest, MemoryAndLookup) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_3", BodyKind::kRobotLink, 2, Isometry3::Identity(), Vector3::Constant(0.05)));
  scene.bodies.push_back(Body("workpiece", BodyKind::kWorkpiece, kWorldFrame, Translation(1, 0, 0),
                              Vector3::Constant(0.1)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_GT(world->memory_bytes(), 0u);
  EXPECT_EQ(world->FindBody("workpiece"), 1);
  EXPECT_EQ(world->FindBody("nothing"), -1);
  ASSERT_EQ(world->bodies().size(), 2u);
  EXPECT_EQ(world->bodies()[0].triangles, 12);
}

TEST_F(CollisionWorldTest, EmptyMeshIsAnErrorNamingTheBody) {
  SceneDescription scene;
  BodyDescription body =
      Body("tool/holder", BodyKind::kToolHolder, 5, Isometry3::Identity(), Vector3::Constant(0.05));
  body.mesh.triangles.clear();
  scene.bodies.push_back(body);
  auto world = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(world.ok());
  EXPECT_EQ(world.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(world.status().message().find("'tool/holder'"), std::string::npos) << world.status();
  EXPECT_NE(world.status().message().find("empty mesh"), std::string::npos) << world.status();
}

TEST_F(CollisionWorldTest, BadFrameAndDuplicateNameAreErrors) {
  SceneDescription scene;
  scene.bodies.push_back(
      Body("link_9", BodyKind::kRobotLink, 6, Isometry3::Identity(), Vector3::Constant(0.05)));
  auto world = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(world.ok());
  EXPECT_NE(world.status().message().find("'link_9' frame"), std::string::npos) << world.status();
  scene.bodies = {
      Body("a", BodyKind::kFixture, kWorldFrame, Isometry3::Identity(), Vector3::Ones()),
      Body("a", BodyKind::kFixture, kWorldFrame, Isometry3::Identity(), Vector3::Ones())};
  world = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(world.ok());
  EXPECT_NE(world.status().message().find("used twice"), std::string::npos) << world.status();
}

TEST_F(CollisionWorldTest, MissingOctomapIsAnErrorNamingTheFile) {
  SceneDescription scene;
  scene.octomap_path = "/nonexistent/scan_of_cell.bt";
  auto world = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(world.ok());
  EXPECT_EQ(world.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(world.status().message().find("scan_of_cell.bt"), std::string::npos) << world.status();
}

// A body on a mimic frame (a lever on link_1 turning with joint 3): CheckState and
// CheckMotion place it per state without allocating after warm-up.
TEST(CollisionWorldMimicTest, MimicFrameBodiesAllocateNothingPerState) {
  const std::string lever = R"(
  <link name="lever"/>
  <joint name="lever_joint" type="revolute"><parent link="link_1"/><child link="lever"/>
    <origin xyz="0.025 0.15 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/>
    <mimic joint="joint_a3" multiplier="-1"/></joint>
</robot>)";
  std::ifstream file(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/robot/kr6_r900.urdf");
  std::stringstream text;
  text << file.rdbuf();
  std::string xml = text.str();
  ASSERT_NE(xml.rfind("</robot>"), std::string::npos);
  xml.replace(xml.rfind("</robot>"), 8, lever);
  auto robot = RobotModel::FromUrdfString(xml, "kr6_lever.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  ASSERT_EQ(robot->frame_count(), kDof + 1);
  SceneDescription scene;
  scene.bodies.push_back(Body("lever", BodyKind::kRobotLink, kDof, Translation(-0.15, 0, 0),
                              Vector3(0.3, 0.04, 0.04)));
  scene.bodies.push_back(
      Body("link_5", BodyKind::kRobotLink, 4, Isometry3::Identity(), Vector3::Constant(0.04)));
  scene.bodies.push_back(Body("workpiece", BodyKind::kWorkpiece, kWorldFrame,
                              Translation(0.0, 0.0, -0.5), Vector3(2.0, 2.0, 0.2)));
  auto world = CollisionWorld::Create(*robot, scene);
  ASSERT_TRUE(world.ok()) << world.status();
  CollisionChecker checker(**world);
  SweepContext sweep{Joints::Zero(), Joints::Zero(), 0, 0.4};
  sweep.q0[2] = -0.5;
  sweep.q1[2] = 0.5;
  std::vector<CheckedState> states;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.004 * k;
    states.push_back({t, LinearState(&sweep, t)});
  }
  MotionCheckResult result;
  std::vector<Contact> contacts;
  contacts.reserve(16);
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result);
  checker.CheckState(states[50].q, 0.01, &contacts);
  EXPECT_TRUE(result.findings.empty());
  const long before = allocations.load();
  checker.CheckMotion(states, &LinearState, &sweep, 0.01, &result);
  checker.CheckState(states[70].q, 0.01, &contacts);
  EXPECT_EQ(allocations.load(), before);
  EXPECT_TRUE(result.findings.empty());
  EXPECT_TRUE(contacts.empty());
}

}  // namespace
}  // namespace cellpath::core
