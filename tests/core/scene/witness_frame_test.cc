// Witness points of CollisionChecker are in the world frame, for contacts and for clearances,
// whichever of FCL's staged distance queries measured them. Checked against computations
// that do not use FCL: a point probe's nearest point on a box is the clamp of the point into
// the box, and every witness point lies on the surface of its own body placed in the world
// by forward kinematics, as far from the other witness as the distance says.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <unistd.h>
#include "tests/common/box_mesh.h"
#include "tests/common/paper_robot.h"
#include "tests/common/voxel_block.h"

#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

TriangleMesh Box(const Vector3& size) { return testing::BoxMesh(size); }

Isometry3 Pose(const Vector3& p, double rz, double ry) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = (Eigen::AngleAxisd(rz, Vector3::UnitZ()) * Eigen::AngleAxisd(ry, Vector3::UnitY()))
                   .toRotationMatrix();
  X.translation() = p;
  return X;
}

struct BoxBody {
  BodyDescription body;
  Vector3 half;
};

BoxBody MakeBox(const std::string& name, BodyKind kind, int frame, const Isometry3& X_FB,
                const Vector3& size) {
  BoxBody b;
  b.body.name = name;
  b.body.kind = kind;
  b.body.frame = frame;
  b.body.X_FB = X_FB;
  b.body.mesh = Box(size);
  b.half = 0.5 * size;
  return b;
}

// World pose of a body at q, computed here from the robot's joint frames (not by the world).
Isometry3 WorldPose(const RobotModel& robot, const Isometry3& X_WB, const BodyDescription& body,
                    const Joints& q) {
  if (body.frame == kWorldFrame) return body.X_FB;
  if (body.frame == kBaseFrame) return X_WB * body.X_FB;
  std::array<Isometry3, kDof> X_Bj;
  robot.JointFrames(q, &X_Bj);
  return X_WB * X_Bj[static_cast<size_t>(body.frame)] * body.X_FB;
}

// How far p_W is from the surface of the box (half extents `half`) posed at X_WBox [m].
double DistanceToBoxSurface(const Isometry3& X_WBox, const Vector3& half, const Vector3& p_W) {
  const Vector3 p = X_WBox.inverse() * p_W;
  const Vector3 outside = (p.cwiseAbs() - half).cwiseMax(0.0);
  if (outside.norm() > 0) return outside.norm();
  return (half - p.cwiseAbs()).minCoeff();  // inside: to the nearest face
}

class WitnessFrameTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = testing::LoadPaperRobot();
    ASSERT_NE(robot_, nullptr);
  }
  std::unique_ptr<RobotModel> robot_;
};

