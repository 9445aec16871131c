#include "core/motion/planner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include "core/motion/summary.h"
#include "paper_cell.h"

namespace cellpath::core {
namespace {

using testing::kDeg;
using testing::OptionsFor;
using testing::PaperCell;
using testing::PaperToolpath;
using testing::PaperWaypoint;

struct Planned {
  MotionPlan plan;
  std::vector<JointSample> samples;
};

Planned PlanAndSample(const Toolpath& toolpath, const MotionOptions& options, double period) {
  absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
  EXPECT_TRUE(plan.ok()) << plan.status();
  if (!plan.ok()) return {};
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, period);
  EXPECT_TRUE(samples.ok()) << samples.status();
  return {std::move(*plan), samples.ok() ? std::move(*samples) : std::vector<JointSample>{}};
}

Isometry3 Tcp(const Joints& q) {
  return PaperCell().cell->robot.ForwardKinematics(q) * PaperCell().context.X_FT;
}

void ExpectAllFinite(const std::vector<JointSample>& samples) {
  for (const JointSample& s : samples) {
    ASSERT_TRUE(s.joints.q.allFinite() && s.joints.v.allFinite() && s.joints.a.allFinite())
        << "t = " << s.t;
    ASSERT_TRUE(s.p.allFinite()) << "t = " << s.t;
    ASSERT_EQ(s.flags & kSampleUnreachable, 0u) << "t = " << s.t;
  }
}

// Two plans' blends are the same, bit for bit.
void ExpectSameBlend(const CornerBlend& a, const CornerBlend& b) {
  EXPECT_EQ(a.waypoint, b.waypoint);
  EXPECT_EQ(a.t_center, b.t_center);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.t_start(), b.t_start());
  EXPECT_EQ(a.t_end(), b.t_end());
  EXPECT_EQ(a.knot_start, b.knot_start);
  EXPECT_EQ(a.knot_end, b.knot_end);
  EXPECT_EQ(a.deviation, b.deviation);
  EXPECT_EQ(a.angular_deviation, b.angular_deviation);
  EXPECT_EQ(a.start.q, b.start.q);
  EXPECT_EQ(a.end.a, b.end.a);
}

TEST(PlannerTest, Table1StaysOnLineAndGreatCircleInSync) {
  const Toolpath toolpath = PaperToolpath("table1.csv");
  ASSERT_EQ(toolpath.waypoints.size(), 2u);
  const Planned r = PlanAndSample(toolpath, OptionsFor(toolpath), 0.001);
  ASSERT_FALSE(r.samples.empty());
  ExpectAllFinite(r.samples);
  EXPECT_TRUE(r.plan.blends.empty());
  const LinearMove& m = r.plan.moves[0];
  const Vector3 O1 = m.R1.col(2), O2 = m.R2.col(2);
  const double phi = AngleBetween(O1, O2);
  const Vector3 n = O1.cross(O2).normalized();
  double worst_line = 0, worst_circle = 0, worst_sync = 0;
  for (const JointSample& s : r.samples) {
    const Isometry3 X = Tcp(s.joints.q);
    const Vector3 p = X.translation(), O = X.linear().col(2);
    worst_line = std::max(worst_line, DistanceToSegment(p, m.p1, m.p2));
    worst_circle = std::max(worst_circle, std::abs(std::asin(std::clamp(n.dot(O), -1.0, 1.0))));
    // Progress of the tip along the line and of the axis along its arc agree (Eq. 4, 5).
    const double tip_progress = (p - m.p1).dot(m.direction) / m.length;
    const double axis_progress = AngleBetween(O1, O) / phi;
    worst_sync = std::max(worst_sync, std::abs(tip_progress - axis_progress));
  }
  EXPECT_LT(worst_line, 1e-6);
  EXPECT_LT(worst_circle, 1e-6);
  EXPECT_LT(worst_sync, 1e-6);
  // Speed and acceleration start and end at zero (S-curve), in joint and tool space.
  for (const JointSample* s : {&r.samples.front(), &r.samples.back()}) {
    EXPECT_LT(s->joints.v.norm(), 1e-9) << "t = " << s->t;
    EXPECT_LT(s->joints.a.norm(), 1e-9) << "t = " << s->t;
    EXPECT_LT(s->feed, 1e-9);
  }
  // Full feed (100 mm/s) is reached in the middle of the move.
  double peak_feed = 0;
  for (const JointSample& s : r.samples) peak_feed = std::max(peak_feed, s.feed);
  EXPECT_NEAR(peak_feed, 0.1, 1e-9);
}

