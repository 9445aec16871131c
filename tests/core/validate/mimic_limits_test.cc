// Position limits of mimic joints (issue 13): a lever that mimics joint 3 has its own
// <limit lower upper> on m·q3 + o, and a trajectory that drives it beyond gives the
// position-limit event naming the lever's joint.

#include <memory>
#include <string>

#include <gtest/gtest.h>
#include "core/robot/ik_solver.h"
#include "core/robot/robot_model.h"
#include "core/validate/validation.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

// The KR6-like arm with a lever on link_1 whose angle is 2·q3 − 0.1, limited to
// [−0.6, `upper`] rad.
RobotModel LeverRobot(double upper) {
  testing::RobotSpec spec = testing::Kr6Spec();
  spec.links.push_back("lever");
  testing::JointSpec lever;
  lever.name = "lever_joint";
  lever.type = "revolute";
  lever.parent = "link_1";
  lever.child = "lever";
  lever.xyz = {0.025, 0.1, 0};
  lever.axis = {0, 1, 0};
  lever.lower = -0.6;
  lever.upper = upper;
  lever.velocity = 1;
  spec.joints.push_back(lever);
  std::string xml = testing::ToUrdf(spec);
  const std::string anchor = "<child link=\"lever\"/>";
  xml.insert(xml.find(anchor) + anchor.size(),
             "<mimic joint=\"joint_a3\" multiplier=\"2\" offset=\"-0.1\"/>");
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(xml, "lever.urdf");
  EXPECT_TRUE(robot.ok()) << robot.status();
  return robot.ok() ? *std::move(robot) : RobotModel();
}

// 101 samples 10 ms apart: joint 3 from 0 to 0.5 rad, the lever from −0.1 to 0.9 rad, at a
// pose away from singularities; the lever passes 0.5 rad at q3 = 0.3 (sample 60).
JointTrajectory Sweep() {
  JointTrajectory trajectory;
  for (int i = 0; i <= 100; ++i) {
    JointSample s;
    s.t = 0.01 * i;
    s.joints.q << 0.2, -1.2, 0.005 * i, 0.3, 0.8, 0.1;
    trajectory.samples.push_back(s);
  }
  return trajectory;
}

ValidationReport Validate(const RobotModel& robot) {
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(robot);
  PlanContext context;
  context.robot = &robot;
  context.ik = ik.get();
  JointTrajectory trajectory = Sweep();
  absl::StatusOr<ValidationReport> report =
      ValidateJointTrajectory(context, &trajectory, nullptr, ValidationOptions{});
  EXPECT_TRUE(report.ok()) << report.status();
  return report.ok() ? *std::move(report) : ValidationReport{};
}

TEST(MimicLimitsTest, ALeverDrivenBeyondItsLimitIsAPositionLimitEventNamingItsJoint) {
  const RobotModel robot = LeverRobot(0.5);
  ASSERT_EQ(robot.mimic_joints().size(), 1u);
  const ValidationReport report = Validate(robot);
  int lever_events = 0;
  for (const Event& e : report.events) {
    if (e.kind != EventKind::kPositionLimit) continue;
    ASSERT_EQ(e.joint, kDof) << e.message;  // no chain joint is near its limits
    ++lever_events;
    EXPECT_EQ(e.severity, Severity::kError);
    EXPECT_NEAR(e.t_start, 0.61, 1e-9);  // the first sample beyond: 2·0.305 − 0.1 = 0.51
    EXPECT_NEAR(e.t_end, 1.0, 1e-9);
    EXPECT_NEAR(e.value, 0.9, 1e-9);
    EXPECT_NEAR(e.limit, 0.5, 1e-12);
    EXPECT_NE(e.message.find("lever_joint"), std::string::npos) << e.message;
  }
  EXPECT_EQ(lever_events, 1);
  EXPECT_FALSE(report.summary.pass);
}

TEST(MimicLimitsTest, ALeverWithinItsLimitGivesNoEvent) {
  const RobotModel robot = LeverRobot(1.0);
  const ValidationReport report = Validate(robot);
  for (const Event& e : report.events) {
    EXPECT_NE(e.kind, EventKind::kPositionLimit) << e.message;
  }
}

}  // namespace
}  // namespace cellpath::core