// A 2 µm cube on the flange frame is a point probe: its nearest point on a workpiece box is
// the clamp of the probe's position into the box. Random robot states and box placements,
// the probe at clearances from 0.1 to 300 mm (every stage of the staged queries).
TEST_F(WitnessFrameTest, PointProbeClearanceWitnessIsTheClampIntoTheBox) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    SceneDescription scene;
    scene.X_WB = Pose(Vector3(0.3 * unit(rng), 0.3 * unit(rng), 0.1 * unit(rng)), unit(rng), 0);
    scene.always_colliding_samples = 0;
    const Isometry3 X_FProbe = Pose(Vector3(0.05 * unit(rng), 0.05 * unit(rng), 0.1), 0, 0);
    BoxBody probe = MakeBox("probe", BodyKind::kToolHolder, 5, X_FProbe, Vector3::Constant(2e-6));
    Joints q;
    for (int j = 0; j < kDof; ++j) q[j] = 0.8 * unit(rng);
    // The box somewhere near the probe, turned about z and y.
    const Isometry3 X_WProbe = WorldPose(*robot_, scene.X_WB, probe.body, q);
    const Vector3 size(0.05 + 0.2 * std::abs(unit(rng)), 0.05 + 0.2 * std::abs(unit(rng)),
                       0.05 + 0.2 * std::abs(unit(rng)));
    const Vector3 direction = Vector3(unit(rng), unit(rng), unit(rng)).normalized();
    const double gap = 1e-4 * std::pow(3000.0, 0.5 * (unit(rng) + 1));  // 0.1 .. 300 mm
    const Vector3 centre = X_WProbe.translation() + direction * (gap + size.maxCoeff());
    BoxBody box = MakeBox("workpiece", BodyKind::kWorkpiece, kWorldFrame,
                          Pose(centre, 3 * unit(rng), unit(rng)), size);
    scene.bodies = {probe.body, box.body};
    auto world = CollisionWorld::Create(*robot_, scene);
    ASSERT_TRUE(world.ok()) << world.status();
    const Isometry3 X_WBox = box.body.X_FB;
    const Vector3 local = X_WBox.inverse() * X_WProbe.translation();
    const Vector3 clamped = X_WBox * local.cwiseMax(-box.half).cwiseMin(box.half);
    const double expected = (clamped - X_WProbe.translation()).norm();
    if (expected <= 1e-5) continue;  // the probe inside the box: no clearance to check
    ++checked;
    // A state check (one exact query) and a motion check of that one state (staged queries).
    CollisionChecker checker(**world);
    std::vector<Contact> contacts;
    checker.CheckState(q, 1.0, &contacts);
    ASSERT_EQ(contacts.size(), 1u) << "trial " << trial;
    MotionCheckResult motion;
    checker.CheckMotion({{0.0, q}}, nullptr, nullptr, 1.0, &motion);
    ASSERT_EQ(motion.findings.size(), 1u) << "trial " << trial;
    contacts.push_back(motion.findings[0].contact);
    for (const Contact& c : contacts) {
      const int iprobe = (*world)->FindBody("probe");
      const Vector3 p_probe = c.body_a == iprobe ? c.p_a : c.p_b;
      const Vector3 p_box = c.body_a == iprobe ? c.p_b : c.p_a;
      EXPECT_NEAR(c.distance, expected, 2e-6) << "trial " << trial;
      EXPECT_LT((p_box - clamped).norm(), 1e-5)
          << "trial " << trial << ": witness on the box at (" << p_box.transpose() * 1e3
          << ") mm, expected (" << clamped.transpose() * 1e3 << ") mm";
      EXPECT_LT((p_probe - X_WProbe.translation()).norm(), 1e-5)
          << "trial " << trial << ": witness on the probe at (" << p_probe.transpose() * 1e3
          << ") mm, the probe is at (" << X_WProbe.translation().transpose() * 1e3 << ") mm";
    }
  }
  EXPECT_GT(checked, 40);
}

struct Sweep {
  Joints q0, q1;
  double duration;
};

Joints SweepState(const void* context, double t) {
  const Sweep& s = *static_cast<const Sweep*>(context);
  return s.q0 + (t / s.duration) * (s.q1 - s.q0);
}

