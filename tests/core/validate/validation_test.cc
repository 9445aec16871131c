#include "core/validate/validation.h"

#include "core/validate/feed_adaptation.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>
#include "tests/core/motion/paper_cell.h"
#include "tests/core/validate/planned.h"

namespace cellpath::core {
namespace {

using testing::kDeg;
using testing::OptionsFor;
using testing::PaperCell;
using testing::PaperToolpath;
using testing::PaperWaypoint;

using testing::Planned;

Planned PlanAndValidate(const Toolpath& toolpath, const MotionOptions& options,
                        const ValidationOptions& validation = {}) {
  return testing::PlanSampleValidate(PaperCell().context, toolpath, options, nullptr, validation);
}

int Count(const ValidationReport& r, EventKind kind) {
  return r.summary.counts[static_cast<int>(kind)];
}

TEST(ValidationTest, PaperTable3PassesJointAndSingularityChecks) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned v = PlanAndValidate(toolpath, OptionsFor(toolpath));
  // The feed schedule slows two corners a little (feed_reduced warnings); nothing else.
  for (const Event& e : v.report.events) {
    if (e.kind != EventKind::kFeedReduced)
      ADD_FAILURE() << EventKindName(e.kind) << ": " << e.message;
  }
  EXPECT_TRUE(v.report.summary.pass);
  EXPECT_LE(v.report.summary.max_deviation, 0.5e-3);
  for (int j = 0; j < kDof; ++j) {
    EXPECT_GT(v.report.summary.velocity_ratio[j], 0.0);
    EXPECT_LT(v.report.summary.velocity_ratio[j], 1.0);
  }
}

TEST(ValidationTest, HighFeedExceedsVelocityLimitAtTheMoveAndLine) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = OptionsFor(toolpath);
  options.feed_override = 2.0;  // 2000 mm/s
  options.angular_feed = 40.0;  // rad/s: let the rotation follow the feed
  options.angular_acceleration = 2000;
  options.angular_jerk = 1e6;
  options.path_acceleration = 50;
  options.path_jerk = 5000;
  // By default the feed schedule holds the limits and says where it slowed down, naming the
  // joint and the limit; the paper's plan as programmed breaks them, reported at the move.
  const Planned held = PlanAndValidate(toolpath, options);
  EXPECT_EQ(Count(held.report, EventKind::kVelocityLimit), 0);
  EXPECT_EQ(Count(held.report, EventKind::kAccelerationLimit), 0);
  EXPECT_EQ(Count(held.report, EventKind::kJerkLimit), 0);
  EXPECT_TRUE(held.report.summary.pass);
  ASSERT_GT(Count(held.report, EventKind::kFeedReduced), 0);
  for (const Event& e : held.report.events) {
    if (e.kind != EventKind::kFeedReduced) continue;
    EXPECT_EQ(e.severity, Severity::kWarning);
    EXPECT_NE(e.message.find(" limit"), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("joint_a"), std::string::npos) << e.message;
  }
  options.as_programmed = true;
  const Planned v = PlanAndValidate(toolpath, options);
  ASSERT_GT(Count(v.report, EventKind::kVelocityLimit), 0);
  EXPECT_FALSE(v.report.summary.pass);
  for (const Event& e : v.report.events) {
    if (e.kind != EventKind::kVelocityLimit) continue;
    EXPECT_EQ(e.severity, Severity::kError);
    EXPECT_GE(e.joint, 0);
    EXPECT_GT(e.value, e.limit);
    EXPECT_GE(e.source_line, 8);  // the poses are on lines 8-15 of table3.csv
    EXPECT_NE(e.message.find("line"), std::string::npos) << e.message;
    EXPECT_GE(e.t_end, e.t_start);
  }
}

