// The kinematic tree beyond the chain (issue 13): mimic joints that move their links, limits
// of mimic joints, and a base link on a side branch of the URDF.
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/robot/ik_solver.h"
#include "core/robot/robot_model.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

using testing::AngleError;
using testing::JointSpec;
using testing::Origin;
using testing::PositionError;
using testing::RandomJoints;
using testing::RobotSpec;

// <mimic> is not in RobotSpec: inserted after the joint's <child> element.
void AddMimic(std::string* xml, const std::string& child, const std::string& mimic) {
  const std::string anchor = "<child link=\"" + child + "\"/>";
  const size_t at = xml->find(anchor);
  ASSERT_NE(at, std::string::npos) << child;
  xml->insert(at + anchor.size(), mimic);
}

JointSpec Joint(std::string name, std::string type, std::string parent, std::string child,
                Vector3 xyz, Vector3 axis = Vector3::UnitZ(), Vector3 rpy = Vector3::Zero()) {
  JointSpec j;
  j.name = std::move(name);
  j.type = std::move(type);
  j.parent = std::move(parent);
  j.child = std::move(child);
  j.xyz = xyz;
  j.rpy = rpy;
  j.axis = axis;
  j.lower = -2.0;
  j.upper = 2.0;
  j.velocity = 1.0;
  return j;
}

// The KR6-like arm with a parallelogram lever on link_1 that turns with joint 3 (multiplier
// −1, offset 0.2 rad), a rod fixed to it, and a second lever that mimics the first (so a
// mimic of a mimic: 2·(−q3 + 0.2) + 0.1).
struct LeverArm {
  RobotSpec spec;
  std::string xml;
};

LeverArm MakeLeverArm() {
  LeverArm arm;
  arm.spec = testing::Kr6Spec();
  arm.spec.links.insert(arm.spec.links.end(), {"lever", "rod", "lever_2"});
  arm.spec.joints.push_back(Joint("lever_joint", "revolute", "link_1", "lever", {0.025, 0.08, 0.01},
                                  {0, 1, 0}, {0.1, 0, 0.2}));
  arm.spec.joints.push_back(Joint("rod_mount", "fixed", "lever", "rod", {0.3, 0, 0.02}));
  arm.spec.joints.push_back(
      Joint("lever_2_joint", "revolute", "rod", "lever_2", {0.05, 0, 0}, {0, 0.6, 0.8}));
  arm.spec.joints.back().lower = -3.0;
  arm.spec.joints.back().upper = 3.0;
  arm.xml = testing::ToUrdf(arm.spec);
  AddMimic(&arm.xml, "lever", "<mimic joint=\"joint_a3\" multiplier=\"-1\" offset=\"0.2\"/>");
  AddMimic(&arm.xml, "lever_2", "<mimic joint=\"lever_joint\" multiplier=\"2\" offset=\"0.1\"/>");
  return arm;
}

const JointSpec& SpecJoint(const RobotSpec& spec, const std::string& name) {
  for (const JointSpec& j : spec.joints) {
    if (j.name == name) return j;
  }
  ADD_FAILURE() << name;
  return spec.joints.front();
}

// Independent FK of the lever arm's links, written from the URDF numbers (not RobotModel).
struct LeverReference {
  Isometry3 lever, rod, lever_2;
};

LeverReference ReferenceLevers(const RobotSpec& spec, const Joints& q) {
  const Isometry3 X_B1 = testing::ReferenceForwardKinematics(spec, "base_link", "link_1", q);
  const JointSpec& lever = SpecJoint(spec, "lever_joint");
  const JointSpec& rod = SpecJoint(spec, "rod_mount");
  const JointSpec& lever_2 = SpecJoint(spec, "lever_2_joint");
  const double a = -q[2] + 0.2;
  const double b = 2 * a + 0.1;
  LeverReference r;
  r.lever = X_B1 * Origin(lever) * Eigen::AngleAxisd(a, lever.axis.normalized());
  r.rod = r.lever * Origin(rod);
  r.lever_2 = r.rod * Origin(lever_2) * Eigen::AngleAxisd(b, lever_2.axis.normalized());
  return r;
}

