#include "core/robot/robot_model.h"

#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include "core/geometry/pose.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

using testing::AngleError;
using testing::Deg;
using testing::JointSpec;
using testing::kPi;
using testing::PositionError;
using testing::RandomJoints;
using testing::RobotSpec;

RobotModel Load(const RobotSpec& spec) {
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(testing::ToUrdf(spec), spec.name);
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? *std::move(robot) : RobotModel();
}

TEST(RobotModelTest, LoadsKr6ChainNamesAndLimits) {
  const RobotModel robot = Load(testing::Kr6Spec());
  EXPECT_EQ(robot.name(), "kr6_like");
  EXPECT_EQ(robot.base_link(), "base_link");
  EXPECT_EQ(robot.flange_link(), "tool0");
  EXPECT_EQ(robot.joints()[0].name, "joint_a1");
  EXPECT_EQ(robot.joints()[5].child_link, "link_6");
  EXPECT_NEAR(robot.joints()[0].limits.lower, Deg(-170), 1e-15);
  EXPECT_NEAR(robot.joints()[1].limits.upper, Deg(45), 1e-15);
  EXPECT_NEAR(robot.joints()[5].limits.velocity, Deg(615), 1e-12);
  EXPECT_EQ(robot.joints()[0].limits.acceleration, RobotModelOptions().default_acceleration);
  EXPECT_EQ(robot.joints()[0].limits.jerk, RobotModelOptions().default_jerk);
  EXPECT_TRUE(robot.joints()[3].axis.isApprox(-Vector3::UnitX()));
  EXPECT_EQ(robot.links().size(), 8u);
}

TEST(RobotModelTest, SetDynamicLimitsOverridesDefaults) {
  RobotModel robot = Load(testing::Kr6Spec());
  robot.SetDynamicLimits(2, 7.5, 80.0);
  EXPECT_EQ(robot.joints()[2].limits.acceleration, 7.5);
  EXPECT_EQ(robot.joints()[2].limits.jerk, 80.0);
  EXPECT_EQ(robot.joints()[1].limits.acceleration, RobotModelOptions().default_acceleration);
  RobotModelOptions options;
  options.default_acceleration = 3.0;
  options.default_jerk = 30.0;
  auto other = RobotModel::FromUrdfString(testing::ToUrdf(testing::Kr6Spec()), "kr6", options);
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_EQ(other->joints()[4].limits.acceleration, 3.0);
  EXPECT_EQ(other->joints()[4].limits.jerk, 30.0);
}

// FK of the model against a plain product of the URDF's xyz/rpy/axis numbers.
void ExpectFkMatchesReference(const RobotSpec& spec, const std::string& root, uint32_t seed) {
  const RobotModel robot = Load(spec);
  std::mt19937 engine(seed);
  for (int n = 0; n < 2000; ++n) {
    const Joints q = RandomJoints(robot, &engine);
    const Isometry3 expected = testing::ReferenceForwardKinematics(spec, root, "tool0", q);
    const Isometry3 X = robot.ForwardKinematics(q);
    ASSERT_LT(PositionError(X, expected), 1e-12) << q.transpose();
    ASSERT_LT(AngleError(X, expected), 1e-12) << q.transpose();
    std::array<Isometry3, kDof> frames;
    robot.JointFrames(q, &frames);
    for (int i = 0; i < kDof; ++i) {
      const Isometry3 frame_expected =
          testing::ReferenceForwardKinematics(spec, root, robot.joints()[i].child_link, q);
      // Links after a fixed mount differ from the joint frame by that mount: compare through
      // links(), which places every link in its frame.
      for (const LinkAttachment& link : robot.links()) {
        if (link.name != robot.joints()[i].child_link) continue;
        const Isometry3 X_BL = frames[i] * link.X_FL;
        ASSERT_LT(PositionError(X_BL, frame_expected), 1e-12);
        ASSERT_LT(AngleError(X_BL, frame_expected), 1e-12);
      }
    }
  }
}

TEST(RobotModelTest, ForwardKinematicsMatchesUrdfProductKr6) {
  ExpectFkMatchesReference(testing::Kr6Spec(), "base_link", 11);
}

