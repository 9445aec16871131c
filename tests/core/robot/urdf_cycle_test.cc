// A URDF whose joints close a cycle of links (found by fuzz/urdf_fuzzer; the input is in
// fuzz/regressions/urdf_fuzzer/): urdfdom accepts it when another link is the root, and a walk
// from a link on the cycle never ended (memory grew until the process was killed).
#include <string>

#include <gtest/gtest.h>
#include "core/robot/robot_model.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

// The KR6 chain with joint_a4 moved under link_5: link_4 and link_5 are each other's parent.
std::string Kr6WithCycle() {
  testing::RobotSpec spec = testing::Kr6Spec();
  for (testing::JointSpec& joint : spec.joints) {
    if (joint.name == "joint_a4") joint.parent = "link_5";
  }
  return testing::ToUrdf(spec);
}

TEST(UrdfCycleTest, FlangeBelowACycleIsAnErrorNamingTheJoint) {
  RobotModelOptions options;
  options.flange_link = "tool0";  // as a cell names it: the walk goes up from tool0
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(Kr6WithCycle(), "cycle", options);
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(robot.status().message().find("closes a cycle"), std::string::npos) << robot.status();
  EXPECT_NE(robot.status().message().find("joint 'joint_a"), std::string::npos) << robot.status();
}

TEST(UrdfCycleTest, BaseOnACycleIsAnError) {
  RobotModelOptions options;
  options.base_link = "link_5";  // the walk goes down from link_5, round the cycle
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(Kr6WithCycle(), "cycle", options);
  ASSERT_FALSE(robot.ok());
  EXPECT_EQ(robot.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(robot.status().message().find("closes a cycle"), std::string::npos) << robot.status();
}

// With the flange found from the root the cycle is never walked, but the model urdfdom built
// holds its cycle by shared_ptr; the ASan build's leak check fails this test if it is not freed.
TEST(UrdfCycleTest, CycleOffTheChainIsFreed) {
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(Kr6WithCycle(), "cycle");
  EXPECT_FALSE(robot.ok());
}

}  // namespace
}  // namespace cellpath::core