TEST(PlannerTest, Table2CornersWithinTwoMillimetresAcuteShorterThanObtuse) {
  double T_C[2];
  int i = 0;
  for (const char* name : {"table2a.csv", "table2b.csv"}) {
    const Toolpath toolpath = PaperToolpath(name);
    const MotionOptions options = OptionsFor(toolpath);
    EXPECT_DOUBLE_EQ(options.tolerance, 2e-3);
    const Planned r = PlanAndSample(toolpath, options, 0.0005);
    ExpectAllFinite(r.samples);
    ASSERT_EQ(r.plan.blends.size(), 1u) << name;
    const CornerBlend& b = r.plan.blends[0];
    EXPECT_LE(b.deviation, 2e-3) << name;
    EXPECT_TRUE(b.within_tolerance);
    const TrajectorySummary summary = Summarize(r.plan, r.samples);
    EXPECT_LE(summary.corners[0].deviation, 2e-3) << name;
    EXPECT_LT(summary.straight_deviation, 1e-6) << name;
    T_C[i++] = b.duration;
  }
  EXPECT_LT(T_C[0], T_C[1]) << "acute corner must blend faster than the obtuse one";
}

TEST(PlannerTest, Table3SixCornersWithinHalfMillimetreExactElsewhere) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const MotionOptions options = OptionsFor(toolpath);
  EXPECT_DOUBLE_EQ(options.tolerance, 0.5e-3);
  const Planned r = PlanAndSample(toolpath, options, 0.0005);
  ExpectAllFinite(r.samples);
  ASSERT_EQ(r.plan.blends.size(), 6u);
  const TrajectorySummary summary = Summarize(r.plan, r.samples);
  for (const CornerSummary& c : summary.corners) {
    EXPECT_LE(c.deviation, 0.5e-3) << "corner at waypoint " << c.waypoint;
    EXPECT_GT(c.deviation, 0.05e-3) << "a corner this sharp must use its tolerance";
  }
  EXPECT_LT(summary.straight_deviation, 1e-6);
}