TEST(RobotModelTest, ForwardKinematicsMatchesUrdfProductRotatedBaseAndFlange) {
  ExpectFkMatchesReference(testing::RotatedKr6Spec(), "world", 12);
}

TEST(RobotModelTest, ForwardKinematicsMatchesUrdfProductUr5) {
  ExpectFkMatchesReference(testing::Ur5Spec(), "base_link", 13);
}

TEST(RobotModelTest, FoldsFixedJointsAndPlacesOffChainLinks) {
  const RobotSpec spec = testing::RotatedKr6Spec();
  const RobotModel robot = Load(spec);
  EXPECT_EQ(robot.base_link(), "world");
  EXPECT_EQ(robot.flange_link(), "tool0");
  // X_PJ of joint 1 carries the tilted base mount; of joint 4 the link_3 mount.
  EXPECT_TRUE(robot.joints()[0].X_PJ.isApprox(testing::Origin(spec.joints[0]) *
                                              testing::Origin(spec.joints[1])));
  std::mt19937 engine(14);
  const Joints q = RandomJoints(robot, &engine);
  std::array<Isometry3, kDof> frames;
  robot.JointFrames(q, &frames);
  bool found_box = false, found_mount = false, found_world = false;
  for (const LinkAttachment& link : robot.links()) {
    const Isometry3 X_BL = link.frame < 0 ? link.X_FL : frames[link.frame] * link.X_FL;
    const Isometry3 expected = testing::ReferenceForwardKinematics(spec, "world", link.name, q);
    EXPECT_LT(PositionError(X_BL, expected), 1e-12) << link.name;
    EXPECT_LT(AngleError(X_BL, expected), 1e-12) << link.name;
    if (link.name == "cable_box") {
      found_box = true;
      EXPECT_EQ(link.frame, 0);
    }
    if (link.name == "link_3_mount") {
      found_mount = true;
      EXPECT_EQ(link.frame, 2);
    }
    if (link.name == "world") {
      found_world = true;
      EXPECT_EQ(link.frame, -1);
    }
  }
  EXPECT_TRUE(found_box && found_mount && found_world);
  EXPECT_EQ(robot.links().size(), spec.links.size());
}

TEST(RobotModelTest, JacobianMatchesCentralDifferences) {
  for (const RobotSpec& spec :
       {testing::Kr6Spec(), testing::RotatedKr6Spec(), testing::Ur5Spec()}) {
    const RobotModel robot = Load(spec);
    std::mt19937 engine(21);
    const Isometry3 X_FT = TransformFromXyzRpy({0.02, -0.03, 0.18}, {0.3, -0.2, 0.5});
    for (int n = 0; n < 200; ++n) {
      const Joints q = RandomJoints(robot, &engine);
      const Jacobian J = robot.TcpJacobian(q, X_FT);
      Isometry3 X_BT;
      Jacobian J_kin;
      Twist bias;
      robot.Kinematics(q, Joints::Zero(), X_FT, &X_BT, &J_kin, &bias);
      EXPECT_LT((J - J_kin).norm(), 1e-14);
      EXPECT_LT(bias.norm(), 1e-14);  // q̇ = 0
      EXPECT_LT(PositionError(X_BT, robot.ForwardKinematics(q) * X_FT), 1e-14);
      const double h = 1e-6;
      for (int i = 0; i < kDof; ++i) {
        Joints plus = q, minus = q;
        plus[i] += h;
        minus[i] -= h;
        const Isometry3 Xp = robot.ForwardKinematics(plus) * X_FT;
        const Isometry3 Xm = robot.ForwardKinematics(minus) * X_FT;
        const Vector3 v = (Xp.translation() - Xm.translation()) / (2 * h);
        // ω from the rotation difference: log(Rp·Rmᵀ) / 2h.
        const Eigen::AngleAxisd d(Xp.linear() * Xm.linear().transpose());
        const Vector3 w = d.axis() * d.angle() / (2 * h);
        ASSERT_LT((v - J.col(i).head<3>()).norm(), 1e-6) << spec.name << " joint " << i;
        ASSERT_LT((w - J.col(i).tail<3>()).norm(), 1e-6) << spec.name << " joint " << i;
      }
    }
  }
}

