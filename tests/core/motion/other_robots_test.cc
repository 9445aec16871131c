// The planner on robots other than the paper cell's: the ABB IRB 2400 of ../shared/fixtures
// (rotated tool0, joint 6 over a full turn) and a UR5-like arm, with its three-parallel
// analytic solver and with the numeric solver forced (numeric IK on every sample). Each plans a
// square with corners and a tool tilt around a comfortable pose, and the guarantee is checked by
// dense FK here.

#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/motion/summary.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

using testing::Deg;

void PlanSquareAround(const RobotModel& robot, const Joints& q_comfort, bool numeric = false) {
  const std::unique_ptr<IkSolver> ik_owner =
      numeric ? MakeNumericIkSolver(robot) : MakeIkSolver(robot);
  const IkSolver& ik = *ik_owner;
  PlanContext context;
  context.robot = &robot;
  context.ik = &ik;
  context.X_FT = TransformFromXyzRpy(Vector3(0, 0, 0.12), Vector3(Deg(180), 0, 0));
  context.q_home = q_comfort;
  const Isometry3 X_center = robot.ForwardKinematics(q_comfort) * context.X_FT;

  Toolpath toolpath;
  toolpath.source = robot.name();
  const double half = 0.02;
  const Vector3 corners[] = {{-half, -half, 0},
                             {half, -half, 0},
                             {half, half, 0.005},
                             {-half, half, 0.005},
                             {-half, -half, 0}};
  for (int i = 0; i < 5; ++i) {
    Waypoint w;
    w.p = X_center * corners[i];
    w.R = X_center.linear() * AxisAngle(Vector3::UnitX(), Deg(i % 2 == 0 ? 0 : 8));
    w.source_line = i + 1;
    toolpath.waypoints.push_back(w);
  }
  MotionOptions options;
  options.feed = 0.05;
  options.tolerance = 0.2e-3;
  options.angular_tolerance = Deg(0.5);
  absl::StatusOr<MotionPlan> plan = PlanToolpath(context, toolpath, options);
  ASSERT_TRUE(plan.ok()) << plan.status() << " (" << ik.reason() << ")";
  ASSERT_EQ(plan->blends.size(), 3u);
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, 0.002);
  ASSERT_TRUE(samples.ok());
  for (const JointSample& s : *samples) {
    ASSERT_TRUE(s.joints.q.allFinite() && s.joints.v.allFinite() && s.joints.a.allFinite());
    ASSERT_EQ(s.flags & kSampleUnreachable, 0u) << "t = " << s.t;
    ASSERT_TRUE(robot.WithinLimits(s.joints.q, 1e-9));
  }
  const TrajectorySummary summary = Summarize(*plan, *samples);
  EXPECT_LT(summary.straight_deviation, 1e-6);
  for (const CornerBlend& b : plan->blends) {
    const LinearMove& m1 = plan->moves[b.waypoint - 1];
    const LinearMove& m2 = plan->moves[b.waypoint];
    double worst = 0;
    for (int i = 0; i <= 1000; ++i) {
      Joints q, v, a;
      b.profile.Evaluate(b.duration * i / 1000, &q, &v, &a);
      const Vector3 p = (robot.ForwardKinematics(q) * context.X_FT).translation();
      worst = std::max(
          worst, std::min(DistanceToSegment(p, m1.p1, m1.p2), DistanceToSegment(p, m2.p1, m2.p2)));
    }
    EXPECT_LE(worst, options.tolerance) << robot.name() << " corner " << b.waypoint;
    EXPECT_LE(worst, b.deviation + 1e-12);
  }
}

TEST(OtherRobotsTest, Irb2400FromSharedFixtures) {
  if (!std::filesystem::exists(testing::IrbPath())) {
    GTEST_SKIP() << "../shared/fixtures is absent: " << testing::IrbPath();
  }
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfFile(testing::IrbPath());
  ASSERT_TRUE(robot.ok()) << robot.status();
  ASSERT_TRUE(MakeIkSolver(*robot)->analytic());
  Joints q;
  q << Deg(10), Deg(20), Deg(10), Deg(30), Deg(-50), Deg(170);  // joint 6 near a turn
  PlanSquareAround(*robot, q);
}

TEST(OtherRobotsTest, Ur5LikeRobotThreeParallelAndNumeric) {
  absl::StatusOr<RobotModel> robot =
      RobotModel::FromUrdfString(testing::ToUrdf(testing::Ur5Spec()), "ur5_like.urdf");
  ASSERT_TRUE(robot.ok()) << robot.status();
  ASSERT_EQ(MakeIkSolver(*robot)->family(), IkFamily::kThreeParallel);
  Joints q;
  q << Deg(20), Deg(-70), Deg(80), Deg(-100), Deg(-90), Deg(30);
  PlanSquareAround(*robot, q);
  PlanSquareAround(*robot, q, true);
}

}  // namespace
}  // namespace cellpath::core
