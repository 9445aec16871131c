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

}  // namespace
}  // namespace cellpath::core