TEST(ValidationTest, PathThroughTheWristSingularityIsNamed) {
  // Tool axis swung so that joint 5 passes through zero: find a pose with q5 ≈ 0 by FK and
  // cross it. The arm is posed where only the front/elbow-up branch is within limits, so
  // every start configuration crosses the singularity (the planner's lookahead would take
  // another arm branch that avoids it, e.g. elbow down at q2 = −1.2 rad).
  const RobotModel& robot = PaperCell().cell->robot;
  Joints q;
  q << 0.1, -0.6, 1.6, 0.0, 0.0, 0.3;
  const Isometry3 X_mid = robot.ForwardKinematics(q) * PaperCell().context.X_FT;
  Joints q_a = q, q_b = q;
  q_a[4] = 15 * kDeg;
  q_b[4] = -15 * kDeg;
  Toolpath toolpath;
  toolpath.source = "wrist.csv";
  for (const Joints* qq : {&q_a, &q_b}) {
    const Isometry3 X = robot.ForwardKinematics(*qq) * PaperCell().context.X_FT;
    Waypoint w;
    w.p = X_mid.translation() + (X.translation() - X_mid.translation());
    w.R = X.linear();
    w.source_line = qq == &q_a ? 3 : 4;
    toolpath.waypoints.push_back(w);
  }
  const Planned v = PlanAndValidate(toolpath, PaperCell().cell->motion);
  ASSERT_EQ(Count(v.report, EventKind::kWristSingularity), 1);
  for (const Event& e : v.report.events) {
    if (e.kind != EventKind::kWristSingularity) continue;
    EXPECT_EQ(e.source_line, 4);
    EXPECT_LT(e.value, 1 * kDeg);
    EXPECT_GT(e.t_end, e.t_start);
  }
}

// Three poses, the middle one (line 3) 3 m away: out of the paper robot's reach.
Toolpath FarToolpath() {
  Toolpath toolpath;
  toolpath.source = "far.csv";
  toolpath.waypoints = {PaperWaypoint(570, 20, 705, 5, -25, 0, 2),
                        PaperWaypoint(3000, 20, 705, 5, -25, 0, 3),
                        PaperWaypoint(590, 40, 705, 5, -25, 0, 4)};
  return toolpath;
}

TEST(ValidationTest, UnreachablePoseIsAnErrorEventWithItsLine) {
  const Toolpath toolpath = FarToolpath();
  const Planned v = PlanAndValidate(toolpath, PaperCell().cell->motion);
  ASSERT_GT(Count(v.report, EventKind::kUnreachable), 0);
  EXPECT_FALSE(v.report.summary.pass);
  bool line3 = false;
  for (const Event& e : v.report.events) {
    if (e.kind == EventKind::kUnreachable) line3 = line3 || e.source_line == 3;
  }
  EXPECT_TRUE(line3);
}

// Samples without an IK solution do not follow the path: the summary states them apart from
// the reachable samples' max deviation (their count and their own worst deviation), computed
// here from the samples themselves.
TEST(ValidationTest, UnreachableSamplesDeviationIsStatedApart) {
  const Toolpath toolpath = FarToolpath();
  const Planned v = PlanAndValidate(toolpath, PaperCell().cell->motion);
  int unreachable = 0;
  double reachable_max = 0, unreachable_max = 0;
  for (const JointSample& s : v.samples) {
    if (s.flags & kSampleUnreachable) {
      ++unreachable;
      unreachable_max = std::max(unreachable_max, s.deviation);
    } else {
      reachable_max = std::max(reachable_max, s.deviation);
    }
  }
  ASSERT_GT(unreachable, 0);
  ASSERT_GT(unreachable_max, 0.01);  // the held pose is far off the path to x 3000 mm
  const ValidationSummary& summary = v.report.summary;
  EXPECT_EQ(summary.unreachable_samples, unreachable);
  EXPECT_DOUBLE_EQ(summary.max_unreachable_deviation, unreachable_max);
  // max_deviation covers the reachable samples (and the blends' measured deviations).
  EXPECT_GE(summary.max_deviation, reachable_max);
  EXPECT_LT(summary.max_deviation, unreachable_max);
  std::printf("max deviation %.4f mm over reachable samples; %d unreachable up to %.1f mm\n",
              summary.max_deviation * 1e3, summary.unreachable_samples,
              summary.max_unreachable_deviation * 1e3);
}

TEST(ValidationTest, PositionMarginWarns) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  ValidationOptions options;
  options.position_margins.fill(150 * kDeg);  // larger than some joints' distance to a limit
  const Planned v = PlanAndValidate(toolpath, OptionsFor(toolpath), options);
  ASSERT_GT(Count(v.report, EventKind::kPositionLimit), 0);
  for (const Event& e : v.report.events) {
    if (e.kind == EventKind::kPositionLimit) {
      EXPECT_EQ(e.severity, Severity::kWarning);
    }
  }
}