const LinkAttachment& FindLink(const RobotModel& robot, const std::string& name) {
  for (const LinkAttachment& link : robot.links()) {
    if (link.name == name) return link;
  }
  ADD_FAILURE() << name;
  return robot.links().front();
}

TEST(KinematicTreeTest, MimicLeversMoveWithTheirMasterAsAnIndependentFkSays) {
  const LeverArm arm = MakeLeverArm();
  auto robot = RobotModel::FromUrdfString(arm.xml, "lever_arm.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  ASSERT_EQ(robot->mimic_joints().size(), 2u);
  const MimicJoint& first = robot->mimic_joints()[0];
  const MimicJoint& second = robot->mimic_joints()[1];
  EXPECT_EQ(first.name, "lever_joint");
  EXPECT_EQ(first.master, 2);
  EXPECT_EQ(first.master_name, "joint_a3");
  EXPECT_EQ(first.parent_frame, 0);
  EXPECT_DOUBLE_EQ(first.multiplier, -1);
  EXPECT_DOUBLE_EQ(first.offset, 0.2);
  // The mimic of a mimic, resolved to joint 3 with multiplier and offset composed.
  EXPECT_EQ(second.name, "lever_2_joint");
  EXPECT_EQ(second.master, 2);
  EXPECT_EQ(second.parent_frame, kDof);
  EXPECT_DOUBLE_EQ(second.multiplier, -2);
  EXPECT_DOUBLE_EQ(second.offset, 0.5);
  EXPECT_EQ(robot->frame_count(), kDof + 2);
  EXPECT_EQ(robot->ParentFrame(kDof + 1), kDof);
  EXPECT_EQ(robot->ParentFrame(0), -1);
  EXPECT_EQ(robot->FrameJointName(kDof + 1), "lever_2_joint");
  EXPECT_EQ(FindLink(*robot, "lever").frame, kDof);
  EXPECT_EQ(FindLink(*robot, "rod").frame, kDof);
  EXPECT_EQ(FindLink(*robot, "lever_2").frame, kDof + 1);

  std::mt19937 engine(1301);
  std::vector<Isometry3> frames(static_cast<size_t>(robot->frame_count()));
  std::array<Isometry3, kDof> chain;
  double lever_travel = 0;
  for (int n = 0; n < 500; ++n) {
    const Joints q = RandomJoints(*robot, &engine);
    robot->LinkFrames(q, frames);
    robot->JointFrames(q, &chain);
    for (int i = 0; i < kDof; ++i) {
      ASSERT_TRUE(frames[i].isApprox(chain[i], 1e-15)) << i;
    }
    const LeverReference expected = ReferenceLevers(arm.spec, q);
    for (const auto& [name, X_expected] :
         {std::pair{"lever", expected.lever}, std::pair{"rod", expected.rod},
          std::pair{"lever_2", expected.lever_2}}) {
      const LinkAttachment& link = FindLink(*robot, name);
      const Isometry3 X_BL = frames[static_cast<size_t>(link.frame)] * link.X_FL;
      ASSERT_LT(PositionError(X_BL, X_expected), 1e-12) << name << " at " << q.transpose();
      ASSERT_LT(AngleError(X_BL, X_expected), 1e-12) << name << " at " << q.transpose();
    }
    lever_travel = std::max(
        lever_travel,
        (expected.rod.translation() - ReferenceLevers(arm.spec, Joints::Zero()).rod.translation())
            .norm());
  }
  EXPECT_GT(lever_travel, 0.1);  // the levers really moved (not frozen)
  // The chain's FK is the chain's: the levers do not change the flange.
  const Joints q = RandomJoints(*robot, &engine);
  EXPECT_LT(PositionError(robot->ForwardKinematics(q),
                          testing::ReferenceForwardKinematics(arm.spec, "base_link", "tool0", q)),
            1e-12);
}

TEST(KinematicTreeTest, MimicFingerOnTheFlangeRidesOnItsOwnFrame) {
  RobotSpec spec = testing::Kr6Spec();
  spec.links.push_back("finger");
  spec.joints.push_back(Joint("finger_joint", "revolute", "link_6", "finger", {0.05, 0, 0}));
  std::string xml = testing::ToUrdf(spec);
  AddMimic(&xml, "finger", "<mimic joint=\"joint_a6\"/>");
  auto robot = RobotModel::FromUrdfString(xml, "mimic.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  EXPECT_EQ(robot->flange_link(), "tool0");
  const LinkAttachment& finger = FindLink(*robot, "finger");
  EXPECT_EQ(finger.frame, kDof);
  EXPECT_TRUE(finger.X_FL.isApprox(Isometry3::Identity(), 1e-15));
  ASSERT_EQ(robot->mimic_joints().size(), 1u);
  EXPECT_EQ(robot->mimic_joints()[0].parent_frame, 5);
  EXPECT_LT((robot->mimic_joints()[0].X_PJ.translation() - Vector3(0.05, 0, 0)).norm(), 1e-15);
}

TEST(KinematicTreeTest, MimicJointLimitsBoundTheMimicAngle) {
  const LeverArm arm = MakeLeverArm();
  auto robot = RobotModel::FromUrdfString(arm.xml, "lever_arm.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  // lever_joint: −q3 + 0.2 ∈ [−2, 2], so q3 ∈ [−1.8, 2.2]; lever_2: −2·q3 + 0.5 ∈ [−3, 3],
  // so q3 ∈ [−1.25, 1.75]. Joint 3 itself allows [−120°, 156°] = [−2.09, 2.72].
  Joints q = Joints::Zero();
  EXPECT_TRUE(robot->WithinLimits(q));
  EXPECT_EQ(robot->MimicOutsideLimits(q), -1);
  q[2] = 1.8;  // lever_2 at −3.1: outside
  EXPECT_FALSE(robot->WithinLimits(q));
  EXPECT_EQ(robot->MimicOutsideLimits(q), 1);
  EXPECT_TRUE(robot->WithinLimits(q, 0.2));  // within the margin
  q[2] = -1.9;                               // lever at 2.1 (and lever_2 at 4.3)
  EXPECT_EQ(robot->MimicOutsideLimits(q), 0);
  q[2] = 1.7;
  EXPECT_TRUE(robot->WithinLimits(q));
}

TEST(KinematicTreeTest, IkReturnsNoSolutionThatPutsAMimicJointOutOfItsLimits) {
  const LeverArm arm = MakeLeverArm();
  auto robot = RobotModel::FromUrdfString(arm.xml, "lever_arm.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  std::mt19937 engine(1313);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int dropped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Joints q;
    for (int i = 0; i < kDof; ++i) {
      const JointLimits& l = robot->joints()[i].limits;
      q[i] = 0.5 * (l.lower + l.upper) + 0.45 * (l.upper - l.lower) * unit(engine);
    }
    IkSolutions solutions;
    ik->SolveAll(robot->ForwardKinematics(q), &solutions);
    bool found = false;
    for (int k = 0; k < solutions.count; ++k) {
      EXPECT_TRUE(robot->WithinLimits(solutions.solutions[k].q, 1e-9)) << trial;
      found = found || (solutions.solutions[k].q - q).norm() < 1e-6;
    }
    // q itself is among the solutions exactly when its mimic joints are within their limits.
    EXPECT_EQ(found, robot->WithinLimits(q)) << trial;
    dropped += robot->WithinLimits(q) ? 0 : 1;
  }
  EXPECT_GT(dropped, 10);  // the test saw mimic limits bind
}

void ExpectRefused(const std::string& xml, absl::StatusCode code,
                   const std::vector<std::string>& fragments,
                   const RobotModelOptions& options = {}) {
  auto robot = RobotModel::FromUrdfString(xml, "tree.urdf", options);
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), code) << robot.status();
  for (const std::string& fragment : fragments) {
    EXPECT_NE(robot.status().message().find(fragment), std::string::npos)
        << robot.status() << "\nmissing: " << fragment;
  }
}

TEST(KinematicTreeTest, MimicJointsThatCannotBeServedAreRefusedNamingThem) {
  // Inside the chain: joint 3 mimicking joint 2 would change the chain's FK.
  {
    std::string xml = testing::ToUrdf(testing::Kr6Spec());
    AddMimic(&xml, "link_3", "<mimic joint=\"joint_a2\"/>");
    ExpectRefused(xml, absl::StatusCode::kUnimplemented,
                  {"joint 'joint_a3'", "mimic of 'joint_a2'", "inside the base-to-flange chain"});
  }
  RobotSpec spec = testing::Kr6Spec();
  spec.links.insert(spec.links.end(), {"a", "b", "free", "slider"});
  spec.joints.push_back(Joint("a_joint", "revolute", "link_1", "a", {0, 0.1, 0}));
  spec.joints.push_back(Joint("b_joint", "revolute", "link_1", "b", {0, -0.1, 0}));
  spec.joints.push_back(Joint("free_joint", "revolute", "link_2", "free", {0, 0.1, 0}));
  spec.joints.push_back(Joint("slider_joint", "prismatic", "link_6", "slider", {0, 0, 0.1}));
  const std::string base = testing::ToUrdf(spec);
  const auto with = [&](const std::string& child, const std::string& mimic) {
    std::string xml = base;
    AddMimic(&xml, child, mimic);
    return xml;
  };
  RobotModelOptions tool0;  // the slider leaf has the most movable joints
  tool0.flange_link = "tool0";
  ExpectRefused(with("a", "<mimic joint=\"nowhere\"/>"), absl::StatusCode::kInvalidArgument,
                {"mimic joint 'a_joint' mimics joint 'nowhere'", "does not have"}, tool0);
  ExpectRefused(
      with("a", "<mimic joint=\"free_joint\"/>"), absl::StatusCode::kInvalidArgument,
      {"mimic joint 'a_joint' mimics joint 'free_joint'", "neither one of the 6 chain joints"},
      tool0);
  {
    std::string xml = with("a", "<mimic joint=\"b_joint\"/>");
    AddMimic(&xml, "b", "<mimic joint=\"a_joint\"/>");
    ExpectRefused(xml, absl::StatusCode::kInvalidArgument, {"'a_joint'", "'b_joint'", "cycle"},
                  tool0);
  }
  ExpectRefused(with("slider", "<mimic joint=\"joint_a6\"/>"), absl::StatusCode::kUnimplemented,
                {"mimic joint 'slider_joint' is prismatic"}, tool0);
  ExpectRefused(with("a", "<mimic joint=\"joint_a1\" multiplier=\"1000\"/>"),
                absl::StatusCode::kInvalidArgument, {"joint 'a_joint' <mimic multiplier>", "1000"},
                tool0);
  ExpectRefused(with("a", "<mimic joint=\"joint_a1\" offset=\"40\"/>"),
                absl::StatusCode::kInvalidArgument, {"joint 'a_joint' <mimic offset>"}, tool0);
  // Without a mimic, each of them loads (their joints taken at 0).
  EXPECT_TRUE(RobotModel::FromUrdfString(base, "tree.urdf", tool0).ok());
}

// FANUC-like: `base` is a child of `base_link` by a fixed joint 450 mm up (and turned), beside
// link_1. FK from `base` is FK from the root, seen from `base`.
RobotSpec SideBaseSpec() {
  RobotSpec spec = testing::Kr6Spec();
  spec.links.insert(spec.links.end(), {"base", "cabinet", "side_arm", "side_tip"});
  spec.joints.push_back(Joint("base_link-base", "fixed", "base_link", "base", {0.01, -0.02, 0.45},
                              Vector3::UnitZ(), {0.0, 0.0, 0.3}));
  spec.joints.push_back(
      Joint("base-cabinet", "fixed", "base", "cabinet", {-0.2, 0, 0.1}, Vector3::UnitZ()));
  spec.joints.push_back(Joint("side_joint", "revolute", "base_link", "side_arm", {0, 0.3, 0}));
  spec.joints.push_back(Joint("side_tip_mount", "fixed", "side_arm", "side_tip", {0, 0, 0.2}));
  return spec;
}

TEST(KinematicTreeTest, BaseOnASideBranchSeesTheRootRobotThroughItsFixedOffset) {
  const RobotSpec spec = SideBaseSpec();
  const std::string xml = testing::ToUrdf(spec);
  auto from_root = RobotModel::FromUrdfString(xml, "side.urdf");
  ASSERT_TRUE(from_root.ok()) << from_root.status();
  RobotModelOptions options;
  options.base_link = "base";
  auto from_base = RobotModel::FromUrdfString(xml, "side.urdf", options);
  ASSERT_TRUE(from_base.ok()) << from_base.status();
  EXPECT_EQ(from_base->base_link(), "base");
  EXPECT_EQ(from_base->flange_link(), "tool0");  // found beside the base
  const Isometry3 X_RootBase = Origin(SpecJoint(spec, "base_link-base"));
  const Isometry3 X_BaseRoot = X_RootBase.inverse();
  std::mt19937 engine(1302);
  std::array<Isometry3, kDof> root_frames, base_frames;
  for (int n = 0; n < 200; ++n) {
    const Joints q = RandomJoints(*from_root, &engine);
    const Isometry3 expected = X_BaseRoot * from_root->ForwardKinematics(q);
    const Isometry3 X = from_base->ForwardKinematics(q);
    ASSERT_LT(PositionError(X, expected), 1e-12);
    ASSERT_LT(AngleError(X, expected), 1e-12);
    from_root->JointFrames(q, &root_frames);
    from_base->JointFrames(q, &base_frames);
    for (int i = 0; i < kDof; ++i) {
      ASSERT_TRUE((X_BaseRoot * root_frames[i]).isApprox(base_frames[i], 1e-12)) << i;
    }
    // Every link where the root model puts it, seen from the base.
    for (const LinkAttachment& link : from_base->links()) {
      const LinkAttachment& same = FindLink(*from_root, link.name);
      EXPECT_EQ(link.frame, same.frame) << link.name;
      const Isometry3 X_root = same.frame < 0 ? same.X_FL : root_frames[same.frame] * same.X_FL;
      const Isometry3 X_base = link.frame < 0 ? link.X_FL : base_frames[link.frame] * link.X_FL;
      ASSERT_TRUE((X_BaseRoot * X_root).isApprox(X_base, 1e-12)) << link.name;
    }
  }
  // The root and the cabinet are static in the base frame.
  EXPECT_EQ(FindLink(*from_base, "base_link").frame, -1);
  EXPECT_TRUE(FindLink(*from_base, "base_link").X_FL.isApprox(X_BaseRoot, 1e-15));
  EXPECT_EQ(FindLink(*from_base, "cabinet").frame, -1);
}

TEST(KinematicTreeTest, BaseBelowAMovableJointIsRefusedNamingTheJointAndTheRule) {
  const std::string xml = testing::ToUrdf(SideBaseSpec());
  RobotModelOptions options;
  options.base_link = "side_tip";
  options.flange_link = "tool0";
  ExpectRefused(
      xml, absl::StatusCode::kInvalidArgument,
      {"base link 'side_tip'", "revolute joint 'side_joint'", "going up through fixed joints only"},
      options);
}

}  // namespace
}  // namespace cellpath::core