// The same bodies along motions (CheckMotion, which measures in stages: a coarse query, one
// within a tolerance, an exact one): every finding's witness points lie on their bodies at
// the finding's state and are its distance apart. Before the fix the staged queries reused
// one FCL result, whose points FCL moves into the world once per query.
TEST_F(WitnessFrameTest, MotionFindingsHaveWorldWitnessesAtEveryStage) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  SceneDescription scene;
  scene.X_WB = Pose(Vector3(0.2, -0.1, 0.05), 0.4, 0);
  scene.always_colliding_samples = 0;
  std::vector<BoxBody> boxes = {
      MakeBox("link_2", BodyKind::kRobotLink, 1, Pose(Vector3(0.2, 0, 0.05), 0, 0),
              Vector3(0.35, 0.08, 0.08)),
      MakeBox("tool/holder", BodyKind::kToolHolder, 5, Pose(Vector3(0.06, 0, 0), 0, 1.57),
              Vector3(0.04, 0.04, 0.12)),
      MakeBox("workpiece", BodyKind::kWorkpiece, kWorldFrame, Pose(Vector3(1.0, 0.0, 0.3), 0.3, 0),
              Vector3(0.2, 0.3, 0.15)),
      MakeBox("fixture/post", BodyKind::kFixture, kBaseFrame,
              Pose(Vector3(0.5, 0.5, 0.4), 0.2, 0.1), Vector3(0.1, 0.1, 0.8)),
  };
  for (const BoxBody& b : boxes) scene.bodies.push_back(b.body);
  auto world = CollisionWorld::Create(*robot_, scene);
  ASSERT_TRUE(world.ok()) << world.status();
  CollisionChecker checker(**world);
  MotionCheckResult result;
  int clearances = 0, contacts = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Sweep sweep;
    for (int j = 0; j < kDof; ++j) {
      sweep.q0[j] = 1.2 * unit(rng);
      sweep.q1[j] = sweep.q0[j] + 0.3 * unit(rng);
    }
    sweep.duration = 1.0;
    std::vector<CheckedState> states;
    for (int k = 0; k <= 20; ++k) {
      const double t = sweep.duration * k / 20;
      states.push_back({t, SweepState(&sweep, t)});
    }
    checker.CheckMotion(states, &SweepState, &sweep, 0.1, &result);
    for (const MotionCheckResult::Finding& f : result.findings) {
      const Contact& c = f.contact;
      const Joints q = SweepState(&sweep, f.t);
      const BoxBody& a = boxes[static_cast<size_t>(c.body_a)];
      const BoxBody& b = boxes[static_cast<size_t>(c.body_b)];
      const double on_a =
          DistanceToBoxSurface(WorldPose(*robot_, scene.X_WB, a.body, q), a.half, c.p_a);
      const double on_b =
          DistanceToBoxSurface(WorldPose(*robot_, scene.X_WB, b.body, q), b.half, c.p_b);
      const std::string what = "trial " + std::to_string(trial) + " t " + std::to_string(f.t) +
                               " " + a.body.name + " - " + b.body.name + " at " +
                               std::to_string(c.distance * 1e3) + " mm";
      EXPECT_LT(on_a, 1e-6) << what << ": witness " << (c.p_a.transpose() * 1e3) << " mm";
      EXPECT_LT(on_b, 1e-6) << what << ": witness " << (c.p_b.transpose() * 1e3) << " mm";
      if (c.distance > 0) {
        ++clearances;
        EXPECT_NEAR((c.p_a - c.p_b).norm(), c.distance, 1e-6) << what;
      } else {
        ++contacts;
      }
    }
  }
  EXPECT_GT(clearances, 20);
  std::printf("%d clearance and %d contact findings checked\n", clearances, contacts);
}

// A link box sweeping towards a block of OctoMap voxels (the octree–mesh queries of FCL):
// the link's witness lies on the link, the environment's on the block, the distance apart.
TEST_F(WitnessFrameTest, OctomapFindingsHaveWorldWitnesses) {
  // The 4×4×4 voxel block around (0.6, 0.1, 0.4) in the OctoMap frame.
  octomap::OcTree tree = testing::VoxelBlock();
  const std::string bt = testing::TempPath("witness_frame_test", ".bt");
  ASSERT_TRUE(tree.writeBinary(bt));
  SceneDescription scene;
  scene.always_colliding_samples = 0;
  scene.X_WO = Pose(Vector3(0.05, -0.03, 0.02), 0.1, 0);
  const BoxBody link = MakeBox("link_1", BodyKind::kRobotLink, 0, Pose(Vector3(0.6, 0, 0), 0, 0),
                               Vector3::Constant(0.04));
  scene.bodies.push_back(link.body);
  scene.octomap_path = bt;
  auto world = CollisionWorld::Create(*robot_, scene);
  std::filesystem::remove(bt);
  ASSERT_TRUE(world.ok()) << world.status();
  const int ilink = (*world)->FindBody("link_1");
  const Isometry3 X_WBlock = scene.X_WO * Pose(Vector3(0.6, 0.1, 0.4), 0, 0);
  const Vector3 block_half = Vector3::Constant(0.02);
  CollisionChecker checker(**world);
  Sweep sweep{Joints::Zero(), Joints::Zero(), 1.0};
  sweep.q0[0] = 0.1;
  sweep.q1[0] = -0.3;  // joint 1 turns about -z: the link moves towards +y, into the block
  std::vector<CheckedState> states;
  for (int k = 0; k <= 40; ++k) states.push_back({k / 40.0, SweepState(&sweep, k / 40.0)});
  MotionCheckResult result;
  checker.CheckMotion(states, &SweepState, &sweep, 0.1, &result);
  int clearances = 0;
  for (const MotionCheckResult::Finding& f : result.findings) {
    const Contact& c = f.contact;
    const Vector3 p_link = c.body_a == ilink ? c.p_a : c.p_b;
    const Vector3 p_env = c.body_a == ilink ? c.p_b : c.p_a;
    const Joints q = SweepState(&sweep, f.t);
    const std::string what = "t " + std::to_string(f.t) + " at " +
                             std::to_string(c.distance * 1e3) + " mm: link witness (" +
                             std::to_string(p_link.x()) + ", " + std::to_string(p_link.y()) + ", " +
                             std::to_string(p_link.z()) + ")";
    EXPECT_LT(DistanceToBoxSurface(WorldPose(*robot_, scene.X_WB, link.body, q), link.half, p_link),
              1e-5)
        << what;
    if (c.distance > 0) {
      ++clearances;
      EXPECT_LT(DistanceToBoxSurface(X_WBlock, block_half, p_env), 1e-5) << what;
      EXPECT_NEAR((p_link - p_env).norm(), c.distance, 1e-5) << what;
    }
  }
  EXPECT_GT(clearances, 5);
}