TEST(RobotModelTest, BiasMatchesDerivativeOfJacobianAlongVelocity) {
  for (const RobotSpec& spec :
       {testing::Kr6Spec(), testing::RotatedKr6Spec(), testing::Ur5Spec()}) {
    const RobotModel robot = Load(spec);
    std::mt19937 engine(22);
    std::uniform_real_distribution<double> speed(-2.0, 2.0);
    const Isometry3 X_FT = TransformFromXyzRpy({0.05, 0.01, 0.2}, {-0.4, 0.3, 0.1});
    for (int n = 0; n < 200; ++n) {
      const Joints q = RandomJoints(robot, &engine);
      Joints v;
      for (int i = 0; i < kDof; ++i) v[i] = speed(engine);
      Isometry3 X_BT;
      Jacobian J;
      Twist bias;
      robot.Kinematics(q, v, X_FT, &X_BT, &J, &bias);
      // J̇·q̇ = d/dt J(q + t·q̇)·q̇ at t = 0.
      const double h = 1e-6;
      const Jacobian Jp = robot.TcpJacobian(q + h * v, X_FT);
      const Jacobian Jm = robot.TcpJacobian(q - h * v, X_FT);
      const Twist expected = (Jp - Jm) * v / (2 * h);
      ASSERT_LT((bias - expected).norm(), 1e-5) << spec.name << " " << q.transpose();
      // And the TCP acceleration J·q̈ + J̇·q̇ against second differences of FK (q̈ = 0).
      const double t = 1e-4;
      const Vector3 p0 = X_BT.translation();
      const Vector3 pp = (robot.ForwardKinematics(q + t * v) * X_FT).translation();
      const Vector3 pm = (robot.ForwardKinematics(q - t * v) * X_FT).translation();
      const Vector3 a = (pp - 2 * p0 + pm) / (t * t);
      ASSERT_LT((a - bias.head<3>()).norm(), 1e-4) << spec.name;
    }
  }
}

TEST(RobotModelTest, WithinLimitsHonoursMargin) {
  const RobotModel robot = Load(testing::Kr6Spec());
  Joints q = Joints::Zero();
  EXPECT_TRUE(robot.WithinLimits(q));
  q[4] = Deg(120) + 1e-3;
  EXPECT_FALSE(robot.WithinLimits(q));
  EXPECT_TRUE(robot.WithinLimits(q, 2e-3));
  q[4] = std::nan("");
  EXPECT_FALSE(robot.WithinLimits(q, 1.0));
}

TEST(RobotModelTest, ContinuousJointGetsFourPiRange) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[5].type = "continuous";
  const RobotModel robot = Load(spec);
  EXPECT_EQ(robot.joints()[5].limits.lower, -4 * kPi);
  EXPECT_EQ(robot.joints()[5].limits.upper, 4 * kPi);
  EXPECT_NEAR(robot.joints()[5].limits.velocity, Deg(615), 1e-12);
}

TEST(RobotModelTest, LoadsAbbIrb2400Fixture) {
  const std::string path = testing::IrbPath();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "fixture absent: " << path;
  auto robot = RobotModel::FromUrdfFile(path);
  ASSERT_TRUE(robot.ok()) << robot.status();
  EXPECT_EQ(robot->name(), "abb_irb2400");
  EXPECT_EQ(robot->base_link(), "base_link");
  EXPECT_EQ(robot->flange_link(), "tool0");
  EXPECT_EQ(robot->joints()[5].name, "joint_6");
  EXPECT_NEAR(robot->joints()[5].limits.upper, 6.9813, 1e-12);
  // Home pose: tool0 at (0.94, 0, 1.455), pitched 90° about y against link_6.
  const Isometry3 X = robot->ForwardKinematics(Joints::Zero());
  EXPECT_LT(
      (X.translation() - Vector3(0.1 + 0.258 + 0.497 + 0.085, 0, 0.615 + 0.705 + 0.135)).norm(),
      1e-12);
  EXPECT_LT(RotationAngle(X.linear(), AxisAngle(Vector3::UnitY(), 1.57079632679)), 1e-12);
  bool has_base = false;
  for (const LinkAttachment& link : robot->links()) has_base |= link.name == "base";
  EXPECT_TRUE(has_base);
}