TEST(PlannerTest, BlendBoundariesMatchTheUnblendedTrajectory) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, OptionsFor(toolpath));
  ASSERT_TRUE(plan.ok()) << plan.status();
  for (const CornerBlend& b : plan->blends) {
    for (const auto& [t, expected] :
         {std::pair{b.t_start(), b.start}, std::pair{b.t_end(), b.end}}) {
      // The unblended state at the boundary, computed independently here.
      // Blend times are the plan's nominal time (its real time as programmed).
      PathState path;
      int hint = 0;
      plan->EvaluatePathAt(t, 1.0, 0.0, &hint, &path);
      Isometry3 X = Isometry3::Identity();
      X.linear() = path.R;
      X.translation() = path.p;
      JointState unblended;
      Configuration c;
      ASSERT_TRUE(JointStateFromPath(PaperCell().context, X, path.V, path.A, expected.q, expected.q,
                                     &unblended, &c));
      Joints q, v, a;
      b.profile.Evaluate(t - b.t_start(), &q, &v, &a);
      EXPECT_LT((q - unblended.q).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((v - unblended.v).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((a - unblended.a).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

TEST(PlannerTest, JointDerivativesConsistentAndJerkBounded) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const double dt = 1e-4;
  const Planned r = PlanAndSample(toolpath, OptionsFor(toolpath), dt);
  ExpectAllFinite(r.samples);
  double worst_v = 0, worst_a = 0, max_jerk = 0, max_blend_jerk = 0;
  for (const CornerBlend& b : r.plan.blends) {
    max_blend_jerk = std::max(max_blend_jerk, b.profile.jerks().cwiseAbs().maxCoeff());
  }
  for (size_t i = 1; i + 1 < r.samples.size() - 1; ++i) {
    const JointSample &a = r.samples[i - 1], &s = r.samples[i], &b = r.samples[i + 1];
    // q̇ and q̈ are the derivatives of q: central differences agree to O(dt²).
    worst_v = std::max(worst_v,
                       ((b.joints.q - a.joints.q) / (2 * dt) - s.joints.v).cwiseAbs().maxCoeff());
    worst_a = std::max(worst_a,
                       ((b.joints.v - a.joints.v) / (2 * dt) - s.joints.a).cwiseAbs().maxCoeff());
    max_jerk = std::max(max_jerk, ((b.joints.a - s.joints.a) / dt).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_v, 1e-5);
  // Central differences of q̇ straddling a jump of the piecewise-constant jerk err by up to
  // |ΔJ|·dt/4; elsewhere by O(dt²).
  EXPECT_LT(worst_a, max_blend_jerk * dt);
  // Jerk stays bounded: nothing beyond the blends' own constant jerks (plus the smooth
  // linear sections, which are far gentler). A jump in q̈ at a boundary would show as
  // |Δq̈|/dt ≈ 10⁴× larger.
  EXPECT_LT(max_jerk, 1.5 * max_blend_jerk + 10.0);
  RecordProperty("max_jerk_rad_per_s3", std::to_string(max_jerk));
}

TEST(PlannerTest, ToleranceIsMeasuredByForwardKinematicsAndHeld) {
  // Large tolerance on Table 3: windows get wide, where joint-space blending deviates from
  // the Cartesian estimate. Every corner must still hold, measured independently here.
  Toolpath toolpath = PaperToolpath("table3.csv");
  for (double tolerance : {0.1e-3, 0.5e-3, 2e-3, 5e-3}) {
    MotionOptions options = OptionsFor(toolpath);
    options.tolerance = tolerance;
    options.angular_tolerance = 5 * kDeg;
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    for (const CornerBlend& b : plan->blends) {
      const LinearMove& m1 = plan->moves[b.waypoint - 1];
      const LinearMove& m2 = plan->moves[b.waypoint];
      double worst = 0;
      for (int i = 0; i <= 2000; ++i) {
        Joints q, v, a;
        b.profile.Evaluate(b.duration * i / 2000, &q, &v, &a);
        const Vector3 p = Tcp(q).translation();
        worst = std::max(worst, std::min(DistanceToSegment(p, m1.p1, m1.p2),
                                         DistanceToSegment(p, m2.p1, m2.p2)));
      }
      EXPECT_LE(worst, tolerance) << "tolerance " << tolerance << " corner " << b.waypoint;
      // The planner's refined maximum is at least the dense scan's, and close to it (the
      // worst point is the kink where the nearer segment changes: first order in the step).
      EXPECT_LE(worst, b.deviation + 1e-12);
      EXPECT_GT(worst, b.deviation - 2e-3 * tolerance);
    }
  }
}

TEST(PlannerTest, NeighbouringBlendsNeverOverlap) {
  // A dense CAM path: 0.2 mm chords of a 20 mm radius arc, corners every 2.5 ms.
  Toolpath toolpath;
  toolpath.source = "arc";
  for (int i = 0; i <= 400; ++i) {
    const double a = i * 0.01;  // 0.2 mm chords
    toolpath.waypoints.push_back(
        PaperWaypoint(570 + 20 * std::cos(a) - 20, 20 + 20 * std::sin(a), 705, 5, -25, -5, i + 1));
  }
  MotionOptions options = PaperCell().cell->motion;
  options.feed = 0.08;
  options.tolerance = 0.01e-3;
  // The paper's blend of every corner (the feed schedule joins the dense stretch first).
  options.as_programmed = true;
  const Planned r = PlanAndSample(toolpath, options, 0.004);
  ExpectAllFinite(r.samples);
  ASSERT_GT(r.plan.blends.size(), 390u);
  for (size_t i = 0; i < r.plan.blends.size(); ++i) {
    const CornerBlend& b = r.plan.blends[i];
    EXPECT_LE(b.deviation, options.tolerance);
    EXPECT_GE(b.t_start(), 0.0);
    EXPECT_LE(b.t_end(), r.plan.duration());
    if (i > 0) {
      EXPECT_LE(r.plan.blends[i - 1].t_end(), b.t_start() + 1e-12);
    }
  }
}

TEST(PlannerTest, CollinearTipWithTurningAxisUsesAngularTolerance) {
  Toolpath toolpath;
  toolpath.source = "collinear";
  toolpath.waypoints = {PaperWaypoint(560, 20, 705, 5, -25, 0, 1),
                        PaperWaypoint(580, 20, 705, 5, -25, 0, 2),
                        PaperWaypoint(600, 20, 705, 15, -35, 0, 3)};
  MotionOptions options = PaperCell().cell->motion;
  options.feed = 0.1;
  options.angular_tolerance = 0.5 * kDeg;
  const Planned r = PlanAndSample(toolpath, options, 0.001);
  ExpectAllFinite(r.samples);
  ASSERT_EQ(r.plan.blends.size(), 1u);
  const CornerBlend& b = r.plan.blends[0];
  EXPECT_LE(b.angular_deviation, options.angular_tolerance);
  EXPECT_LE(b.deviation, options.tolerance);
  EXPECT_TRUE(std::isfinite(b.duration_eq17));
}

TEST(PlannerTest, PureReorientationAtOnePointRunsAtAngularFeed) {
  Toolpath toolpath;
  toolpath.source = "reorient";
  toolpath.waypoints = {PaperWaypoint(570, 20, 705, 5, -25, 0, 1),
                        PaperWaypoint(570, 20, 705, 20, -35, 10, 2),
                        PaperWaypoint(590, 20, 705, 20, -35, 10, 3)};
  MotionOptions options = PaperCell().cell->motion;
  const Planned r = PlanAndSample(toolpath, options, 0.001);
  ExpectAllFinite(r.samples);
  const LinearMove& m = r.plan.moves[0];
  EXPECT_EQ(m.length, 0.0);
  EXPECT_NEAR(m.duration, m.rotation_angle / options.angular_feed, 1e-12);
  for (const JointSample& s : r.samples) {
    if (s.move == 0 && s.blend < 0) {
      EXPECT_LT((s.p - m.p1).norm(), 1e-9);
    }
  }
  ASSERT_EQ(r.plan.blends.size(), 1u);
  EXPECT_LE(r.plan.blends[0].deviation, options.tolerance);
  EXPECT_LE(r.plan.blends[0].angular_deviation, options.angular_tolerance);
}

TEST(PlannerTest, RepeatedPointsAreDroppedWithANote) {
  Toolpath toolpath;
  toolpath.source = "repeat";
  toolpath.waypoints = {
      PaperWaypoint(570, 20, 710, 5, -25, -5, 1), PaperWaypoint(590, 20, 710, 5, -25, -5, 2),
      PaperWaypoint(590, 20, 710, 5, -25, -5, 3), PaperWaypoint(604.1, 34.1, 710, 5, -25, -5, 4)};
  const Planned r = PlanAndSample(toolpath, PaperCell().cell->motion, 0.001);
  ExpectAllFinite(r.samples);
  EXPECT_EQ(r.plan.waypoints.size(), 3u);
  ASSERT_FALSE(r.plan.notes.empty());
  EXPECT_EQ(r.plan.notes[0].source_line, 3);
  EXPECT_NE(r.plan.notes[0].message.find("repeats"), std::string::npos);
  EXPECT_EQ(r.plan.blends.size(), 1u);
}

TEST(PlannerTest, ReversalOfDirectionIsBlendedWithinTolerance) {
  Toolpath toolpath;
  toolpath.source = "reversal";
  toolpath.waypoints = {PaperWaypoint(570, 20, 705, 5, -25, 0, 1),
                        PaperWaypoint(590, 20, 705, 5, -25, 0, 2),
                        PaperWaypoint(575, 20, 705, 5, -25, 0, 3)};
  MotionOptions options = PaperCell().cell->motion;
  options.tolerance = 0.5e-3;
  const Planned r = PlanAndSample(toolpath, options, 0.001);
  ExpectAllFinite(r.samples);
  ASSERT_EQ(r.plan.blends.size(), 1u);
  EXPECT_LE(r.plan.blends[0].deviation, options.tolerance);
  // The overshoot past the reversal point is what the tolerance bounds.
  double furthest = 0;
  for (const JointSample& s : r.samples) furthest = std::max(furthest, s.p.x());
  EXPECT_LE(furthest, 0.590 + options.tolerance + 1e-9);
}

TEST(PlannerTest, CollinearPointsWithSameFeedNeedNoBlend) {
  Toolpath toolpath;
  toolpath.source = "straight";
  toolpath.waypoints = {PaperWaypoint(560, 20, 705, 5, -25, 0, 1),
                        PaperWaypoint(575, 20, 705, 5, -25, 0, 2),
                        PaperWaypoint(590, 20, 705, 5, -25, 0, 3)};
  const Planned r = PlanAndSample(toolpath, PaperCell().cell->motion, 0.002);
  ExpectAllFinite(r.samples);
  EXPECT_TRUE(r.plan.blends.empty());
  EXPECT_LT(Summarize(r.plan, r.samples).straight_deviation, 1e-6);
}

TEST(PlannerTest, FeedChangeOnAStraightLineIsSmoothed) {
  Toolpath toolpath;
  toolpath.source = "feed change";
  toolpath.waypoints = {PaperWaypoint(560, 20, 705, 5, -25, 0, 1),
                        PaperWaypoint(575, 20, 705, 5, -25, 0, 2),
                        PaperWaypoint(590, 20, 705, 5, -25, 0, 3)};
  toolpath.waypoints[1].feed = 0.1;
  toolpath.waypoints[2].feed = 0.03;
  const Planned r = PlanAndSample(toolpath, PaperCell().cell->motion, 0.001);
  ExpectAllFinite(r.samples);
  ASSERT_EQ(r.plan.blends.size(), 1u);
  EXPECT_LT(Summarize(r.plan, r.samples).corners[0].deviation, 1e-6);
}

TEST(PlannerTest, UnreachablePosesAreResultsAndTheRestIsPlanned) {
  // Waypoints 2 and 3 are out of reach; the path comes back at waypoint 4.
  Toolpath toolpath;
  toolpath.source = "far.csv";
  toolpath.waypoints = {
      PaperWaypoint(570, 20, 705, 5, -25, 0, 1), PaperWaypoint(590, 20, 705, 5, -25, 0, 2),
      PaperWaypoint(3000, 0, 700, 0, 0, 0, 3),   PaperWaypoint(3000, 100, 700, 0, 0, 0, 4),
      PaperWaypoint(590, 40, 705, 5, -25, 0, 5), PaperWaypoint(570, 40, 705, 5, -25, 0, 6),
      PaperWaypoint(570, 25, 705, 5, -25, 0, 7)};
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, PaperCell().cell->motion);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->moves[0].reachable);
  EXPECT_FALSE(plan->moves[1].reachable);
  EXPECT_FALSE(plan->moves[2].reachable);
  EXPECT_FALSE(plan->moves[3].reachable);
  EXPECT_TRUE(plan->moves[4].reachable);
  EXPECT_FALSE(plan->waypoints[2].reachable);
  EXPECT_TRUE(plan->waypoints[4].reachable);
  int unreachable_notes = 0;
  for (const PlanNote& n : plan->notes) {
    if (n.kind == PlanNoteKind::kUnreachable) {
      ++unreachable_notes;
      EXPECT_TRUE(n.source_line == 3 || n.source_line == 4) << n.message;
    }
  }
  EXPECT_GE(unreachable_notes, 2);
  // Only the corner between the two reachable moves at the end is blended.
  ASSERT_EQ(plan->blends.size(), 1u);
  EXPECT_EQ(plan->blends[0].waypoint, 5);
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, 0.004);
  ASSERT_TRUE(samples.ok());
  int unreachable = 0;
  for (const JointSample& s : *samples) {
    ASSERT_TRUE(s.joints.q.allFinite());
    if (s.flags & kSampleUnreachable) {
      ++unreachable;
      EXPECT_TRUE(s.move >= 1 && s.move <= 3) << s.t;
    } else if (s.blend < 0 && (s.move == 4 || s.move == 5 || s.move == 0)) {
      EXPECT_LT(s.deviation, 1e-6) << s.t;
    }
  }
  EXPECT_GT(unreachable, 10);
}

TEST(PlannerTest, DegenerateInputsAreClearErrors) {
  const MotionOptions options = PaperCell().cell->motion;
  Toolpath one;
  one.source = "one.csv";
  one.waypoints = {PaperWaypoint(570, 20, 705, 5, -25, 0, 4)};
  absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, one, options);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(plan.status().message().find("two distinct poses"), std::string::npos);

  Toolpath same = one;
  same.waypoints.push_back(same.waypoints[0]);
  EXPECT_FALSE(PlanToolpath(PaperCell().context, same, options).ok());

  Toolpath nan = one;
  nan.waypoints.push_back(
      PaperWaypoint(std::numeric_limits<double>::quiet_NaN(), 0, 700, 0, 0, 0, 5));
  EXPECT_FALSE(PlanToolpath(PaperCell().context, nan, options).ok());

  MotionOptions bad = options;
  bad.tolerance = -1;
  plan = PlanToolpath(PaperCell().context, PaperToolpath("table3.csv"), bad);
  ASSERT_FALSE(plan.ok());
  EXPECT_NE(plan.status().message().find("tolerance must be > 0"), std::string::npos);
  EXPECT_FALSE(SampleTrajectory(
                   *PlanToolpath(PaperCell().context, PaperToolpath("table1.csv"), options), 0.0)
                   .ok());
}

// Corners are blended on several threads; the plan must not depend on how many (bit for
// bit), with skipped corners around an unreachable stretch and notes from both ends.
TEST(PlannerTest, PlanDoesNotDependOnThePlanningThreads) {
  Toolpath toolpath;
  toolpath.source = "zigzag.csv";
  for (int i = 0; i < 400; ++i) {
    const double x = 560 + 2.0 * (i % 20), y = 10 + 0.5 * (i / 20);
    toolpath.waypoints.push_back(
        i >= 200 && i < 203 ? PaperWaypoint(3000, 0, 700, 0, 0, 0, i + 1)
                            : PaperWaypoint(x, y, 704 + (i % 3), 5, -30 + (i % 7), 10, i + 1));
  }
  MotionOptions options = PaperCell().cell->motion;
  options.tolerance = 0.05e-3;
  std::vector<MotionPlan> plans;
  for (int threads : {1, 2, 3, 16}) {
    options.planning_threads = threads;
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    plans.push_back(std::move(*plan));
  }
  const MotionPlan& one = plans.front();
  // 380 corners, 20 of them the rows' reversals (which rest: reversal_rest.h), some beside
  // the unreachable stretch.
  ASSERT_GT(one.blends.size(), 250u);
  ASSERT_FALSE(one.notes.empty());
  for (const MotionPlan& p : plans) {
    ASSERT_EQ(p.blends.size(), one.blends.size());
    for (size_t b = 0; b < one.blends.size(); ++b) ExpectSameBlend(p.blends[b], one.blends[b]);
    ASSERT_EQ(p.notes.size(), one.notes.size());
    for (size_t n = 0; n < one.notes.size(); ++n)
      EXPECT_EQ(p.notes[n].message, one.notes[n].message);
  }
  options.planning_threads = 0;
  EXPECT_EQ(PlanToolpath(PaperCell().context, toolpath, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// A dense zig-zag of `count` waypoints over the paper blank (0.5 mm to 2 mm moves, the axis
// tilting), with repeated poses and an unreachable stretch every 1,500 waypoints: several
// planning steps, notes of every kind the walk makes, restarts after unreachable stretches.
Toolpath LongZigZag(int count) {
  Toolpath toolpath;
  toolpath.source = "long_zigzag.csv";
  for (int i = 0; i < count; ++i) {
    const double x = 560 + 2.0 * (i % 20), y = 10 + 0.5 * ((i / 20) % 60);
    if (i % 1500 >= 700 && i % 1500 < 703) {
      toolpath.waypoints.push_back(PaperWaypoint(3000, 0, 700, 0, 0, 0, i + 1));
    } else if (i % 1500 >= 100 && i % 1500 < 500) {
      // A dense helix in 0.1 mm chords, 3 mm radius: a dense curve (dense_curve.h).
      const double theta = 0.1 / 3.0 * (i % 1500);
      toolpath.waypoints.push_back(PaperWaypoint(580 + 3 * std::cos(theta),
                                                 25 + 3 * std::sin(theta), 704 + 0.002 * (i % 1500),
                                                 5, -30, 10, i + 1));
    } else if (i % 1500 >= 900 && i % 1500 < 1300) {
      // Rows of 2 mm chords, back and forth, with 0.06 mm step-over links: rests
      // (reversal_rest.h).
      const int j = i % 1500 - 900, row = j / 20, c = j % 20;
      toolpath.waypoints.push_back(PaperWaypoint(560 + 2.0 * (row % 2 == 0 ? c : 19 - c),
                                                 10 + 0.06 * row, 704, 5, -30, 10, i + 1));
    } else {
      toolpath.waypoints.push_back(PaperWaypoint(x, y, 704 + (i % 3), 5, -30 + (i % 7), 10, i + 1));
    }
    if (i % 997 == 5) toolpath.waypoints.push_back(toolpath.waypoints.back());  // repeated
  }
  return toolpath;
}

void ExpectSameWaypoint(const PlanWaypoint& a, const PlanWaypoint& b) {
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.source_index, b.source_index);
  EXPECT_EQ(a.tau, b.tau);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.reachable, b.reachable);
  EXPECT_EQ(a.stop, b.stop);
  if (a.reachable) {
    EXPECT_EQ(a.anchor.q, b.anchor.q);
  }
}

// The incremental planner keeps a bounded stretch of the whole plan, bit for bit, as it
// plans ahead of a moving time and releases behind it; the notes are the whole plan's.
TEST(IncrementalPlannerTest, KeepsABoundedStretchOfTheWholePlanBitForBit) {
  const Toolpath toolpath = LongZigZag(5000);
  const MotionOptions options = PaperCell().cell->motion;
  absl::StatusOr<MotionPlan> whole = PlanToolpath(PaperCell().context, toolpath, options);
  ASSERT_TRUE(whole.ok()) << whole.status();
  // The path has dense curves made of knots and reversals that rest, whose decisions run
  // along the path: the stretches of the incremental planner must not change them.
  int knots = 0, rests = 0;
  for (const CornerBlend& b : whole->blends) knots += b.knot_end;
  for (const PlanWaypoint& w : whole->waypoints) rests += w.stop == StopKind::kExactStop;
  EXPECT_GE(knots, 50);
  EXPECT_GE(rests, 10);
  absl::StatusOr<std::unique_ptr<IncrementalPlanner>> made =
      IncrementalPlanner::Create(PaperCell().context, toolpath, options);
  ASSERT_TRUE(made.ok()) << made.status();
  IncrementalPlanner& planner = **made;
  const MotionPlan& kept = planner.plan();
  EXPECT_EQ(kept.waypoint_count, whole->waypoint_count);
  // The feed schedule knows its duration at the end (pass 1 a lower bound).
  EXPECT_EQ(kept.duration(), std::numeric_limits<double>::infinity());
  EXPECT_LE(kept.duration_lower_bound(), whole->duration());
  EXPECT_TRUE(kept.waypoints.empty());  // pass 1 keeps nothing per waypoint

  size_t most_kept = 0;
  int checked_waypoints = 0, checked_blends = 0;
  const double step = whole->duration() / 97;
  for (double t = 0; t <= whole->duration() + step; t += step) {
    planner.Release(t);
    ASSERT_TRUE(planner.PlanUntil(t).ok());
    EXPECT_GT(planner.covered(), t);
    ASSERT_FALSE(kept.waypoints.empty());
    if (kept.first_waypoint > 0) {
      EXPECT_LE(kept.waypoint(kept.first_waypoint).time, t);
    }
    most_kept = std::max(most_kept, kept.waypoints.size());
    ASSERT_EQ(kept.moves.size() + 1, kept.waypoints.size());
    // What samples before covered() use is final (waypoints beyond may not be walked yet).
    // Waypoint times are the plan's nominal time, which the schedule has committed up to
    // committed_x() (≤ the real time covered).
    const double final_time = planner.covered() == std::numeric_limits<double>::infinity()
                                  ? planner.covered()
                                  : kept.schedule.committed_x();
    for (size_t j = 0; j < kept.waypoints.size() && kept.waypoints[j].time <= final_time; ++j) {
      const int i = kept.first_waypoint + static_cast<int>(j);
      SCOPED_TRACE(i);
      ExpectSameWaypoint(kept.waypoints[j], whole->waypoints[static_cast<size_t>(i)]);
      if (j + 1 < kept.waypoints.size()) {
        EXPECT_EQ(kept.moves[j].reachable, whole->moves[static_cast<size_t>(i)].reachable);
        EXPECT_EQ(kept.moves[j].duration, whole->moves[static_cast<size_t>(i)].duration);
      }
      ++checked_waypoints;
    }
    ASSERT_LE(kept.first_blend + kept.blends.size(), whole->blends.size());
    for (size_t j = 0; j < kept.blends.size(); ++j) {
      ExpectSameBlend(kept.blends[j], whole->blends[kept.first_blend + j]);
      ++checked_blends;
    }
    // The blends kept begin with the first one a sample at t can be in.
    if (kept.first_blend > 0) {
      EXPECT_LT(whole->blends[static_cast<size_t>(kept.first_blend - 1)].t_end(), t);
    }
  }
  EXPECT_EQ(planner.covered(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(kept.duration(), whole->duration());
  EXPECT_EQ(planner.blends_made(), static_cast<int>(whole->blends.size()));
  EXPECT_GT(checked_waypoints, whole->waypoint_count);
  EXPECT_GT(checked_blends, static_cast<int>(whole->blends.size()) / 2);
  // Bounded: a few planning steps of 1,024 waypoints, not the 5,000 of the path.
  EXPECT_LE(most_kept, 3u * 1024u);
  // The notes, in toolpath order, are the whole plan's: dropped poses, unreachable moves
  // and waypoints, configuration changes.
  const std::vector<PlanNote> a = InToolpathOrder(kept.notes), b = InToolpathOrder(whole->notes);
  ASSERT_EQ(a.size(), b.size());
  int dropped = 0, unreachable = 0;
  for (size_t n = 0; n < a.size(); ++n) {
    EXPECT_EQ(a[n].kind, b[n].kind);
    EXPECT_EQ(a[n].waypoint, b[n].waypoint);
    EXPECT_EQ(a[n].move, b[n].move);
    EXPECT_EQ(a[n].value, b[n].value);
    EXPECT_EQ(a[n].message, b[n].message);
    dropped += a[n].kind == PlanNoteKind::kDroppedPose;
    unreachable += a[n].kind == PlanNoteKind::kUnreachable;
  }
  EXPECT_GE(dropped, 5);
  EXPECT_GE(unreachable, 6);

  // Samples from the incremental plan, planned just ahead of each, are the whole plan's.
  absl::StatusOr<std::unique_ptr<IncrementalPlanner>> again =
      IncrementalPlanner::Create(PaperCell().context, toolpath, options);
  ASSERT_TRUE(again.ok());
  ASSERT_TRUE((*again)->PlanUntil(0).ok());
  TrajectorySampler incremental((*again)->plan(), options.period);
  TrajectorySampler reference(*whole, options.period);
  JointSample x, y;
  size_t n = 0;
  while (!incremental.done()) {
    if (!(incremental.next_time() < (*again)->covered())) {
      (*again)->Release(incremental.next_time() - options.period);
      ASSERT_TRUE((*again)->PlanUntil(incremental.next_time()).ok());
    }
    ASSERT_TRUE(incremental.Next(&x));
    ASSERT_TRUE(reference.Next(&y));
    ASSERT_EQ(x.t, y.t);
    ASSERT_EQ(x.joints.q, y.joints.q) << "sample " << n;
    ASSERT_EQ(x.joints.a, y.joints.a) << "sample " << n;
    ASSERT_EQ(x.move, y.move);
    ASSERT_EQ(x.blend, y.blend);
    ASSERT_EQ(x.source_line, y.source_line);
    ASSERT_EQ(x.flags, y.flags);
    ++n;
  }
  EXPECT_FALSE(reference.Next(&y));
  EXPECT_EQ(n, reference.size());
}

// Pass 1 checks the whole toolpath: a bad pose anywhere (here far beyond the first
// planning step) fails Create with PlanToolpath's error, before anything is planned; an
// interrupt stops PlanUntil.
TEST(IncrementalPlannerTest, BadInputFailsBeforeAnythingIsPlannedAndTheInterruptStopsIt) {
  const MotionOptions options = PaperCell().cell->motion;
  Toolpath toolpath = LongZigZag(3000);
  toolpath.waypoints[2800].p.y() = std::numeric_limits<double>::quiet_NaN();
  const absl::Status whole = PlanToolpath(PaperCell().context, toolpath, options).status();
  const absl::Status incremental =
      IncrementalPlanner::Create(PaperCell().context, toolpath, options).status();
  EXPECT_EQ(incremental.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(incremental, whole);
  EXPECT_NE(incremental.message().find("waypoint 2800 (line 2798) is not finite"),
            std::string::npos)
      << incremental;

  MotionOptions bad = options;
  bad.angular_feed = 0;
  EXPECT_EQ(IncrementalPlanner::Create(PaperCell().context, LongZigZag(10), bad).status(),
            PlanToolpath(PaperCell().context, LongZigZag(10), bad).status());

  const Toolpath good = LongZigZag(3000);
  const Interrupt fired(Interrupt::Clock::now());
  EXPECT_EQ(IncrementalPlanner::Create(PaperCell().context, good, options, &fired).status().code(),
            absl::StatusCode::kDeadlineExceeded);
  std::atomic<bool> cancel{false};
  const Interrupt cancellable(Interrupt::Clock::time_point::max(), &cancel);
  absl::StatusOr<std::unique_ptr<IncrementalPlanner>> planner =
      IncrementalPlanner::Create(PaperCell().context, good, options, &cancellable);
  ASSERT_TRUE(planner.ok());
  ASSERT_TRUE((*planner)->PlanUntil(0).ok());
  cancel = true;
  std::this_thread::sleep_for(std::chrono::milliseconds(2));  // past the cancel poll interval
  EXPECT_EQ((*planner)->PlanUntil((*planner)->plan().duration() / 2).code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace cellpath::core
