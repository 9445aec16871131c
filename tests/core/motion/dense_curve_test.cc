// Dense curves and rests at reversals (core/motion/dense_curve.h, reversal_rest.h): a dense
// helix becomes one C2 curve of knot-to-knot blends, each within the tolerance and meeting
// its neighbour in time and joint state exactly; a zig-zag's row ends rest where their blends
// would crawl, while an isolated reversal and the paper's corners keep their blends; the
// paper's plan (as_programmed) has neither.

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include "core/motion/planner.h"
#include "paper_cell.h"

namespace cellpath::core {
namespace {

using testing::PaperCell;
using testing::PaperToolpath;
using testing::PaperWaypoint;

// A helix of `chord` mm chords, 20 mm radius, rising 2 mm a turn, its tool axis wobbling 8°.
Toolpath Helix(double chord, int count) {
  Toolpath toolpath;
  toolpath.source = "helix.csv";
  for (int i = 0; i < count; ++i) {
    const double theta = chord / 20.0 * i;
    toolpath.waypoints.push_back(
        PaperWaypoint(580 + 20 * std::cos(theta), 20 + 20 * std::sin(theta),
                      704 + theta / std::numbers::pi, 5 + 8 * std::sin(3 * theta), -30, 10, i + 1));
  }
  return toolpath;
}

// Rows of `chord` mm along x, back and forth, 0.06 mm apart (a finishing zig-zag).
Toolpath ZigZag(double chord, int per_row, int rows) {
  Toolpath toolpath;
  toolpath.source = "zigzag.csv";
  int line = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < per_row; ++c) {
      const double x = 560 + chord * (r % 2 == 0 ? c : per_row - 1 - c);
      const double z = 704 + 0.2 * std::sin(0.05 * line);
      ++line;
      toolpath.waypoints.push_back(PaperWaypoint(x, 10 + 0.06 * r, z, 5, -30, 10, line));
    }
  }
  return toolpath;
}

MotionPlan Plan(const Toolpath& toolpath, double feed_mm_s, bool as_programmed = false) {
  MotionOptions options = PaperCell().cell->motion;
  options.feed = feed_mm_s * 1e-3;
  options.as_programmed = as_programmed;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
  EXPECT_TRUE(plan.ok()) << plan.status();
  return plan.ok() ? std::move(*plan) : MotionPlan{};
}

TEST(DenseCurveTest, ADenseHelixIsOneC2CurveOfKnotToKnotBlends) {
  for (double feed : {50.0, 150.0, 300.0}) {
    SCOPED_TRACE(feed);
    const MotionPlan plan = Plan(Helix(0.1, 4000), feed);
    ASSERT_GT(plan.blends.size(), 20u);
    int knots = 0;
    for (size_t b = 0; b < plan.blends.size(); ++b) {
      const CornerBlend& blend = plan.blends[b];
      EXPECT_TRUE(blend.within_tolerance);
      EXPECT_LE(blend.deviation, plan.options.tolerance);
      EXPECT_LE(blend.angular_deviation, plan.options.angular_tolerance);
      if (!blend.knot_end) continue;
      ++knots;
      // The next corner's blend starts at the knot, in time and joint state exactly: the
      // joint trajectory is C2 there.
      ASSERT_LT(b + 1, plan.blends.size());
      const CornerBlend& next = plan.blends[b + 1];
      EXPECT_TRUE(next.knot_start);
      EXPECT_EQ(next.waypoint, blend.waypoint + 1);
      EXPECT_EQ(next.t_start(), blend.t_end());
      EXPECT_EQ(next.start.q, blend.end.q);
      EXPECT_EQ(next.start.v, blend.end.v);
      EXPECT_EQ(next.start.a, blend.end.a);
      // The knot is at the middle of the move between the two corners.
      const double middle =
          0.5 * (plan.waypoint(blend.waypoint).time + plan.waypoint(blend.waypoint + 1).time);
      EXPECT_DOUBLE_EQ(blend.t_end(), middle);
    }
    // A knot-to-knot blend must stay within what the joined chords (dense_stretch.h) left of
    // the tolerance; where it does not, the knot is not made and its corners are blended the
    // paper's way. At least a quarter are made here.
    EXPECT_GE(4 * knots, static_cast<int>(plan.blends.size()));
  }
}

TEST(DenseCurveTest, ThePapersPlanHasNoKnotsAndNoRests) {
  for (const Toolpath& toolpath : {Helix(0.1, 2000), ZigZag(2, 20, 10)}) {
    const MotionPlan plan = Plan(toolpath, 100, /*as_programmed=*/true);
    for (const CornerBlend& blend : plan.blends) {
      EXPECT_FALSE(blend.knot_start || blend.knot_end);
      EXPECT_DOUBLE_EQ(blend.t_start(), blend.t_center - 0.5 * blend.duration);
    }
    for (const PlanWaypoint& w : plan.waypoints) EXPECT_EQ(w.stop, StopKind::kNone);
  }
}

TEST(ReversalRestTest, AZigZagsRowEndsRestWhereTheirBlendsWouldCrawl) {
  const int per_row = 20, rows = 12;
  const MotionPlan plan = Plan(ZigZag(2, per_row, rows), 50);
  int rests = 0;
  for (int k = 1; k + 1 < plan.waypoint_count; ++k) {
    const PlanWaypoint& w = plan.waypoint(k);
    // A row's last point and the next row's first: the 0.06 mm step-over link between them
    // turns the tip back.
    const int in_row = w.source_index % per_row;
    const bool row_end = in_row == per_row - 1 || in_row == 0;
    if (w.stop == StopKind::kExactStop) {
      ++rests;
      EXPECT_TRUE(row_end) << "waypoint " << k;
      for (const CornerBlend& blend : plan.blends) EXPECT_NE(blend.waypoint, k);
    }
  }
  // Both corners of each of the rows - 1 links rest.
  EXPECT_EQ(rests, 2 * (rows - 1));
}

TEST(ReversalRestTest, AnIsolatedReversalAndThePapersCornersKeepTheirBlends) {
  Toolpath reversal;
  reversal.source = "reversal.csv";
  reversal.waypoints = {PaperWaypoint(560, 0, 704, 5, -30, 10, 1),
                        PaperWaypoint(590, 0, 704, 5, -30, 10, 2),
                        PaperWaypoint(560, 0.5, 704, 5, -30, 10, 3)};
  const MotionPlan isolated = Plan(reversal, 80);
  EXPECT_EQ(isolated.waypoint(1).stop, StopKind::kNone);
  EXPECT_EQ(isolated.blends.size(), 1u);
  for (const char* name : {"table2a.csv", "table2b.csv", "table3.csv"}) {
    for (double feed : {80.0, 200.0, 400.0}) {
      SCOPED_TRACE(name);
      const MotionPlan plan = Plan(PaperToolpath(name), feed);
      for (const PlanWaypoint& w : plan.waypoints) EXPECT_EQ(w.stop, StopKind::kNone);
    }
  }
}

}  // namespace
}  // namespace cellpath::core