// Errors: code and message fragment.
void ExpectError(const std::string& xml, absl::StatusCode code, const std::string& fragment,
                 const RobotModelOptions& options = {}) {
  auto robot = RobotModel::FromUrdfString(xml, "test.urdf", options);
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), code) << robot.status();
  EXPECT_NE(robot.status().message().find(fragment), std::string::npos) << robot.status();
  EXPECT_NE(robot.status().message().find("test.urdf"), std::string::npos) << robot.status();
}

TEST(RobotModelTest, RejectsMalformedXml) {
  ExpectError("<robot name='x'><link name='a'></robot>", absl::StatusCode::kInvalidArgument,
              "could not be parsed");
  ExpectError("not xml at all", absl::StatusCode::kInvalidArgument, "could not be parsed");
}

TEST(RobotModelTest, RejectsFiveJointChainWithCount) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints.erase(spec.joints.begin() + 5);  // drop joint_a6; tool0 now hangs off link_6?
  spec.joints.back().parent = "link_5";
  spec.links.erase(spec.links.begin() + 6);
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kUnimplemented, "has 5 revolute joints");
}

TEST(RobotModelTest, RejectsPrismaticJointNamingIt) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[2].type = "prismatic";
  spec.joints[2].lower = 0;
  spec.joints[2].upper = 0.5;
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kUnimplemented,
              "joint 'joint_a3' between 'base_link' and 'tool0' is prismatic");
}

TEST(RobotModelTest, RejectsMissingVelocityNamingJoint) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[3].velocity.reset();  // <limit> without velocity: urdfdom refuses it
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument, "joint_a4");
  spec.joints[3].velocity = 0.0;
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a4' needs a velocity limit > 0 rad/s");
  spec = testing::Kr6Spec();
  spec.joints[5].type = "continuous";  // continuous without <limit>: no velocity
  spec.joints[5].velocity.reset();
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a6' needs a velocity limit");
}

// The URDF of Kr6Spec() with `<link name="name"/>` replaced by a link holding `body`.
std::string Kr6WithLinkBody(const std::string& name, const std::string& body) {
  std::string xml = testing::ToUrdf(testing::Kr6Spec());
  const std::string empty = "<link name=\"" + name + "\"/>";
  const std::size_t at = xml.find(empty);
  EXPECT_NE(at, std::string::npos) << name;
  if (at == std::string::npos) return xml;
  xml.replace(at, empty.size(), "<link name=\"" + name + "\">" + body + "</link>");
  return xml;
}

const LinkAttachment* FindLink(const RobotModel& robot, const std::string& name) {
  for (const LinkAttachment& link : robot.links()) {
    if (link.name == name) return &link;
  }
  return nullptr;
}