// A link box pressed about 1 mm into a block of OctoMap voxels: FCL's distance query reports
// the penetration without nearest points; the contact's witness is still on both bodies.
TEST_F(WitnessFrameTest, OctomapContactHasAWitnessOnBothBodies) {
  // The 4×4×4 voxel block around (0.6, 0.1, 0.4) in the OctoMap frame.
  octomap::OcTree tree = testing::VoxelBlock();
  const std::string bt = testing::TempPath("witness_contact_test", ".bt");
  ASSERT_TRUE(tree.writeBinary(bt));
  SceneDescription scene;
  scene.always_colliding_samples = 0;
  const BoxBody link = MakeBox("link_1", BodyKind::kRobotLink, 0, Pose(Vector3(0.6, 0, 0), 0, 0),
                               Vector3::Constant(0.04));
  scene.bodies.push_back(link.body);
  scene.octomap_path = bt;
  auto world = CollisionWorld::Create(*robot_, scene);
  std::filesystem::remove(bt);
  ASSERT_TRUE(world.ok()) << world.status();
  const int ilink = (*world)->FindBody("link_1");
  const Isometry3 X_WBlock = Pose(Vector3(0.6, 0.1, 0.4), 0, 0);
  // Joint 1 (about -z) at -0.0987 rad: the cube's leading edge, 0.6·sin θ + 0.02·(cos θ +
  // sin θ) = 0.081 m, is 1 mm into the block (which starts at y 0.08 m).
  Joints q = Joints::Zero();
  q[0] = -0.0987;
  CollisionChecker checker(**world);
  std::vector<Contact> contacts;
  checker.CheckState(q, 0.0, &contacts);
  MotionCheckResult motion;
  checker.CheckMotion({{0.0, q}}, nullptr, nullptr, 0.005, &motion);
  for (const MotionCheckResult::Finding& f : motion.findings) contacts.push_back(f.contact);
  ASSERT_EQ(contacts.size(), 2u);
  for (const Contact& c : contacts) {
    EXPECT_EQ(c.distance, 0.0);
    const Vector3 p_link = c.body_a == ilink ? c.p_a : c.p_b;
    const Vector3 p_env = c.body_a == ilink ? c.p_b : c.p_a;
    const double on_link =
        DistanceToBoxSurface(WorldPose(*robot_, scene.X_WB, link.body, q), link.half, p_link);
    const double on_block = DistanceToBoxSurface(X_WBlock, Vector3::Constant(0.02), p_env);
    EXPECT_LT(on_link, 2e-3) << "link witness (" << p_link.transpose() * 1e3 << ") mm";
    EXPECT_LT(on_block, 2e-3) << "environment witness (" << p_env.transpose() * 1e3 << ") mm";
  }
}

}  // namespace
}  // namespace cellpath::core
