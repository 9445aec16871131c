// ValidateJointTrajectory: samples without their plan are checked like planned ones.

#include <atomic>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/validation.h"
#include "tests/core/motion/paper_cell.h"
#include "tests/core/validate/planned.h"

namespace cellpath::core {
namespace {

using testing::OptionsFor;
using testing::PaperCell;
using testing::PaperToolpath;

using testing::Planned;
using testing::PlanSampleValidate;

// The planned samples as a client would send them back: t, q (and q̇, q̈ when asked), with
// the move and line PlanToolpath reported.
JointTrajectory FromPlanned(const Planned& p, bool derivatives) {
  JointTrajectory trajectory;
  trajectory.has_velocities = trajectory.has_accelerations = derivatives;
  for (const JointSample& s : p.samples) {
    JointSample bare;
    bare.t = s.t;
    bare.joints.q = s.joints.q;
    if (derivatives) {
      bare.joints.v = s.joints.v;
      bare.joints.a = s.joints.a;
    }
    trajectory.samples.push_back(bare);
    const PlanWaypoint& w = p.plan.waypoints[p.plan.moves[s.move].waypoint];
    trajectory.origins.push_back({w.source_index, w.source_line});
  }
  return trajectory;
}

TEST(JointTrajectoryTest, PlannedTable3PassesLikeThePlannedValidation) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->summary.pass);
  EXPECT_EQ(r->events.size(), p.report.events.size());
  for (int j = 0; j < kDof; ++j) {
    EXPECT_DOUBLE_EQ(r->summary.velocity_ratio[j], p.report.summary.velocity_ratio[j]);
    EXPECT_DOUBLE_EQ(r->summary.acceleration_ratio[j], p.report.summary.acceleration_ratio[j]);
    EXPECT_DOUBLE_EQ(r->summary.position_ratio[j], p.report.summary.position_ratio[j]);
    // Jerk by differences of q̈ stays at or below the profile's exact constant jerk.
    EXPECT_LE(r->summary.jerk_ratio[j], p.report.summary.jerk_ratio[j] * 1.05 + 1e-9);
  }
  EXPECT_DOUBLE_EQ(r->summary.cycle_time, p.report.summary.cycle_time);
}

TEST(JointTrajectoryTest, DerivativesFromPositionsMatchThePlannedOnes) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, false);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  double peak = 0, error = 0;
  for (size_t i = 1; i + 1 < p.samples.size(); ++i) {
    peak = std::max(peak, p.samples[i].joints.v.cwiseAbs().maxCoeff());
    error = std::max(
        error, (trajectory.samples[i].joints.v - p.samples[i].joints.v).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(error, 0.02 * peak);
  for (const Event& e : r->events) {
    EXPECT_NE(e.kind, EventKind::kVelocityLimit) << e.message;
    EXPECT_NE(e.kind, EventKind::kAccelerationLimit) << e.message;
  }
}

TEST(JointTrajectoryTest, VelocityViolationsNameTheSameJointsMovesAndLines) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = OptionsFor(toolpath);
  options.feed_override = 2.0;
  options.angular_feed = 40.0;
  options.angular_acceleration = 2000;
  options.angular_jerk = 1e6;
  options.path_acceleration = 50;
  options.path_jerk = 5000;
  const Planned p =
      PlanSampleValidate(PaperCell().context, toolpath, options, nullptr, ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->summary.pass);
  std::vector<const Event*> planned, unplanned;
  for (const Event& e : p.report.events) {
    if (e.kind == EventKind::kVelocityLimit) planned.push_back(&e);
  }
  for (const Event& e : r->events) {
    if (e.kind == EventKind::kVelocityLimit) unplanned.push_back(&e);
  }
  ASSERT_FALSE(planned.empty());
  ASSERT_EQ(planned.size(), unplanned.size());
  for (size_t i = 0; i < planned.size(); ++i) {
    EXPECT_EQ(planned[i]->joint, unplanned[i]->joint);
    EXPECT_EQ(planned[i]->move, unplanned[i]->move);
    EXPECT_EQ(planned[i]->source_line, unplanned[i]->source_line);
    EXPECT_DOUBLE_EQ(planned[i]->value, unplanned[i]->value);
    EXPECT_EQ(planned[i]->message, unplanned[i]->message);
  }
}