TEST(RobotModelTest, KeepsEveryCollisionElementAsData) {
  const std::string body = R"(
    <visual><geometry><box size="9 9 9"/></geometry></visual>
    <collision>
      <origin xyz="0.1 0.2 0.3" rpy="0 0 1.5707963267948966"/>
      <geometry><mesh filename="package://pkg/meshes/link_3.stl" scale="0.001 0.002 0.003"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0.5 0 0"/>
      <geometry><box size="0.1 0.2 0.3"/></geometry>
    </collision>
    <collision>
      <geometry><cylinder radius="0.04" length="0.25"/></geometry>
    </collision>
    <collision>
      <origin xyz="1 2 3"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>)";
  auto robot = RobotModel::FromUrdfString(Kr6WithLinkBody("link_3", body), "collision.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  const LinkAttachment* link = FindLink(*robot, "link_3");
  ASSERT_NE(link, nullptr);
  ASSERT_EQ(link->collisions.size(), 4u);  // the visual box is not kept
  using Type = CollisionGeometry::Type;

  const CollisionGeometry& mesh = link->collisions[0];
  EXPECT_EQ(mesh.type, Type::kMesh);
  EXPECT_EQ(mesh.filename, "package://pkg/meshes/link_3.stl");
  EXPECT_TRUE(mesh.scale.isApprox(Vector3(0.001, 0.002, 0.003), 1e-15));
  const Isometry3 X_mesh =
      TransformFromXyzRpy(Vector3(0.1, 0.2, 0.3), Vector3(0, 0, 1.5707963267948966));
  EXPECT_LT(PositionError(mesh.X_LG, X_mesh), 1e-15);
  EXPECT_LT(AngleError(mesh.X_LG, X_mesh), 1e-12);

  const CollisionGeometry& box = link->collisions[1];
  EXPECT_EQ(box.type, Type::kBox);
  EXPECT_TRUE(box.filename.empty());
  EXPECT_TRUE(box.size.isApprox(Vector3(0.1, 0.2, 0.3), 1e-15));
  const Isometry3 X_box = TransformFromXyzRpy(Vector3(0, 0, -0.05), Vector3(0.5, 0, 0));
  EXPECT_LT(PositionError(box.X_LG, X_box), 1e-15);
  EXPECT_LT(AngleError(box.X_LG, X_box), 1e-12);

  const CollisionGeometry& cylinder = link->collisions[2];
  EXPECT_EQ(cylinder.type, Type::kCylinder);
  EXPECT_EQ(cylinder.radius, 0.04);
  EXPECT_EQ(cylinder.length, 0.25);
  EXPECT_TRUE(cylinder.X_LG.isApprox(Isometry3::Identity(), 1e-15));

  const CollisionGeometry& sphere = link->collisions[3];
  EXPECT_EQ(sphere.type, Type::kSphere);
  EXPECT_EQ(sphere.radius, 0.07);
  EXPECT_LT(PositionError(sphere.X_LG, TransformFromXyzRpy(Vector3(1, 2, 3), Vector3::Zero())),
            1e-15);

  // A mesh without scale gets 1 1 1; links without <collision> have none.
  auto plain = RobotModel::FromUrdfString(
      Kr6WithLinkBody("link_1",
                      "<collision><geometry><mesh filename=\"m.stl\"/></geometry></collision>"),
      "plain.urdf");
  ASSERT_TRUE(plain.ok()) << plain.status();
  const LinkAttachment* link_1 = FindLink(*plain, "link_1");
  const LinkAttachment* link_2 = FindLink(*plain, "link_2");
  ASSERT_TRUE(link_1 != nullptr && link_2 != nullptr);
  ASSERT_EQ(link_1->collisions.size(), 1u);
  EXPECT_EQ(link_1->collisions[0].scale, Vector3::Ones());
  EXPECT_TRUE(link_2->collisions.empty());
}

TEST(RobotModelTest, RejectsDegenerateCollisionGeometryNamingTheLink) {
  ExpectError(Kr6WithLinkBody("link_2", R"(<collision><geometry><box size="0.1 0 0.1"/>
                                          </geometry></collision>)"),
              absl::StatusCode::kInvalidArgument, "link 'link_2' <collision> #1 has a box size");
  ExpectError(Kr6WithLinkBody("link_4", R"(<collision><geometry><sphere radius="0.1"/></geometry>
                                          </collision><collision><geometry>
                                          <cylinder radius="-1" length="0.2"/></geometry>
                                          </collision>)"),
              absl::StatusCode::kInvalidArgument, "link 'link_4' <collision> #2 has a cylinder");
  ExpectError(Kr6WithLinkBody("link_5", R"(<collision><geometry>
                                          <mesh filename="m.stl" scale="1 0 1"/></geometry>
                                          </collision>)"),
              absl::StatusCode::kInvalidArgument, "link 'link_5' <collision> #1 has a mesh scale");
}

