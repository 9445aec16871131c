// Counts heap allocations (replaced global operator new) around the kinematics calls that
// promise to allocate nothing. Eigen's fixed-size types never reach the heap; std containers
// and strings would come through operator new.

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include "core/robot/ik_solver.h"
#include "tests/common/allocation_counter.h"
#include "tests/core/robot/test_robots.h"

using cellpath_allocation::allocations;

namespace cellpath::core {
namespace {

TEST(KinematicsAllocationTest, SolversAndKinematicsAllocateNothing) {
  {
    const long start = allocations.load();
    auto probe = std::make_unique<std::string>(64, 'x');  // the counter is live
    EXPECT_GT(allocations.load(), start);
  }
  // OPW, three-parallel, and the numeric solver on the UR arm.
  for (const auto& [spec, numeric] :
       {std::pair{testing::Kr6Spec(), false}, std::pair{testing::Ur5Spec(), false},
        std::pair{testing::Ur5Spec(), true}}) {
    auto loaded = RobotModel::FromUrdfString(testing::ToUrdf(spec), spec.name);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    const RobotModel robot = *std::move(loaded);
    const std::unique_ptr<IkSolver> ik_owner =
        numeric ? MakeNumericIkSolver(robot) : MakeIkSolver(robot);
    const IkSolver& ik = *ik_owner;
    EXPECT_EQ(ik.family(), numeric                   ? IkFamily::kNumeric
                           : spec.name == "kr6_like" ? IkFamily::kOpw
                                                     : IkFamily::kThreeParallel);
    const Joints q = (Joints() << 0.3, -0.6, 0.4, 0.5, 0.7, -0.2).finished();
    const Joints v = Joints::Constant(0.4);
    auto solutions = std::make_unique<IkSolutions>();
    IkSolution solution;
    Isometry3 X_BT;
    Jacobian J;
    Twist bias;
    std::array<Isometry3, kDof> frames;
    const long before = allocations.load();
    const Isometry3 X = robot.ForwardKinematics(q);
    robot.JointFrames(q, &frames);
    robot.Kinematics(q, v, Isometry3::Identity(), &X_BT, &J, &bias);
    J = robot.TcpJacobian(q, Isometry3::Identity());
    ik.SolveAll(X, solutions.get());
    const bool found = ik.SolveNearest(X, Joints(q + Joints::Constant(1e-3)), &solution);
    const long after = allocations.load();
    EXPECT_EQ(after - before, 0) << spec.name;
    EXPECT_TRUE(found) << spec.name;
    EXPECT_GT(solutions->count, 0) << spec.name;
  }
}

// LinkFrames runs per sample for collision checking: the chain and mimic frames of an arm
// with a lever (mimic of joint 3) and a mimic of the lever, written without allocating.
TEST(KinematicsAllocationTest, LinkFramesOfMimicLeversAllocateNothing) {
  testing::RobotSpec spec = testing::Kr6Spec();
  spec.links.insert(spec.links.end(), {"lever", "lever_2"});
  testing::JointSpec lever;
  lever.name = "lever_joint";
  lever.type = "revolute";
  lever.parent = "link_1";
  lever.child = "lever";
  lever.axis = {0, 1, 0};
  lever.lower = -2;
  lever.upper = 2;
  lever.velocity = 1;
  spec.joints.push_back(lever);
  lever.name = "lever_2_joint";
  lever.parent = "lever";
  lever.child = "lever_2";
  lever.xyz = {0.2, 0, 0};
  spec.joints.push_back(lever);
  std::string xml = testing::ToUrdf(spec);
  for (const auto& [child, mimic] : {std::pair{"lever", "joint_a3"}, {"lever_2", "lever_joint"}}) {
    const std::string anchor = std::string("<child link=\"") + child + "\"/>";
    xml.insert(xml.find(anchor) + anchor.size(),
               std::string("<mimic joint=\"") + mimic + "\" multiplier=\"-1\"/>");
  }
  auto robot = RobotModel::FromUrdfString(xml, "levers.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  ASSERT_EQ(robot->frame_count(), kDof + 2);
  std::array<Isometry3, kDof + 2> frames;
  const Joints q = (Joints() << 0.3, -0.6, 0.4, 0.5, 0.7, -0.2).finished();
  const long before = allocations.load();
  robot->LinkFrames(q, frames);
  const bool within = robot->WithinLimits(q);
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_TRUE(within);
  EXPECT_FALSE(frames[kDof + 1].isApprox(frames[kDof]));
}

}  // namespace
}  // namespace cellpath::core