TEST(ValidationTest, UnsortedSamplesAreAnError) {
  const Toolpath toolpath = PaperToolpath("table1.csv");
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, OptionsFor(toolpath));
  ASSERT_TRUE(plan.ok());
  std::vector<JointSample> samples = *SampleTrajectory(*plan, 0.004);
  std::swap(samples[3], samples[4]);
  absl::StatusOr<ValidationReport> r = ValidateTrajectory(*plan, &samples, nullptr, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("samples[4].t"), std::string::npos) << r.status();
  std::vector<JointSample> none;
  EXPECT_FALSE(ValidateTrajectory(*plan, &none, nullptr, {}).ok());
}

}  // namespace
}  // namespace cellpath::core

namespace cellpath::core {
namespace {

TEST(FeedAdaptationTest, SlowsDownWhereLimitsWouldBreakAndReportsIt) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = OptionsFor(toolpath);
  options.feed_override = 3.0;  // far beyond what the joints can follow in the corners
  // Feed adaptation is the remedy of the paper's plan (the feed schedule needs none).
  options.as_programmed = true;
  const Planned fast = PlanAndValidate(toolpath, options);
  ASSERT_FALSE(fast.report.summary.pass);

  absl::StatusOr<AdaptedTrajectory> adapted =
      PlanWithFeedAdaptation(PaperCell().context, toolpath, options);
  ASSERT_TRUE(adapted.ok()) << adapted.status();
  EXPECT_GT(adapted->iterations, 1);
  absl::StatusOr<std::vector<JointSample>> samples =
      SampleTrajectory(adapted->plan, options.period);
  ASSERT_TRUE(samples.ok()) << samples.status();
  EXPECT_EQ(samples->size(), adapted->sample_count);
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(adapted->plan, &*samples, nullptr, {});
  ASSERT_TRUE(report.ok());
  for (const Event& e : report->events) {
    if (e.severity == Severity::kError) ADD_FAILURE() << e.message;
  }
  EXPECT_TRUE(report->summary.pass);
  EXPECT_GT(report->summary.counts[static_cast<int>(EventKind::kFeedReduced)], 0);
  for (int j = 0; j < kDof; ++j) {
    EXPECT_LE(report->summary.velocity_ratio[j], 1.0);
    EXPECT_LE(report->summary.acceleration_ratio[j], 1.0);
  }
  // The geometry is untouched: corners still within tolerance, straight sections exact.
  EXPECT_LE(report->summary.max_deviation, options.tolerance);
  for (const Event& e : report->events) {
    if (e.kind != EventKind::kFeedReduced) continue;
    EXPECT_EQ(e.severity, Severity::kWarning);
    EXPECT_GT(e.source_line, 0);
    EXPECT_LT(e.value, 3.0);
  }
}

TEST(FeedAdaptationTest, LeavesAFeasibleProgramAlone) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = OptionsFor(toolpath);
  options.as_programmed = true;
  absl::StatusOr<AdaptedTrajectory> adapted =
      PlanWithFeedAdaptation(PaperCell().context, toolpath, options);
  ASSERT_TRUE(adapted.ok());
  EXPECT_EQ(adapted->iterations, 1);
  for (const PlanNote& n : adapted->plan.notes) EXPECT_NE(n.kind, PlanNoteKind::kFeedReduced);
}