TEST(RobotModelTest, Irb2400FixtureKeepsCollisionMeshes) {
  const std::string path = testing::IrbPath();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "fixture absent: " << path;
  auto robot = RobotModel::FromUrdfFile(path);
  ASSERT_TRUE(robot.ok()) << robot.status();
  const std::string prefix = "package://abb_irb2400_support/meshes/irb2400/collision/";
  const std::pair<const char*, const char*> expected[] = {
      {"base_link", "base_link.stl"}, {"link_1", "link_1.stl"}, {"link_2", "link_2_whole.stl"},
      {"link_3", "link_3.stl"},       {"link_4", "link_4.stl"}, {"link_5", "link_5.stl"},
      {"link_6", "link_6.stl"},
  };
  for (const auto& [name, file] : expected) {
    SCOPED_TRACE(name);
    const LinkAttachment* link = FindLink(*robot, name);
    ASSERT_NE(link, nullptr);
    ASSERT_EQ(link->collisions.size(), 1u);
    const CollisionGeometry& geometry = link->collisions[0];
    EXPECT_EQ(geometry.type, CollisionGeometry::Type::kMesh);
    EXPECT_EQ(geometry.filename, prefix + file);
    EXPECT_EQ(geometry.scale, Vector3::Ones());
    EXPECT_TRUE(geometry.X_LG.isApprox(Isometry3::Identity(), 1e-15));
  }
  int with_collision = 0;
  for (const LinkAttachment& link : robot->links()) with_collision += !link.collisions.empty();
  EXPECT_EQ(with_collision, 7);  // tool0 and base have none
}

TEST(RobotModelTest, RejectsZeroAxisAndInvertedLimits) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[1].axis = Vector3::Zero();
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a2' has a zero rotation axis");
  spec = testing::Kr6Spec();
  std::swap(spec.joints[1].lower, spec.joints[1].upper);
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a2' has lower limit");
}

TEST(RobotModelTest, ReportsAmbiguousFlangeAndUnknownLinks) {
  RobotSpec spec = testing::Kr6Spec();
  spec.links.back() = "tip_a";
  spec.joints.back().child = "tip_a";
  JointSpec other = spec.joints.back();
  other.name = "link_6-tip_b";
  other.child = "tip_b";
  spec.links.push_back("tip_b");
  spec.joints.push_back(other);
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "candidates are tip_a, tip_b");
  RobotModelOptions options;
  options.flange_link = "tip_b";
  auto robot = RobotModel::FromUrdfString(testing::ToUrdf(spec), "test.urdf", options);
  ASSERT_TRUE(robot.ok()) << robot.status();
  EXPECT_EQ(robot->flange_link(), "tip_b");
  options.flange_link = "nowhere";
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kNotFound, "no link named 'nowhere'",
              options);
  options = {};
  options.base_link = "link_7";
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kNotFound, "no link named 'link_7'",
              options);
  options = {};
  options.default_jerk = -1;
  auto bad = RobotModel::FromUrdfString(testing::ToUrdf(testing::Kr6Spec()), "x", options);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(RobotModelTest, MissingFileIsNotFound) {
  auto robot = RobotModel::FromUrdfFile("/nonexistent/robot.urdf");
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(robot.status().message().find("/nonexistent/robot.urdf"), std::string::npos);
}

// Mimic joints: tests/core/robot/kinematic_tree_test.cc.

// ---- issue 10: what the URDF hides -----------------------------------------------------

// An unknown (`<bogus/>`, `<capsule>`) or empty geometry loaded with no collision body for
// its link: urdfdom drops such an element silently. It is an error naming the link.
TEST(RobotModelTest, UnknownOrEmptyCollisionGeometryIsAnErrorNamingTheLink) {
  ExpectError(Kr6WithLinkBody("link_3", "<collision><geometry><bogus/></geometry></collision>"),
              absl::StatusCode::kInvalidArgument,
              "link 'link_3' <collision> #1 has an unknown geometry <bogus>");
  // Harder: a shape other URDF dialects know, as the second element of a link with a good one.
  ExpectError(Kr6WithLinkBody("link_2", R"(<collision><geometry><box size="0.1 0.1 0.1"/>
                                          </geometry></collision><collision><geometry>
                                          <capsule radius="0.05" length="0.3"/></geometry>
                                          </collision>)"),
              absl::StatusCode::kInvalidArgument,
              "link 'link_2' <collision> #2 has an unknown geometry <capsule>");
  ExpectError(Kr6WithLinkBody("link_4", "<collision><geometry/></collision>"),
              absl::StatusCode::kInvalidArgument, "link 'link_4' <collision> #1 has an empty");
  ExpectError(Kr6WithLinkBody("link_4", "<collision><geometry>  </geometry></collision>"),
              absl::StatusCode::kInvalidArgument, "link 'link_4' <collision> #1 has an empty");
  ExpectError(Kr6WithLinkBody("link_5", R"(<collision><origin xyz="0 0 0"/></collision>)"),
              absl::StatusCode::kInvalidArgument, "link 'link_5' <collision> #1 has no <geometry>");
  // Comments, CDATA and quoted '>' do not confuse the scan.
  auto good = RobotModel::FromUrdfString(
      Kr6WithLinkBody("link_1", R"(<!-- <collision><geometry><bogus/></geometry></collision> -->
                                 <collision name="a>b/c"><geometry><![CDATA[<x>]]>
                                 <sphere radius="0.1"/></geometry></collision>)"),
      "good.urdf");
  ASSERT_TRUE(good.ok()) << good.status();
  const LinkAttachment* link_1 = FindLink(*good, "link_1");
  ASSERT_NE(link_1, nullptr);
  EXPECT_EQ(link_1->collisions.size(), 1u);
}

