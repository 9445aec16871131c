// Issue 11: the default plan holds every joint's velocity, acceleration and jerk limit on
// every path of the acceptance table (bench/motion_cases.h: the paper's tables at their feeds
// and at 200 and 400 mm/s, a 0.25 mm-chord arc, a 0.1 mm-chord helix with a turning tool
// axis, a reversal, a re-orientation in place, the deburring cell's programs, the dense
// zig-zag, real NX CL files), between samples too (a 0.25 ms scan of the analytic plan), at
// the cell's limits and at half its accelerations and jerks; never faster than the
// programmed feed; within the tolerance by FK. The paper's plan (as_programmed) breaks the
// limits on several of them: the scan finds it, so the test can fail.

#include <string>

#include <gtest/gtest.h>
#include "absl/strings/str_format.h"
#include "bench/motion_cases.h"
#include "core/validate/limit_scan.h"

namespace cellpath::core {
namespace {

struct Cells {
  std::unique_ptr<bench::CaseCell> paper, deburring;
};

const Cells& LoadedCells(bool half) {
  static Cells* full = nullptr;
  static Cells* halved = nullptr;
  Cells*& c = half ? halved : full;
  if (c == nullptr) {
    c = new Cells;
    c->paper = bench::LoadCaseCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper", half);
    c->deburring = bench::LoadCaseCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/deburring", half);
  }
  return *c;
}

std::string Describe(const LimitScan& scan, const MotionPlan& plan) {
  std::string out;
  for (const LimitExcess& e : scan.excesses) {
    out += absl::StrFormat("\n  %s %s at %.4f-%.4f s: %.1f / %.1f (move %d)", EventKindName(e.kind),
                           plan.context.robot->joints()[e.joint].name, e.t_start, e.t_end, e.peak,
                           e.limit, e.move);
    if (out.size() > 2000) break;
  }
  return out;
}

void ExpectLimitsHeld(bool half) {
  const Cells& cells = LoadedCells(half);
  ASSERT_NE(cells.paper, nullptr);
  const std::vector<bench::MotionCase> cases = bench::AcceptanceCases(
      CELLPATH_SOURCE_DIR, CELLPATH_SHARED_DIR, *cells.paper, cells.deburring.get());
  ASSERT_GE(cases.size(), 25u);
  int paper_breaks = 0;
  for (const bench::MotionCase& c : cases) {
    SCOPED_TRACE(c.name);
    // Under the sanitizers (CELLPATH_SLOWDOWN > 1) the two 10,000-move zig-zags would take
    // minutes each: the Release run checks them.
    if (CELLPATH_SLOWDOWN > 1 && c.name.rfind("zigzag", 0) == 0) continue;
    PlanContext context = c.cell->context;
    context.X_BP = c.X_BP;
    MotionOptions options = c.options;
    absl::StatusOr<MotionPlan> plan = PlanToolpath(context, c.toolpath, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    absl::StatusOr<LimitScan> scan = ScanPlanLimits(*plan);
    ASSERT_TRUE(scan.ok()) << scan.status();
    EXPECT_TRUE(scan->excesses.empty()) << Describe(*scan, *plan);
    // The tip's speed in a blend is bounded at three points per third with a 0.2% margin.
    EXPECT_LE(scan->feed_ratio, 1.002);
    EXPECT_LE(scan->max_deviation, options.tolerance * (1 + 1e-9));
    for (const CornerBlend& b : plan->blends) {
      EXPECT_TRUE(b.within_tolerance) << "corner at waypoint " << b.waypoint;
    }
    // The slow-downs are stretches: far fewer than the corners.
    int slowdowns = 0;
    for (const PlanNote& n : plan->notes) slowdowns += n.kind == PlanNoteKind::kFeedReduced;
    EXPECT_LE(slowdowns, 3 + static_cast<int>(plan->blends.size()) / 2);
    // The paper's plan of the same path, for contrast.
    options.as_programmed = true;
    absl::StatusOr<MotionPlan> paper = PlanToolpath(context, c.toolpath, options);
    ASSERT_TRUE(paper.ok()) << paper.status();
    absl::StatusOr<LimitScan> paper_scan = ScanPlanLimits(*paper);
    ASSERT_TRUE(paper_scan.ok());
    paper_breaks += paper_scan->excesses.empty() ? 0 : 1;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GE(paper_breaks, 8) << "the scan must see what the paper's plan breaks";
}

TEST(LimitsByConstructionTest, EveryCaseHoldsTheCellsLimitsBetweenSamples) {
  ExpectLimitsHeld(false);
}

TEST(LimitsByConstructionTest, EveryCaseHoldsHalfTheLimitsToo) { ExpectLimitsHeld(true); }

// Where no limit binds, the schedule changes the timing only: the corners are the paper's
// (T_C of Eq. 17, the same measured deviations), as the paper's tables print them.
TEST(LimitsByConstructionTest, ThePapersCornersAreKeptWhereNoLimitBinds) {
  const Cells& cells = LoadedCells(false);
  for (const char* table : {"table1", "table2a", "table2b", "table3"}) {
    SCOPED_TRACE(table);
    absl::StatusOr<Toolpath> t =
        ReadToolpath(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/" + table + ".csv",
                     ToolpathFormat::kPoseCsv);
    ASSERT_TRUE(t.ok());
    MotionOptions options = bench::CaseOptions(*cells.paper, *t);
    absl::StatusOr<MotionPlan> scheduled = PlanToolpath(cells.paper->context, *t, options);
    options.as_programmed = true;
    absl::StatusOr<MotionPlan> paper = PlanToolpath(cells.paper->context, *t, options);
    ASSERT_TRUE(scheduled.ok() && paper.ok());
    ASSERT_EQ(scheduled->blends.size(), paper->blends.size());
    for (size_t i = 0; i < paper->blends.size(); ++i) {
      const CornerBlend &a = scheduled->blends[i], &b = paper->blends[i];
      EXPECT_NEAR(a.duration_eq17, b.duration_eq17, 1e-9 * b.duration_eq17);
      EXPECT_NEAR(a.duration, b.duration, 1e-3 * b.duration);
      EXPECT_NEAR(a.deviation, b.deviation, 0.02 * b.tolerance);
    }
  }
}

}  // namespace
}  // namespace cellpath::core
