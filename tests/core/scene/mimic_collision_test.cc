// Collision of mimic-joint bodies (issue 13): a parallelogram-lever arm of our own, written
// here as URDF text, whose lever on link_1 turns with joint 3 by a <mimic>. Probe boxes are
// placed by an independent FK written from the URDF numbers below (not by RobotModel).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "tests/common/box_mesh.h"
#include "tests/common/checked_pairs.h"

#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"
#include "core/scene/mesh.h"

namespace cellpath::core {
namespace {

// A 6R arm with boxes on links 1..4 and a lever on link_1: joint `lever_joint` at (0.1, 0.15,
// 0) in link_1, about +y, mimics joint_3 with multiplier −1 and offset 0.3 rad, so the lever
// angle is 0.3 − q3. The lever is a 0.3 × 0.04 × 0.04 m box from its pivot back along −x.
constexpr char kLeverArm[] = R"(<?xml version="1.0"?>
<robot name="lever_arm">
  <link name="base_link"/>
  <link name="link_1"><collision><origin xyz="0 0 0.05"/>
    <geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="link_2"><collision><origin xyz="0 0 0.3"/>
    <geometry><box size="0.06 0.06 0.5"/></geometry></collision></link>
  <link name="link_3"><collision><origin xyz="0.25 0 0"/>
    <geometry><box size="0.4 0.06 0.06"/></geometry></collision></link>
  <link name="link_4"><collision><origin xyz="0.2 0 0"/>
    <geometry><box size="0.1 0.05 0.05"/></geometry></collision></link>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="tool0"/>
  <link name="lever"><collision><origin xyz="-0.15 0 0"/>
    <geometry><box size="0.3 0.04 0.04"/></geometry></collision></link>
  <joint name="joint_1" type="revolute"><parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="joint_2" type="revolute"><parent link="link_1"/><child link="link_2"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_3" type="revolute"><parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.6"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_4" type="revolute"><parent link="link_3"/><child link="link_4"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="joint_5" type="revolute"><parent link="link_4"/><child link="link_5"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_6" type="revolute"><parent link="link_5"/><child link="link_6"/>
    <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="tool0_mount" type="fixed"><parent link="link_6"/><child link="tool0"/>
    <origin xyz="0 0 0"/></joint>
  <joint name="lever_joint" type="revolute"><parent link="link_1"/><child link="lever"/>
    <origin xyz="0.1 0.15 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="2"/>
    <mimic joint="joint_3" multiplier="-1" offset="0.3"/></joint>
</robot>
)";

// Independent FK of a point given in the lever frame, from the URDF numbers above: base →
// T(0, 0, 0.4)·Rz(q1) → T(0.1, 0.15, 0)·Ry(0.3 − q3).
Vector3 LeverPoint(const Joints& q, const Vector3& p_lever) {
  const double angle = 0.3 - q[2];
  const Eigen::AngleAxisd Rz(q[0], Vector3::UnitZ());
  const Eigen::AngleAxisd Ry(angle, Vector3::UnitY());
  return Vector3(0, 0, 0.4) + Rz * (Vector3(0.1, 0.15, 0) + Ry * p_lever);
}

Isometry3 At(const Vector3& p) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = p;
  return X;
}

BodyDescription Probe(const std::string& name, const Isometry3& X_WB, const Vector3& size) {
  BodyDescription body;
  body.name = name;
  body.kind = BodyKind::kFixture;
  body.frame = kWorldFrame;
  body.X_FB = X_WB;
  body.mesh = testing::BoxMesh(size);
  return body;
}

class MimicCollisionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto robot = RobotModel::FromUrdfString(kLeverArm, "lever_arm.urdf");
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = std::make_unique<RobotModel>(*std::move(robot));
  }

  // The robot's box links as bodies, on the frames links() gives (as scene_builder does).
  SceneDescription RobotScene() const {
    SceneDescription scene;
    scene.always_colliding_samples = 0;
    for (const LinkAttachment& link : robot_->links()) {
      for (const CollisionGeometry& geometry : link.collisions) {
        BodyDescription body;
        body.name = link.name;
        body.kind = BodyKind::kRobotLink;
        body.frame = link.frame;
        body.X_FB = link.X_FL * geometry.X_LG;
        body.mesh = testing::BoxMesh(geometry.size);
        scene.bodies.push_back(std::move(body));
      }
    }
    return scene;
  }

  std::unique_ptr<CollisionWorld> Create(const SceneDescription& scene) const {
    auto world = CollisionWorld::Create(*robot_, scene);
    EXPECT_TRUE(world.ok()) << world.status();
    return world.ok() ? *std::move(world) : nullptr;
  }

  static bool Touches(const CollisionWorld& world, const std::vector<Contact>& contacts,
                      const std::string& a, const std::string& b) {
    const int ia = world.FindBody(a), ib = world.FindBody(b);
    for (const Contact& c : contacts) {
      if ((c.body_a == ia && c.body_b == ib) || (c.body_a == ib && c.body_b == ia)) return true;
    }
    return false;
  }

  static bool Checked(const CollisionWorld& world, const std::string& a, const std::string& b) {
    return testing::IsCheckedPair(world, a, b);
  }

  std::unique_ptr<RobotModel> robot_;
};