// NaN box sizes, cylinder radii and mesh scales loaded and passed; infinite, zero and huge
// ones too. Each is an error naming the link.
TEST(RobotModelTest, NonFiniteOrHugeCollisionSizesAreErrorsNamingTheLink) {
  const std::pair<const char*, const char*> cases[] = {
      {R"(<box size="nan 0.1 0.1"/>)", "link_2"},
      {R"(<box size="0.1 inf 0.1"/>)", "link_2"},
      {R"(<box size="0.1 0.1 1e308"/>)", "link_2"},
      {R"(<box size="0.1 0.1 1e-300"/>)", "link_2"},
      {R"(<cylinder radius="nan" length="0.2"/>)", "link_3"},
      {R"(<cylinder radius="0.1" length="1e308"/>)", "link_3"},
      {R"(<cylinder radius="0" length="0.2"/>)", "link_3"},
      {R"(<sphere radius="-inf"/>)", "link_4"},
      {R"(<sphere radius="1e30"/>)", "link_4"},
      {R"(<mesh filename="m.stl" scale="nan 1 1"/>)", "link_5"},
      {R"(<mesh filename="m.stl" scale="1 1 1e308"/>)", "link_5"},
      {R"(<mesh filename="m.stl" scale="1 -1e-9 1"/>)", "link_5"},
  };
  for (const auto& [shape, link] : cases) {
    SCOPED_TRACE(shape);
    ExpectError(Kr6WithLinkBody(
                    link, std::string("<collision><geometry>") + shape + "</geometry></collision>"),
                absl::StatusCode::kInvalidArgument, std::string("link '") + link + "' ");
  }
  // A mirrored mesh (negative scale) within the range loads.
  auto mirrored = RobotModel::FromUrdfString(
      Kr6WithLinkBody("link_5", R"(<collision><geometry><mesh filename="m.stl" scale="-1 1 1e-3"/>
                                 </geometry></collision>)"),
      "mirrored.urdf");
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
}

// Origins, limits and velocities out of their ranges are errors naming the joint.
TEST(RobotModelTest, OutOfRangeJointNumbersAreErrorsNamingTheJoint) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[2].xyz = Vector3(0, 1e300, 0);
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a3' <origin xyz> y must be within ±100 m, got 1e+300");
  spec = testing::Kr6Spec();
  spec.joints[3].lower = -1e300;
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a4' <limit lower> must be within");
  spec = testing::Kr6Spec();
  spec.joints[4].velocity = 1e300;
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "joint 'joint_a5' <limit velocity> must be within");
  ExpectError(Kr6WithLinkBody("link_1", R"(<collision><origin xyz="0 0 -1e200"/><geometry>
                                          <sphere radius="0.1"/></geometry></collision>)"),
              absl::StatusCode::kInvalidArgument, "link 'link_1' <collision> #1 <origin xyz> z");
}