// Issue 10: no unreachable pose passes. A sample the sampler's IK could not solve on a move
// the planner's walk passed (its walk steps missed the gap), with no planner note for it,
// is an unreachable event of its own: the verdict fails.
TEST(ValidationTest, AnUnreachableSampleWithoutANoteFailsTheVerdict) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, OptionsFor(toolpath));
  ASSERT_TRUE(plan.ok()) << plan.status();
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, 0.004);
  ASSERT_TRUE(samples.ok()) << samples.status();
  for (const PlanNote& n : plan->notes) ASSERT_EQ(n.kind, PlanNoteKind::kFeedReduced);
  // What the sampler does where IK fails: q held, the sample flagged.
  const size_t middle = samples->size() / 2;
  for (size_t i = middle; i < middle + 3; ++i) {
    (*samples)[i].flags |= kSampleUnreachable;
    (*samples)[i].joints = (*samples)[middle - 1].joints;
  }
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(*plan, &*samples, nullptr, ValidationOptions{});
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_FALSE(report->summary.pass);
  EXPECT_EQ(Count(*report, EventKind::kUnreachable), 1);
  for (const Event& e : report->events) {
    if (e.kind != EventKind::kUnreachable) continue;
    EXPECT_EQ(e.severity, Severity::kError);
    EXPECT_EQ(e.t_start, (*samples)[middle].t);
    EXPECT_EQ(e.t_end, (*samples)[middle + 2].t);
    EXPECT_NE(e.message.find("no IK solution"), std::string::npos) << e.message;
    EXPECT_GT(e.source_line, 0);
  }
}

// Samples of a joint trajectory outside their ranges are refused naming the sample.
TEST(ValidationTest, JointTrajectoryNumbersOutOfRangeAreRefused) {
  const auto make = [] {
    JointTrajectory trajectory;
    for (int i = 0; i < 4; ++i) {
      JointSample s;
      s.t = 0.004 * i;
      s.joints.q = Joints::Constant(0.1 * i);
      trajectory.samples.push_back(s);
    }
    return trajectory;
  };
  const std::pair<void (*)(JointTrajectory*), const char*> cases[] = {
      {[](JointTrajectory* t) { t->samples[2].joints.q[3] = 1e300; },
       "samples[2].q[3] must be within"},
      {[](JointTrajectory* t) { t->samples[1].joints.q[0] = 4.9e-324; },
       "samples[1].q[0] must not be a denormal number"},
      {[](JointTrajectory* t) {
         for (JointSample& s : t->samples) s.t += 1e8;
       },
       "samples[0].t must be within"},
      {[](JointTrajectory* t) {
         t->has_velocities = true;
         t->samples[3].joints.v[5] = -1e9;
       },
       "samples[3].v[5] must be within"},
  };
  for (const auto& [edit, message] : cases) {
    SCOPED_TRACE(message);
    JointTrajectory trajectory = make();
    edit(&trajectory);
    absl::StatusOr<ValidationReport> report =
        ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
    ASSERT_FALSE(report.ok());
    EXPECT_EQ(report.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(report.status().message().find(message), std::string::npos) << report.status();
  }
}

}  // namespace
}  // namespace cellpath::core

namespace cellpath::core {
namespace {

// Issue 11: limit events are intervals whose number does not depend on the sampling period.
// A dense arc as the paper plans it breaks the jerk limit at corner after corner; sampled at
// 4 ms and at 1 ms it gives the same events (consecutive excesses closer than 50 ms are one).
TEST(ValidationTest, LimitEventsDoNotMultiplyWithTheSamplingRate) {
  Toolpath toolpath;
  toolpath.source = "arc";
  for (int i = 0; i <= 250; ++i) {
    const double a = 3.14159265358979 * i / 250;  // 0.25 mm chords of a 20 mm radius
    toolpath.waypoints.push_back(
        PaperWaypoint(577 + 20 * std::cos(a), 16 + 20 * std::sin(a), 704, 5, -30, 10, i + 1));
  }
  MotionOptions options = PaperCell().cell->motion;
  options.feed_override = 0.3;
  options.as_programmed = true;
  std::array<int, 2> counts{};
  int run = 0;
  for (double period : {0.004, 0.001}) {
    options.period = period;
    const Planned v = PlanAndValidate(toolpath, options);
    counts[run++] = Count(v.report, EventKind::kJerkLimit) +
                    Count(v.report, EventKind::kAccelerationLimit) +
                    Count(v.report, EventKind::kVelocityLimit);
  }
  EXPECT_GT(counts[0], 0);
  EXPECT_EQ(counts[0], counts[1]);
  // The default plan holds the limits at either rate.
  options.as_programmed = false;
  const Planned held = PlanAndValidate(toolpath, options);
  EXPECT_EQ(Count(held.report, EventKind::kJerkLimit), 0);
}

}  // namespace
}  // namespace cellpath::core