TEST_F(MimicCollisionTest, LeverCollidesWhereAnIndependentFkPutsItAndNowhereElse) {
  // q_a: lever angle 0.8; q_b: lever angle −0.8. Probe "at_a" straddles the lever 0.25 m from
  // its pivot at q_a; probe "at_zero" where a lever frozen at angle 0 would be at q_a.
  Joints q_a = Joints::Zero(), q_b = Joints::Zero();
  q_a[0] = q_b[0] = 0.2;
  q_a[2] = -0.5;
  q_b[2] = 1.1;
  Joints q_frozen = q_a;
  q_frozen[2] = 0.3;  // lever angle 0: where the frozen model keeps it
  const Vector3 p_tip(-0.25, 0, 0);
  SceneDescription scene = RobotScene();
  scene.bodies.push_back(Probe("at_a", At(LeverPoint(q_a, p_tip)), Vector3::Constant(0.06)));
  scene.bodies.push_back(
      Probe("at_zero", At(LeverPoint(q_frozen, p_tip)), Vector3::Constant(0.06)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  EXPECT_EQ(world->bodies()[static_cast<size_t>(world->FindBody("lever"))].frame, kDof);
  CollisionChecker checker(*world);
  std::vector<Contact> contacts;

  checker.CheckState(q_a, 0.0, &contacts);
  EXPECT_TRUE(Touches(*world, contacts, "lever", "at_a"));
  EXPECT_FALSE(Touches(*world, contacts, "lever", "at_zero"));
  // The witness points lie on the lever where the independent FK puts it: within the probe.
  for (const Contact& c : contacts) {
    if (c.body_a != world->FindBody("lever") && c.body_b != world->FindBody("lever")) continue;
    const Vector3& p = c.body_a == world->FindBody("lever") ? c.p_a : c.p_b;
    EXPECT_LT((p - LeverPoint(q_a, p_tip)).cwiseAbs().maxCoeff(), 0.03 + 1e-9);
  }

  checker.CheckState(q_b, 0.0, &contacts);
  EXPECT_FALSE(Touches(*world, contacts, "lever", "at_a"));
  EXPECT_FALSE(Touches(*world, contacts, "lever", "at_zero"));

  // At angle 0 (q3 = 0.3) the lever is at the other probe: the offset is applied.
  checker.CheckState(q_frozen, 0.0, &contacts);
  EXPECT_TRUE(Touches(*world, contacts, "lever", "at_zero"));
  EXPECT_FALSE(Touches(*world, contacts, "lever", "at_a"));

  // The clearance is measured on the moved lever too: 5 mm above the probe's top at q_a.
  SceneDescription near = RobotScene();
  const Vector3 p_top = LeverPoint(q_a, Vector3(-0.2, 0, 0));
  // The lever's surface point 0.2 m from the pivot (its +z face, rotated with the lever).
  const Eigen::AngleAxisd R(q_a[0], Vector3::UnitZ());
  const Vector3 normal = R * (Eigen::AngleAxisd(0.3 - q_a[2], Vector3::UnitY()) * Vector3::UnitZ());
  const Vector3 p_face = p_top + 0.02 * normal;
  Isometry3 X_plate = At(p_face + (0.005 + 0.0005) * normal);
  X_plate.linear() = R * Eigen::AngleAxisd(0.3 - q_a[2], Vector3::UnitY()).toRotationMatrix();
  near.bodies.push_back(Probe("plate", X_plate, Vector3(0.02, 0.02, 0.001)));
  auto near_world = Create(near);
  ASSERT_NE(near_world, nullptr);
  CollisionChecker near_checker(*near_world);
  near_checker.CheckState(q_a, 0.02, &contacts);
  ASSERT_TRUE(Touches(*near_world, contacts, "lever", "plate"));
  for (const Contact& c : contacts) {
    if (c.body_a == near_world->FindBody("plate") || c.body_b == near_world->FindBody("plate")) {
      EXPECT_NEAR(c.distance, 0.005, 1e-4);
    }
  }
}

TEST_F(MimicCollisionTest, LeverSweepingThroughAThinPlateBetweenStatesIsFound) {
  // The lever turns from +0.3 to −0.3 rad (q3 from 0 to 0.6) at q1 = 0 and crosses a 2 mm
  // plate in the base's x-y plane at the pivot's height, 0.18 to 0.28 m from the pivot: at
  // both end states the lever is at least 34 mm from it.
  SceneDescription scene = RobotScene();
  scene.bodies.push_back(
      Probe("plate", At(Vector3(0.1 - 0.23, 0.15, 0.4)), Vector3(0.1, 0.1, 0.002)));
  auto world = Create(scene);
  ASSERT_NE(world, nullptr);
  ASSERT_TRUE(Checked(*world, "lever", "plate"));
  CollisionChecker checker(*world);
  Joints q0 = Joints::Zero(), q1 = Joints::Zero();
  q1[2] = 0.6;
  std::vector<Contact> contacts;
  checker.CheckState(q0, 0.0, &contacts);
  EXPECT_FALSE(Touches(*world, contacts, "lever", "plate"));
  checker.CheckState(q1, 0.0, &contacts);
  EXPECT_FALSE(Touches(*world, contacts, "lever", "plate"));
  // A lever frozen at angle 0 would touch it at both ends.
  Joints q_mid = Joints::Zero();
  q_mid[2] = 0.3;
  checker.CheckState(q_mid, 0.0, &contacts);
  EXPECT_TRUE(Touches(*world, contacts, "lever", "plate"));

  MotionCheckResult result;
  checker.CheckMotion({{0.0, q0}, {0.01, q1}}, nullptr, nullptr, 0.001, &result);
  bool found = false;
  for (const MotionCheckResult::Finding& f : result.findings) {
    const int lever = world->FindBody("lever"), plate = world->FindBody("plate");
    if ((f.contact.body_a == lever && f.contact.body_b == plate) ||
        (f.contact.body_a == plate && f.contact.body_b == lever)) {
      found = true;
      EXPECT_EQ(f.contact.distance, 0.0);
      EXPECT_GT(f.t, 0.0);
      EXPECT_LT(f.t, 0.01);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_GE(result.subdivisions, 1u);
}

// The motion guarantee with a mimic lever, seeded: for random short motions (joint 3 and 1
// moving, so the lever turns on a turning link) past thin plates, whenever dense sampling
// sees the lever touch a plate between two states that do not, CheckMotion finds it.
TEST_F(MimicCollisionTest, MotionCheckNeverMissesWhatDenseSamplingOfTheLeverSees) {
  std::mt19937 engine(1303);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int between = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Joints q0 = Joints::Zero(), q1 = Joints::Zero();
    q0[0] = 0.3 * unit(engine);
    q0[2] = 0.8 * unit(engine);
    q1[0] = q0[0] + 0.1 * unit(engine);
    q1[2] = q0[2] + 0.6 * unit(engine);
    // A 2 mm plate across the lever's path at the middle of the motion, shifted and tilted.
    const Joints qm = 0.5 * (q0 + q1);
    Isometry3 X_plate = At(LeverPoint(qm, Vector3(-0.2 - 0.08 * unit(engine), 0, 0)) +
                           0.01 * Vector3(unit(engine), unit(engine), unit(engine)));
    X_plate.linear() = (Eigen::AngleAxisd(qm[0], Vector3::UnitZ()) *
                        Eigen::AngleAxisd(0.3 - qm[2] + 0.3 * unit(engine), Vector3::UnitY()))
                           .toRotationMatrix();
    SceneDescription scene = RobotScene();
    scene.bodies.push_back(Probe("plate", X_plate, Vector3(0.08, 0.08, 0.002)));
    auto world = Create(scene);
    ASSERT_NE(world, nullptr);
    CollisionChecker checker(*world);
    std::vector<Contact> contacts;
    const auto touches = [&](const Joints& q) {
      checker.CheckState(q, 0.0, &contacts);
      return Touches(*world, contacts, "lever", "plate");
    };
    if (touches(q0) || touches(q1)) continue;
    bool dense = false;
    for (int k = 1; k < 400 && !dense; ++k) dense = touches(q0 + (k / 400.0) * (q1 - q0));
    if (!dense) continue;
    ++between;
    MotionCheckResult result;
    checker.CheckMotion({{0.0, q0}, {1.0, q1}}, nullptr, nullptr, 0.0, &result);
    bool found = false;
    for (const MotionCheckResult::Finding& f : result.findings) {
      const int lever = world->FindBody("lever"), plate = world->FindBody("plate");
      found = found || (f.contact.body_a == lever && f.contact.body_b == plate) ||
              (f.contact.body_a == plate && f.contact.body_b == lever);
    }
    EXPECT_TRUE(found) << "trial " << trial << ": " << q0.transpose() << " -> " << q1.transpose();
  }
  EXPECT_GE(between, 10);  // the property was exercised
}

TEST_F(MimicCollisionTest, LeverIsAdjacentToItsParentAndToTheLinkItsMasterTurns) {
  auto world = Create(RobotScene());
  ASSERT_NE(world, nullptr);
  // lever rides on link_1's frame (0) and follows joint_3 (frame 2, link_3).
  EXPECT_FALSE(Checked(*world, "lever", "link_1"));
  EXPECT_FALSE(Checked(*world, "lever", "link_3"));
  EXPECT_TRUE(Checked(*world, "lever", "link_2"));
  EXPECT_TRUE(Checked(*world, "lever", "link_4"));
  // The chain's rule as before: adjacent frames unchecked, others checked.
  EXPECT_FALSE(Checked(*world, "link_1", "link_2"));
  EXPECT_TRUE(Checked(*world, "link_1", "link_3"));
}

TEST_F(MimicCollisionTest, BodiesOnFramesTheRobotDoesNotHaveAreRefused) {
  SceneDescription scene = RobotScene();
  scene.bodies.push_back(Probe("ghost", Isometry3::Identity(), Vector3::Constant(0.01)));
  scene.bodies.back().kind = BodyKind::kRobotLink;
  scene.bodies.back().frame = kDof + 1;  // the robot has one mimic frame, 6
  auto world = CollisionWorld::Create(*robot_, scene);
  ASSERT_FALSE(world.ok());
  EXPECT_EQ(world.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(world.status().message().find("'ghost' frame must be"), std::string::npos)
      << world.status();
  EXPECT_NE(world.status().message().find("0..6, got 7"), std::string::npos) << world.status();
}

// The shared ABB IRB 2400 (tests skip without it) with a parallelogram lever added as in the
// variants that drive their levers by mimic joints: `lever` on link_1 at joint 2's axis, 0.2 m
// to the side, turning with joint 3. Its link meshes are the shared STLs (absolute paths);
// the base is `base`, the URDF's side branch fixed to base_link.
TEST(MimicIrb2400Test, ALeverOnTheSharedIrb2400CollidesWhereAnIndependentFkPutsIt) {
  const std::string root =
      std::string(CELLPATH_SHARED_DIR) + "/fixtures/robots/abb_irb2400_support";
  const std::string path = root + "/urdf/irb2400.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "fixture absent: " << path;
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  std::string xml = text.str();
  const std::string package = "package://abb_irb2400_support/";
  for (size_t at = xml.find(package); at != std::string::npos; at = xml.find(package, at)) {
    xml.replace(at, package.size(), root + "/");
  }
  const std::string lever = R"(
  <link name="lever"><collision><origin xyz="-0.1 0 0"/>
    <geometry><box size="0.25 0.05 0.05"/></geometry></collision></link>
  <joint name="lever_joint" type="revolute"><parent link="link_1"/><child link="lever"/>
    <origin xyz="0.1 -0.2 0.615"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="2.618"/>
    <mimic joint="joint_3"/></joint>
</robot>)";
  xml.replace(xml.rfind("</robot>"), std::string("</robot>").size(), lever);
  RobotModelOptions options;
  options.base_link = "base";
  auto robot = RobotModel::FromUrdfString(xml, "irb2400_levers.urdf", options);
  ASSERT_TRUE(robot.ok()) << robot.status();
  EXPECT_EQ(robot->flange_link(), "tool0");
  ASSERT_EQ(robot->mimic_joints().size(), 1u);

  // Independent FK from the URDF numbers: base → Rz(q1) → T(0.1, −0.2, 0.615)·Ry(q3).
  const auto lever_point = [](const Joints& q, const Vector3& p) -> Vector3 {
    return Eigen::AngleAxisd(q[0], Vector3::UnitZ()) *
           (Vector3(0.1, -0.2, 0.615) + Eigen::AngleAxisd(q[2], Vector3::UnitY()) * p);
  };
  Joints q_a = Joints::Zero(), q_b = Joints::Zero();
  q_a << 0.4, 0.3, 0.9, 0, 0.5, 0;
  q_b << 0.4, 0.3, -0.6, 0, 0.5, 0;
  SceneDescription scene;
  scene.always_colliding_samples = 0;
  for (const LinkAttachment& link : robot->links()) {
    for (size_t i = 0; i < link.collisions.size(); ++i) {
      const CollisionGeometry& geometry = link.collisions[i];
      BodyDescription body;
      body.name = link.name + "/" + std::to_string(i);
      body.kind = BodyKind::kRobotLink;
      body.frame = link.frame;
      body.X_FB = link.X_FL * geometry.X_LG;
      if (geometry.type == CollisionGeometry::Type::kMesh) {
        absl::StatusOr<TriangleMesh> mesh = LoadMesh(geometry.filename);
        ASSERT_TRUE(mesh.ok()) << mesh.status();
        body.mesh = *std::move(mesh);
      } else {
        body.mesh = testing::BoxMesh(geometry.size);
      }
      scene.bodies.push_back(std::move(body));
    }
  }
  scene.bodies.push_back(
      Probe("probe", At(lever_point(q_a, Vector3(-0.2, 0, 0))), Vector3::Constant(0.07)));
  auto world = CollisionWorld::Create(*robot, scene);
  ASSERT_TRUE(world.ok()) << world.status();
  const int lever_body = (*world)->FindBody("lever/0"), probe = (*world)->FindBody("probe");
  const auto touches = [&](const std::vector<Contact>& contacts) {
    for (const Contact& c : contacts) {
      if ((c.body_a == lever_body && c.body_b == probe) ||
          (c.body_a == probe && c.body_b == lever_body)) {
        return true;
      }
    }
    return false;
  };
  CollisionChecker checker(**world);
  std::vector<Contact> contacts;
  checker.CheckState(q_a, 0.0, &contacts);
  EXPECT_TRUE(touches(contacts));
  checker.CheckState(q_b, 0.0, &contacts);
  EXPECT_FALSE(touches(contacts));
  // Frozen at q3 = 0, the lever would be 0.2·|(cos 0.9 − 1, sin 0.9)| = 0.19 m from there.
  Joints q_frozen = q_a;
  q_frozen[2] = 0;
  EXPECT_GT(
      (lever_point(q_a, Vector3(-0.2, 0, 0)) - lever_point(q_frozen, Vector3(-0.2, 0, 0))).norm(),
      0.1);
}

}  // namespace
}  // namespace cellpath::core