// A joint cycle made every walk down the tree run forever (memory grew 70-260 MB/s). It is an
// error naming a joint of the cycle, found before anything walks the tree.
TEST(RobotModelTest, AJointCycleIsAnErrorNamingAJointOfTheCycle) {
  RobotSpec spec = testing::Kr6Spec();
  JointSpec back = spec.joints[1];
  back.name = "back_to_2";
  back.parent = "link_5";
  back.child = "link_2";
  spec.joints.push_back(back);
  auto robot = RobotModel::FromUrdfString(testing::ToUrdf(spec), "cycle.urdf");
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(robot.status().message());
  EXPECT_NE(message.find("closes a cycle"), std::string::npos) << message;
  // A joint on the cycle link_2 → link_3 → link_4 → link_5 → link_2, not joint_a2.
  bool named = false;
  for (const char* joint : {"back_to_2", "joint_a3", "joint_a4", "joint_a5"}) {
    named = named || message.find(std::string("joint '") + joint + "'") != std::string::npos;
  }
  EXPECT_TRUE(named) << message;

  // Harder: a cycle off the chain, hanging from link_3, whose joints sort before the one
  // that attaches it (urdfdom keeps the last parent it sees).
  spec = testing::Kr6Spec();
  spec.links.push_back("loop_a");
  spec.links.push_back("loop_b");
  JointSpec attach;
  attach.name = "z_attach";
  attach.type = "fixed";
  attach.parent = "link_3";
  attach.child = "loop_a";
  JointSpec ab = attach, ba = attach;
  ab.name = "a_ab";
  ab.parent = "loop_a";
  ab.child = "loop_b";
  ba.name = "a_ba";
  ba.parent = "loop_b";
  ba.child = "loop_a";
  spec.joints.push_back(attach);
  spec.joints.push_back(ab);
  spec.joints.push_back(ba);
  robot = RobotModel::FromUrdfString(testing::ToUrdf(spec), "loop.urdf");
  ASSERT_FALSE(robot.ok());
  const std::string loop(robot.status().message());
  EXPECT_NE(loop.find("closes a cycle"), std::string::npos) << loop;
  EXPECT_TRUE(loop.find("joint 'a_ab'") != std::string::npos ||
              loop.find("joint 'a_ba'") != std::string::npos)
      << loop;

  // Not a cycle but not a tree either: a link that is the child of two joints.
  spec = testing::Kr6Spec();
  spec.links.push_back("shared");
  JointSpec first = attach, second = attach;
  first.name = "to_shared_1";
  first.parent = "link_1";
  first.child = "shared";
  second.name = "to_shared_2";
  second.parent = "link_4";
  second.child = "shared";
  spec.joints.push_back(first);
  spec.joints.push_back(second);
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kInvalidArgument,
              "link 'shared' is the child of two joints, 'to_shared_1' and 'to_shared_2'");
}

// TinyXML recurses once per nesting level: a URDF nested 100,000 deep overflowed the stack.
// The depth is checked before urdfdom parses; a modest depth of unknown elements still loads.
TEST(RobotModelTest, DeepNestingIsRefusedBeforeParsing) {
  const auto nested = [](int depth) {
    std::string body;
    for (int i = 0; i < depth; ++i) body += "<x>";
    for (int i = 0; i < depth; ++i) body += "</x>";
    return body;
  };
  ExpectError(Kr6WithLinkBody("link_1", nested(100000)), absl::StatusCode::kInvalidArgument,
              "elements deep, more than the 64");
  // Nesting counts from the root: robot, link, then the x's.
  ExpectError(Kr6WithLinkBody("link_1", nested(kMaxUrdfDepth - 1)),
              absl::StatusCode::kInvalidArgument, "is nested 65 elements deep");
  auto fine =
      RobotModel::FromUrdfString(Kr6WithLinkBody("link_1", nested(kMaxUrdfDepth - 2)), "deep.urdf");
  EXPECT_TRUE(fine.ok()) << fine.status();
}

TEST(RobotModelTest, HugeUrdfsAreResourceExhausted) {
  std::string xml = testing::ToUrdf(testing::Kr6Spec());
  xml.insert(xml.find("<robot"), "<!--" + std::string(kMaxUrdfBytes, ' ') + "-->\n");
  ExpectError(xml, absl::StatusCode::kResourceExhausted, "more than the limit");
  RobotSpec spec = testing::Kr6Spec();
  for (std::size_t i = 0; i <= kMaxUrdfLinks; ++i)
    spec.links.push_back("extra_" + std::to_string(i));
  ExpectError(testing::ToUrdf(spec), absl::StatusCode::kResourceExhausted, "1009 links");
}

}  // namespace
}  // namespace cellpath::core
