// Stops in a program (issue 12: G4 dwells, M0/M1 stops, tool changes, exact-stop mode as
// the readers mark them on Waypoint::stop): the corner is not blended, the tool comes to rest
// at the waypoint's pose, waits the dwell, and starts again from rest; the joint limits hold
// between samples all the same, in the feed schedule and as programmed.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/motion/sampler.h"
#include "core/validate/limit_scan.h"
#include "tests/core/motion/paper_cell.h"

namespace cellpath::core {
namespace {

using testing::PaperCell;
using testing::PaperToolpath;
using testing::PaperWaypoint;

MotionOptions Options(bool as_programmed) {
  MotionOptions o = PaperCell().cell->motion;
  o.as_programmed = as_programmed;
  return o;
}

MotionPlan Plan(const Toolpath& toolpath, bool as_programmed) {
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, Options(as_programmed));
  EXPECT_TRUE(plan.ok()) << plan.status();
  return plan.ok() ? std::move(*plan) : MotionPlan{};
}

bool HasBlendAt(const MotionPlan& plan, int waypoint) {
  for (const CornerBlend& b : plan.blends) {
    if (b.waypoint == waypoint) return true;
  }
  return false;
}

// The samples at rest at cleaned waypoint k's pose: their first and last time (NaN if none).
struct Rest {
  double t_first = std::nan(""), t_last = std::nan("");
  int samples = 0;
};
Rest RestAt(const MotionPlan& plan, int k, double period) {
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(plan, period);
  EXPECT_TRUE(samples.ok()) << samples.status();
  Rest rest;
  if (!samples.ok()) return rest;
  const PlanWaypoint& w = plan.waypoints[static_cast<size_t>(k)];
  for (const JointSample& s : *samples) {
    const bool there = (s.p - w.p).norm() < 1e-7 && s.joints.v.norm() < 1e-6;
    if (!there) continue;
    if (rest.samples == 0) rest.t_first = s.t;
    rest.t_last = s.t;
    ++rest.samples;
  }
  return rest;
}

// A stop without a dwell touches rest for an instant: the sample nearest the waypoint's pose
// is within `distance` of it and its tip moves slower than `speed`.
void ExpectPassesAtRest(const MotionPlan& plan, int k, double period, double distance,
                        double speed) {
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(plan, period);
  ASSERT_TRUE(samples.ok()) << samples.status();
  const PlanWaypoint& w = plan.waypoints[static_cast<size_t>(k)];
  const JointSample* nearest = nullptr;
  for (const JointSample& s : *samples) {
    if (nearest == nullptr || (s.p - w.p).norm() < (nearest->p - w.p).norm()) nearest = &s;
  }
  ASSERT_NE(nearest, nullptr);
  EXPECT_LT((nearest->p - w.p).norm(), distance) << "waypoint " << k;
  EXPECT_LT(nearest->feed, speed) << "waypoint " << k << " at " << nearest->t << " s";
}

class StopsTest : public ::testing::TestWithParam<bool> {};  // as_programmed

// A program stop at corner 2 of Table 3: no blend there, the tool at rest on the corner's
// pose, no limit exceeded anywhere between samples, the other corners blended as without it.
TEST_P(StopsTest, AStopIsNotBlendedAndTheToolRestsOnItsPose) {
  const bool as_programmed = GetParam();
  Toolpath toolpath = PaperToolpath("table3.csv");
  ASSERT_GE(toolpath.waypoints.size(), 5u);
  const MotionPlan free = Plan(toolpath, as_programmed);
  ASSERT_TRUE(HasBlendAt(free, 2));
  toolpath.waypoints[2].stop = StopKind::kProgramStop;
  const MotionPlan stopped = Plan(toolpath, as_programmed);
  EXPECT_FALSE(HasBlendAt(stopped, 2));
  EXPECT_EQ(stopped.blends.size() + 1, free.blends.size());
  EXPECT_GT(stopped.duration(), free.duration());
  ExpectPassesAtRest(stopped, 2, 0.5e-3, 2e-6, 1e-3);
  absl::StatusOr<LimitScan> scan = ScanPlanLimits(stopped);
  ASSERT_TRUE(scan.ok()) << scan.status();
  if (!as_programmed) {
    EXPECT_TRUE(scan->excesses.empty());
  }
  EXPECT_LE(scan->max_deviation, stopped.options.tolerance * (1 + 1e-9));
}

// A dwell adds exactly its time, at rest on the pose: the plan with a 1.5 s dwell lasts 1.5 s
// longer than the one with the same stop and no dwell, and the samples rest there that long.
TEST_P(StopsTest, ADwellAddsExactlyItsTimeAtRest) {
  const bool as_programmed = GetParam();
  Toolpath toolpath = PaperToolpath("table3.csv");
  toolpath.waypoints[3].stop = StopKind::kDwell;
  const MotionPlan touch = Plan(toolpath, as_programmed);
  toolpath.waypoints[3].dwell = 1.5;
  const MotionPlan dwell = Plan(toolpath, as_programmed);
  EXPECT_NEAR(dwell.duration() - touch.duration(), 1.5, 1e-9);
  EXPECT_NEAR(dwell.programmed_duration() - touch.programmed_duration(), 1.5, 1e-12);
  const double period = 1e-3;
  const Rest rest = RestAt(dwell, 3, period);
  ASSERT_GE(rest.samples, 2);
  EXPECT_NEAR(rest.t_last - rest.t_first, 1.5, 2 * period);
  absl::StatusOr<LimitScan> scan = ScanPlanLimits(dwell);
  ASSERT_TRUE(scan.ok()) << scan.status();
  if (!as_programmed) {
    EXPECT_TRUE(scan->excesses.empty());
  }
}

// Dwells at the first and the last waypoint: time at rest before the first move and after
// the last one.
TEST_P(StopsTest, DwellsAtTheStartAndTheEnd) {
  const bool as_programmed = GetParam();
  Toolpath toolpath = PaperToolpath("table3.csv");
  const MotionPlan plain = Plan(toolpath, as_programmed);
  toolpath.waypoints.front().stop = StopKind::kDwell;
  toolpath.waypoints.front().dwell = 0.75;
  toolpath.waypoints.back().stop = StopKind::kDwell;
  toolpath.waypoints.back().dwell = 0.5;
  const MotionPlan dwells = Plan(toolpath, as_programmed);
  EXPECT_NEAR(dwells.duration() - plain.duration(), 1.25, 1e-9);
  const Rest first = RestAt(dwells, 0, 1e-3);
  EXPECT_NEAR(first.t_first, 0.0, 1e-12);
  EXPECT_GE(first.t_last, 0.75 - 1e-3);
  const Rest last = RestAt(dwells, static_cast<int>(dwells.waypoints.size()) - 1, 1e-3);
  EXPECT_NEAR(last.t_last, dwells.duration(), 1e-9);
  EXPECT_GE(last.t_last - last.t_first, 0.5 - 1e-3);
}

// Exact-stop mode on every waypoint of a dense path (moves of 0.4 mm, a single step of the
// schedule's limits each): every move starts and ends at rest and still moves at a sensible
// pace, within the limits; no corner is blended.
TEST_P(StopsTest, ExactStopOnEveryDenseWaypointStillMoves) {
  const bool as_programmed = GetParam();
  Toolpath toolpath;
  toolpath.source = "exact_stop";
  for (int i = 0; i <= 40; ++i) {
    Waypoint w = PaperWaypoint(560 + 0.4 * i, 10 + (i % 2) * 0.4, 704, 5, -30, 10, i + 1);
    w.stop = StopKind::kExactStop;
    toolpath.waypoints.push_back(w);
  }
  const MotionPlan plan = Plan(toolpath, as_programmed);
  EXPECT_TRUE(plan.blends.empty());
  // 40 moves from rest to rest: slower than the feed, but not a crawl (a second at most).
  EXPECT_LT(plan.duration(), 40.0);
  for (int k : {1, 17, 39}) ExpectPassesAtRest(plan, k, 0.5e-3, 2e-6, 1e-3);
  absl::StatusOr<LimitScan> scan = ScanPlanLimits(plan);
  ASSERT_TRUE(scan.ok()) << scan.status();
  if (!as_programmed) {
    EXPECT_TRUE(scan->excesses.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(BothPlans, StopsTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? "AsProgrammed" : "Scheduled";
                         });

// A dwell on a repeated pose (G4 after the move that reached it) is the kept waypoint's:
// the same plan as the dwell written on it; each repeat is dropped with a note, trailing ones
// too (issue 12: "trailing repeated poses are dropped without the documented note").
TEST(StopsTest, RepeatedPosesPassTheirStopOnAndAreNotedToTheEnd) {
  Toolpath written = PaperToolpath("table3.csv");
  written.waypoints[2].stop = StopKind::kDwell;
  written.waypoints[2].dwell = 1.0;
  Toolpath repeated = PaperToolpath("table3.csv");
  for (int r = 0; r < 2; ++r) {
    Waypoint w = repeated.waypoints[2];
    w.stop = StopKind::kDwell;
    w.dwell = 0.5;
    repeated.waypoints.insert(repeated.waypoints.begin() + 3, w);
  }
  const int last = static_cast<int>(repeated.waypoints.size()) - 1;
  repeated.waypoints.push_back(repeated.waypoints.back());
  repeated.waypoints.push_back(repeated.waypoints.back());
  for (bool as_programmed : {false, true}) {
    SCOPED_TRACE(as_programmed);
    const MotionPlan a = Plan(written, as_programmed);
    const MotionPlan b = Plan(repeated, as_programmed);
    EXPECT_EQ(a.waypoint_count, b.waypoint_count);
    EXPECT_NEAR(a.duration(), b.duration(), 1e-9);
    std::vector<int> dropped;
    for (const PlanNote& n : b.notes) {
      if (n.kind == PlanNoteKind::kDroppedPose) dropped.push_back(n.waypoint);
    }
    EXPECT_EQ(dropped, (std::vector<int>{3, 4, last + 1, last + 2}));
  }
  // The incremental planner notes the same, trailing repeats included.
  absl::StatusOr<std::unique_ptr<IncrementalPlanner>> incremental =
      IncrementalPlanner::Create(PaperCell().context, repeated, Options(false));
  ASSERT_TRUE(incremental.ok());
  ASSERT_TRUE((*incremental)->PlanUntil(std::numeric_limits<double>::infinity()).ok());
  int dropped = 0;
  for (const PlanNote& n : (*incremental)->plan().notes) {
    dropped += n.kind == PlanNoteKind::kDroppedPose;
  }
  EXPECT_EQ(dropped, 4);
}

// The reader's notes reach the plan as kProgram notes at their waypoints, in order.
TEST(StopsTest, TheProgramsNotesBecomePlanNotes) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  toolpath.waypoints[2].stop = StopKind::kToolChange;
  toolpath.notes.push_back({0, 1, false, "line 1: program start"});
  toolpath.notes.push_back({2, 7, false, "line 7: tool change to T2"});
  toolpath.notes.push_back({2, 7, true, "line 7: M428 read as doing nothing"});
  toolpath.notes.push_back(
      {static_cast<int>(toolpath.waypoints.size()), 99, false, "line 99: after the last move"});
  for (bool as_programmed : {false, true}) {
    const MotionPlan plan = Plan(toolpath, as_programmed);
    std::vector<PlanNote> program;
    for (const PlanNote& n : plan.notes) {
      if (n.kind == PlanNoteKind::kProgram) program.push_back(n);
    }
    ASSERT_EQ(program.size(), 4u);
    EXPECT_EQ(program[1].waypoint, 2);
    EXPECT_EQ(program[1].source_line, 7);
    EXPECT_EQ(program[1].value, 0.0);
    EXPECT_EQ(program[2].value, 1.0);
    EXPECT_EQ(program[3].message, "line 99: after the last move");
    EXPECT_FALSE(HasBlendAt(plan, 2));
  }
}

// A stop in the middle of a dense stretch is kept as a waypoint (never joined into a chord)
// and the tool rests exactly on it.
TEST(StopsTest, AStopInADenseStretchIsNeverJoinedAway) {
  Toolpath toolpath;
  toolpath.source = "dense_arc";
  const int n = 400, stop = 217;
  for (int i = 0; i <= n; ++i) {
    const double a = 0.25 * i / 20.0;  // 0.25 mm chords on a 20 mm radius
    toolpath.waypoints.push_back(
        PaperWaypoint(570 + 20 * std::cos(a), 20 + 20 * std::sin(a), 704, 5, -30, 10, i + 1));
  }
  toolpath.feed = 0.1;
  toolpath.waypoints[stop].stop = StopKind::kProgramStop;
  const MotionPlan plan = Plan(toolpath, false);
  int at = -1;
  for (size_t k = 0; k < plan.waypoints.size(); ++k) {
    if (plan.waypoints[k].source_index == stop) at = static_cast<int>(k);
  }
  ASSERT_GE(at, 0) << "the stop was joined into a chord";
  EXPECT_LT(plan.waypoint_count, n / 2) << "the rest of the stretch is joined as before";
  EXPECT_FALSE(HasBlendAt(plan, at));
  ExpectPassesAtRest(plan, at, 0.5e-3, 2e-6, 1e-3);
  absl::StatusOr<LimitScan> scan = ScanPlanLimits(plan);
  ASSERT_TRUE(scan.ok());
  EXPECT_TRUE(scan->excesses.empty());
  EXPECT_LE(scan->max_deviation, plan.options.tolerance * (1 + 1e-9));
}

// With stops, the incremental planner still samples the whole plan's trajectory bit for bit.
TEST(StopsTest, IncrementalPlanEqualsTheWholeOneWithStops) {
  Toolpath toolpath;
  toolpath.source = "zigzag_stops";
  for (int i = 0; i <= 3000; ++i) {
    Waypoint w =
        PaperWaypoint(560 + (i % 2) * 20.0, 10 + 0.02 * i, 704, 5, -30 + (i % 5), 10, i + 1);
    if (i % 97 == 5) {
      w.stop = StopKind::kDwell;
      w.dwell = 0.01 * (i % 7);
    }
    if (i % 501 == 7) w.stop = StopKind::kToolChange;
    toolpath.waypoints.push_back(w);
  }
  const MotionOptions options = Options(false);
  const MotionPlan whole = Plan(toolpath, false);
  absl::StatusOr<std::unique_ptr<IncrementalPlanner>> made =
      IncrementalPlanner::Create(PaperCell().context, toolpath, options);
  ASSERT_TRUE(made.ok());
  IncrementalPlanner& planner = **made;
  ASSERT_TRUE(planner.PlanUntil(0).ok());
  TrajectorySampler incremental(planner.plan(), options.period);
  TrajectorySampler reference(whole, options.period);
  JointSample x, y;
  size_t n = 0;
  while (!incremental.done()) {
    if (!(incremental.next_time() < planner.covered())) {
      planner.Release(incremental.next_time() - options.period);
      ASSERT_TRUE(planner.PlanUntil(incremental.next_time()).ok());
    }
    ASSERT_TRUE(incremental.Next(&x));
    ASSERT_TRUE(reference.Next(&y));
    ASSERT_EQ(x.t, y.t);
    ASSERT_EQ(x.joints.q, y.joints.q) << "sample " << n;
    ASSERT_EQ(x.move, y.move);
    ++n;
  }
  EXPECT_EQ(n, reference.size());
  EXPECT_EQ(planner.plan().duration(), whole.duration());
}

// Coordinates a program leaves where the machine is (G-code before X, Y and Z are all
// programmed) come from the tip at the start configuration's reference, with one note.
TEST(StopsTest, AxesTheProgramLeavesOpenComeFromTheStartPose) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  for (int i = 0; i < 2; ++i) {
    toolpath.waypoints[i].axes_from_start = 0b011;  // X and Y unknown
    toolpath.waypoints[i].p.x() = toolpath.waypoints[i].p.y() = 0;
  }
  PlanContext context = PaperCell().context;
  context.q_home << 0.1, -0.3, 0.4, 0.2, -0.5, 0.3;
  const Vector3 start =
      (PaperCell().cell->robot.ForwardKinematics(context.q_home) * context.X_FT).translation();
  absl::StatusOr<MotionPlan> plan = PlanToolpath(context, toolpath, Options(false));
  ASSERT_TRUE(plan.ok()) << plan.status();
  // The first two waypoints repeat the start's X and Y: the second is dropped.
  EXPECT_NEAR(plan->waypoints[0].p.x(), start.x(), 1e-12);
  EXPECT_NEAR(plan->waypoints[0].p.y(), start.y(), 1e-12);
  EXPECT_NEAR(plan->waypoints[0].p.z(), toolpath.waypoints[0].p.z(), 1e-12);
  int notes = 0;
  for (const PlanNote& n : plan->notes) {
    if (n.kind != PlanNoteKind::kProgram) continue;
    ++notes;
    EXPECT_NE(n.message.find("X, Y not programmed yet"), std::string::npos) << n.message;
  }
  EXPECT_EQ(notes, 1);
}

// Out-of-range dwells are refused, naming the waypoint and its line.
TEST(StopsTest, ADwellOutOfRangeIsRefused) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  toolpath.waypoints[1].stop = StopKind::kDwell;
  for (double bad : {-1.0, std::nan(""), 1e9}) {
    toolpath.waypoints[1].dwell = bad;
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, Options(false));
    ASSERT_FALSE(plan.ok());
    EXPECT_NE(plan.status().message().find("dwell"), std::string::npos) << plan.status();
    EXPECT_NE(plan.status().message().find("waypoint 1"), std::string::npos) << plan.status();
  }
}

}  // namespace
}  // namespace cellpath::core
