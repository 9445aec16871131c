#pragma once
// The paper cell's KUKA KR6 R900 (cells/paper/robot/kr6_r900.urdf) for the tests that place
// bodies on its frames.

#include <memory>
#include <string>

#include <gtest/gtest.h>
#include "core/robot/robot_model.h"

namespace cellpath::core::testing {

/// The robot, or null with a test failure naming the load error.
inline std::unique_ptr<RobotModel> LoadPaperRobot() {
  auto robot = RobotModel::FromUrdfFile(std::string(CELLPATH_SOURCE_DIR) +
                                        "/cells/paper/robot/kr6_r900.urdf");
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? std::make_unique<RobotModel>(*std::move(robot)) : nullptr;
}

}  // namespace cellpath::core::testing