TEST(JointTrajectoryTest, CollisionBetweenSamplesIsFoundWithLinearJointMotion) {
  // cells/violations thin_plate: the cutter clips a 1 mm plate between two samples that are
  // both clear; joints moving linearly between the samples still hit it.
  const std::string dir = std::string(CELLPATH_SOURCE_DIR) + "/cells/violations";
  absl::StatusOr<Cell> cell = LoadCell(dir);
  ASSERT_TRUE(cell.ok()) << cell.status();
  InverseKinematics ik(cell->robot);
  PlanContext context;
  context.robot = &cell->robot;
  context.ik = &ik;
  context.X_FT = cell->tool.X_FT;
  absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(cell->robot, *scene);
  ASSERT_TRUE(world.ok()) << world.status();
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(dir + "/toolpaths/thin_plate.csv");
  ASSERT_TRUE(toolpath.ok());
  MotionOptions options = cell->motion;
  if (toolpath->feed) options.feed = *toolpath->feed;
  ValidationOptions validation;
  validation.clearance = cell->validation.clearance;
  const Planned p = PlanSampleValidate(context, *toolpath, options, world->get(), validation);
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(context, &trajectory, world->get(), validation);
  ASSERT_TRUE(r.ok()) << r.status();
  auto collisions = [](const ValidationReport& report) {
    std::vector<std::string> found;
    for (const Event& e : report.events) {
      if (e.kind == EventKind::kCollision) {
        found.push_back(e.body_a + "|" + e.body_b + "|" + std::to_string(e.move));
      }
    }
    return found;
  };
  ASSERT_FALSE(collisions(p.report).empty());
  EXPECT_EQ(collisions(*r), collisions(p.report));
}

TEST(JointTrajectoryTest, AJointJumpBetweenSamplesIsAConfigurationChangeError) {
  JointTrajectory trajectory;
  for (int i = 0; i < 20; ++i) {
    JointSample s;
    s.t = 0.004 * i;
    s.joints.q << 0.1, -1.2, 1.6, 0.3, 0.6, 0.3;
    if (i >= 10) s.joints.q[3] += 1.0;  // 57 deg in one step
    trajectory.samples.push_back(s);
  }
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  bool jump = false;
  for (const Event& e : r->events) {
    if (e.kind == EventKind::kConfigurationChange && e.severity == Severity::kError) {
      jump = true;
      EXPECT_EQ(e.move, -1);
      EXPECT_NE(e.message.find("joint jump"), std::string::npos) << e.message;
    }
  }
  EXPECT_TRUE(jump);
  EXPECT_FALSE(r->summary.pass);
}

TEST(JointTrajectoryTest, BadSamplesAreInvalidArgumentsNamingTheSample) {
  auto make = [](int n) {
    JointTrajectory trajectory;
    for (int i = 0; i < n; ++i) {
      JointSample s;
      s.t = 0.004 * i;
      s.joints.q << 0.1, -1.2, 1.6, 0.3, 0.6, 0.3;
      trajectory.samples.push_back(s);
    }
    return trajectory;
  };
  const ValidationOptions options;
  JointTrajectory empty = make(0);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &empty, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);

  JointTrajectory nan = make(5);
  nan.samples[3].joints.q[2] = std::nan("");
  r = ValidateJointTrajectory(PaperCell().context, &nan, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("samples[3].q[2]"), std::string::npos) << r.status();

  JointTrajectory unsorted = make(5);
  unsorted.samples[4].t = unsorted.samples[2].t;
  r = ValidateJointTrajectory(PaperCell().context, &unsorted, nullptr, options);
  EXPECT_NE(r.status().message().find("samples[4].t"), std::string::npos) << r.status();

  JointTrajectory origins = make(5);
  origins.origins.resize(2);
  r = ValidateJointTrajectory(PaperCell().context, &origins, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(JointTrajectoryTest, AFiredInterruptStopsTheValidation) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  std::atomic<bool> cancelled{true};
  const Interrupt interrupt(Interrupt::Clock::time_point::max(), &cancelled);
  absl::StatusOr<ValidationReport> r = ValidateJointTrajectory(
      PaperCell().context, &trajectory, nullptr, ValidationOptions{}, &interrupt);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kCancelled);
  std::vector<JointSample> samples = p.samples;
  const Interrupt past(Interrupt::Clock::now());
  absl::StatusOr<ValidationReport> planned =
      ValidateTrajectory(p.plan, &samples, nullptr, ValidationOptions{}, &past);
  EXPECT_EQ(planned.status().code(), absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace cellpath::core
