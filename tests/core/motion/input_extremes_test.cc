// Every number at the edge of core: the readers and the options refuse what is outside its
// range (core/common/input_ranges.h) with an InvalidArgumentError naming the line or field,
// and whatever is inside plans to a finite result: a finite, positive duration, at least two
// samples, finite samples. The findings of issue 10 (a SIGSEGV in the corner measurement,
// one-sample plans of 1e302 s, NaN cycle times) are cases here, with harder ones.

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "core/common/input_ranges.h"
#include "core/motion/jerk_profile.h"
#include "core/motion/summary.h"
#include "core/toolpath/toolpath_reader.h"
#include "paper_cell.h"

namespace cellpath::core {
namespace {

using testing::kDeg;
using testing::PaperCell;
using testing::PaperToolpath;
using testing::PaperWaypoint;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Samples allowed per plan in these tests (a plan with more is refused, cleanly).
constexpr size_t kMaxSamples = 20000;

// What a plan of a toolpath came to: an error, or a plan whose duration, sample count and
// samples were checked.
struct Outcome {
  absl::Status status;
  bool planned = false;
  bool sampled = false;
};

// Plans `toolpath` on the paper cell with `options` (the toolpath's directives applied) and,
// when the plan has at most kMaxSamples samples, samples it. Every plan is checked: finite,
// positive duration; at least 2 samples; every sample finite, times increasing.
Outcome PlanChecked(const Toolpath& toolpath, MotionOptions options) {
  Outcome outcome;
  if (toolpath.feed) options.feed = *toolpath.feed;
  if (toolpath.tolerance) options.tolerance = *toolpath.tolerance;
  if (toolpath.angular_tolerance) options.angular_tolerance = *toolpath.angular_tolerance;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
  if (!plan.ok()) {
    outcome.status = plan.status();
    return outcome;
  }
  outcome.planned = true;
  const double duration = plan->duration();
  EXPECT_TRUE(std::isfinite(duration) && duration > 0) << "duration " << duration;
  EXPECT_GE(SampleCount(duration, options.period), 2u) << "duration " << duration;
  size_t count = 0;
  const absl::Status check = CheckSampling(*plan, options.period, kMaxSamples, &count);
  if (!check.ok()) {
    // The only refusal of a plan: too many samples, counted without overflow.
    EXPECT_EQ(check.code(), absl::StatusCode::kResourceExhausted) << check;
    EXPECT_TRUE(absl::StrContains(check.message(), "more than the")) << check;
    return outcome;
  }
  EXPECT_GE(count, 2u);
  absl::StatusOr<std::vector<JointSample>> samples =
      SampleTrajectory(*plan, options.period, kMaxSamples);
  EXPECT_TRUE(samples.ok()) << samples.status();
  if (!samples.ok()) return outcome;
  outcome.sampled = true;
  EXPECT_EQ(samples->size(), count);
  double previous = -kInf;
  for (const JointSample& s : *samples) {
    EXPECT_TRUE(std::isfinite(s.t) && s.t > previous) << s.t << " after " << previous;
    previous = s.t;
    EXPECT_TRUE(s.joints.q.allFinite() && s.joints.v.allFinite() && s.joints.a.allFinite())
        << "t = " << s.t;
    EXPECT_TRUE(s.p.allFinite() && std::isfinite(s.feed) && std::isfinite(s.deviation))
        << "t = " << s.t;
    if (!s.joints.q.allFinite()) break;
  }
  EXPECT_DOUBLE_EQ(samples->back().t, duration);
  const TrajectorySummary summary = Summarize(*plan, *samples);
  EXPECT_TRUE(std::isfinite(summary.cycle_time) && summary.cycle_time > 0);
  return outcome;
}

// A small program in the base frame of the paper cell (Table 3's first poses).
constexpr char kCsv[] =
    "# frame: base\n"
    "# feed_mm_per_s: FEED\n"
    "# tolerance_mm: TOL\n"
    "# angular_tolerance_deg: ATOL\n"
    "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,feed_mm_per_s\n"
    "550,10,700,5,-25,10,\n"
    "X1,Y1,Z1,A1,B1,G1,F1\n"
    "590,26,708,15,-45,15,80\n";

std::string CsvWith(const std::string& key, const std::string& value) {
  std::string csv = kCsv;
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{{"FEED", "80"},
                                                                             {"ATOL", "0.5"},
                                                                             {"TOL", "0.5"},
                                                                             {"X1", "590"},
                                                                             {"Y1", "10"},
                                                                             {"Z1", "704"},
                                                                             {"A1", "5"},
                                                                             {"B1", "-45"},
                                                                             {"G1", "10"},
                                                                             {"F1", "60"}}) {
    csv = absl::StrReplaceAll(csv, {{k, k == key ? value : v}});
  }
  return csv;
}

// A reader's error names the source and a line: `<source>:<line>: ...`.
::testing::AssertionResult NamesLine(const absl::Status& status, const std::string& source) {
  const std::string prefix = source + ":";
  const std::string message(status.message());
  if (status.code() == absl::StatusCode::kInvalidArgument && absl::StartsWith(message, prefix) &&
      message.size() > prefix.size() &&
      std::isdigit(static_cast<unsigned char>(message[prefix.size()]))) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "not an InvalidArgumentError naming a line of " << source << ": " << status;
}

// Table 3 without its directives (feed, tolerances), which would replace the options tried.
Toolpath Table3WithoutDirectives() {
  Toolpath toolpath = PaperToolpath("table3.csv");
  toolpath.feed.reset();
  toolpath.tolerance.reset();
  toolpath.angular_tolerance.reset();
  return toolpath;
}

// ---- the findings, one by one ---------------------------------------------------------

// Issue 10: several fields of 1e154 or −1e308 parsed cleanly and crashed the planner in the
// corner measurement (a NaN time indexed the jerk profile far outside its arrays).
TEST(InputExtremesTest, HugeCoordinatesAreRefusedNamingTheLine) {
  for (const std::string& row :
       {std::string("1e154,1e154,700,5,-25,10\n"), std::string("-1e308,10,-1e308,5,-25,10\n"),
        std::string("590,1e30,704,5,-45,10\n"), std::string("1e300,10,704,5,-45,10\n")}) {
    SCOPED_TRACE(row);
    const std::string csv = "# frame: base\n550,10,700,5,-25,10\n" + row + "590,26,708,15,-45,15\n";
    absl::StatusOr<Toolpath> toolpath = ParseToolpath(csv, ToolpathFormat::kPoseCsv, "huge.csv");
    ASSERT_FALSE(toolpath.ok());
    EXPECT_TRUE(NamesLine(toolpath.status(), "huge.csv"));
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), "huge.csv:3:")) << toolpath.status();
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), "must be within ±100000 mm"))
        << toolpath.status();
  }
}

// The same numbers in a toolpath built in code (no reader) are refused by the planner,
// naming the waypoint, its line and the axis.
TEST(InputExtremesTest, HugeCoordinatesBuiltInCodeAreRefusedByThePlanner) {
  Toolpath toolpath;
  toolpath.source = "code";
  toolpath.waypoints = {PaperWaypoint(550, 10, 700, 5, -25, 10, 1),
                        PaperWaypoint(590, 1e30, 704, 5, -45, 10, 2),
                        PaperWaypoint(1e154, 1e154, 708, 15, -45, 15, 3)};
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, toolpath, PaperCell().cell->motion);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(plan.status().message(),
                                "code: waypoint 1 (line 2): y must be "
                                "within ±100000 mm, got 1e+30"))
      << plan.status();
}

// Issue 10: a feed of 1e-300 planned a 1.4e302 s path sampled as one sample (the sample count
// wrapped near 2^64) and passed.
TEST(InputExtremesTest, TinyFeedsAreRefusedNamingTheLine) {
  for (const char* feed : {"1e-300", "4.9e-324", "1e-9", "0.000999"}) {
    SCOPED_TRACE(feed);
    absl::StatusOr<Toolpath> toolpath =
        ParseToolpath(CsvWith("F1", feed), ToolpathFormat::kPoseCsv, "slow.csv");
    ASSERT_FALSE(toolpath.ok());
    EXPECT_TRUE(NamesLine(toolpath.status(), "slow.csv"));
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), "slow.csv:7: feed_mm_per_s must"))
        << toolpath.status();
  }
  // The smallest feed accepted plans to a finite path whose samples are counted without
  // overflow and refused by the sample limit.
  absl::StatusOr<Toolpath> slowest =
      ParseToolpath(CsvWith("F1", "0.001"), ToolpathFormat::kPoseCsv, "slow.csv");
  ASSERT_TRUE(slowest.ok()) << slowest.status();
  const Outcome outcome = PlanChecked(*slowest, PaperCell().cell->motion);
  EXPECT_TRUE(outcome.planned) << outcome.status;
  EXPECT_FALSE(outcome.sampled);
}

// A plan's sample count is computed in double: a duration far beyond any limit is refused
// as too many samples, never wrapped to a small count.
TEST(InputExtremesTest, SampleCountsDoNotOverflow) {
  EXPECT_EQ(SampleCount(1.4e302, 0.004), std::numeric_limits<size_t>::max());
  EXPECT_EQ(SampleCount(7.3786976294838206e16, 0.004), std::numeric_limits<size_t>::max());
  EXPECT_EQ(SampleCount(0.004 * 1000, 0.004), 1001u);
  // A path that moves has two samples however short it is.
  EXPECT_EQ(SampleCount(1e-15, 0.004), 2u);
  EXPECT_EQ(SampleCount(0.0, 0.004), 1u);

  Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = PaperCell().cell->motion;
  options.feed_override = 1e-6;  // the smallest feed: about 2 days for Table 3
  absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_GT(plan->duration(), 1e5);
  size_t count = 0;
  const absl::Status status = CheckSampling(*plan, 1e-4, 50'000'000, &count);
  EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted) << status;
}

// Issue 10: a denormal tolerance passed the reader (> 0) and was refused later as "got 0 deg"
// without its line.
TEST(InputExtremesTest, DenormalTolerancesAreRefusedWithTheirLine) {
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"ATOL", "1e-310"}, {"TOL", "4.9e-324"}, {"ATOL", "1e-306"}, {"TOL", "1e-9"}}) {
    SCOPED_TRACE(key + " " + value);
    absl::StatusOr<Toolpath> toolpath =
        ParseToolpath(CsvWith(key, value), ToolpathFormat::kPoseCsv, "tol.csv");
    ASSERT_FALSE(toolpath.ok());
    EXPECT_TRUE(NamesLine(toolpath.status(), "tol.csv"));
    EXPECT_TRUE(
        absl::StrContains(toolpath.status().message(), key == "TOL" ? "tol.csv:3:" : "tol.csv:4:"))
        << toolpath.status();
  }
}

// The extremes of every range, one option at a time, plan to finite results (or a clean
// refusal of too many samples).
TEST(InputExtremesTest, TheBoundsOfEveryOptionPlanFinitely) {
  const Toolpath toolpath = Table3WithoutDirectives();
  struct Bound {
    const char* name;
    double MotionOptions::*field;
    InputRange range;
  };
  const Bound bounds[] = {
      {"feed", &MotionOptions::feed, kFeedRange},
      {"tolerance", &MotionOptions::tolerance, kToleranceRange},
      {"angular_tolerance", &MotionOptions::angular_tolerance, kAngularToleranceRange},
      {"angular_feed", &MotionOptions::angular_feed, kAngularFeedRange},
      {"path_acceleration", &MotionOptions::path_acceleration, kPathAccelerationRange},
      {"path_jerk", &MotionOptions::path_jerk, kPathJerkRange},
      {"angular_acceleration", &MotionOptions::angular_acceleration, kAngularAccelerationRange},
      {"angular_jerk", &MotionOptions::angular_jerk, kAngularJerkRange},
      {"period", &MotionOptions::period, kPeriodRange},
  };
  for (const Bound& b : bounds) {
    for (const double value : {b.range.min, b.range.max}) {
      SCOPED_TRACE(absl::StrCat(b.name, " = ", value));
      MotionOptions options = PaperCell().cell->motion;
      options.*b.field = value;
      const Outcome outcome = PlanChecked(toolpath, options);
      EXPECT_TRUE(outcome.planned) << outcome.status;
    }
    for (const double value :
         {b.range.min * (1 - 1e-6), b.range.max * (1 + 1e-6), 0.0, -1.0, kNan, kInf, 4.9e-324}) {
      SCOPED_TRACE(absl::StrCat(b.name, " = ", value));
      MotionOptions options = PaperCell().cell->motion;
      options.*b.field = value;
      absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
      ASSERT_FALSE(plan.ok());
      EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_TRUE(
          absl::StrContains(plan.status().message(), absl::StrCat("MotionOptions.", b.name)))
          << plan.status();
    }
  }
}

// Coordinates at the bound of their range (±100 m, far out of the robot's reach), poses
// 1e-12 m apart and half turns of the tool axis plan to finite results.
TEST(InputExtremesTest, ExtremeGeometryPlansFinitely) {
  MotionOptions options = PaperCell().cell->motion;
  options.period = 0.05;
  {
    SCOPED_TRACE("at the coordinate bounds");
    Toolpath toolpath;
    toolpath.source = "far";
    toolpath.waypoints = {PaperWaypoint(550, 10, 700, 5, -25, 10, 1),
                          PaperWaypoint(1e5, -1e5, 1e5, 5, -45, 10, 2),
                          PaperWaypoint(-1e5, 1e5, -1e5, 15, -45, 15, 3),
                          PaperWaypoint(590, 26, 708, 15, -45, 15, 4)};
    options.feed = 100;  // the largest feed: 350 m moves in 3.5 s
    const Outcome outcome = PlanChecked(toolpath, options);
    EXPECT_TRUE(outcome.sampled) << outcome.status;
  }
  {
    SCOPED_TRACE("1e-12 m apart");
    Toolpath toolpath;
    toolpath.source = "close";
    Waypoint a = PaperWaypoint(550, 10, 700, 5, -25, 10, 1), b = a, c = a;
    b.p.x() += 1e-12;
    c.p.x() += 2e-12;
    toolpath.waypoints = {a, b, c};
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
    ASSERT_FALSE(plan.ok());
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(absl::StrContains(plan.status().message(), "at least two distinct poses"));
    // Just above the repeat threshold, at the largest feed: a move of 1e-11 s.
    b.p.x() = a.p.x() + 2e-9;
    c = PaperWaypoint(590, 26, 708, 15, -45, 15, 3);
    toolpath.waypoints = {a, b, c};
    options.feed = 100;
    const Outcome outcome = PlanChecked(toolpath, options);
    EXPECT_TRUE(outcome.planned || outcome.status.code() == absl::StatusCode::kInvalidArgument)
        << outcome.status;
  }
  {
    SCOPED_TRACE("half turns of the tool axis");
    Toolpath toolpath;
    toolpath.source = "flip";
    toolpath.waypoints = {
        PaperWaypoint(550, 10, 700, 5, -25, 10, 1), PaperWaypoint(560, 10, 700, 185, 25, 10, 2),
        PaperWaypoint(570, 10, 700, 5, -25, 190, 3), PaperWaypoint(570, 10, 700, 5, -25, -170, 4)};
    options.feed = PaperCell().cell->motion.feed;
    const Outcome outcome = PlanChecked(toolpath, options);
    EXPECT_TRUE(outcome.planned) << outcome.status;
  }
  {
    SCOPED_TRACE("a slow move among fast ones");
    // The shortest move at the largest feed after a long one at the smallest: below the
    // time resolution of the path, refused naming the move.
    Toolpath toolpath;
    toolpath.source = "mixed";
    Waypoint a = PaperWaypoint(550, 10, 700, 5, -25, 10, 1);
    Waypoint b = PaperWaypoint(590, 10, 700, 5, -25, 10, 2);
    b.feed = 1e-6;
    Waypoint c = b;
    c.p.y() += 2e-9;
    c.source_line = 3;
    c.feed = 100;
    Waypoint d = PaperWaypoint(590, 26, 708, 15, -45, 15, 4);
    toolpath.waypoints = {a, b, c, d};
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
    ASSERT_FALSE(plan.ok());
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(
        absl::StrContains(plan.status().message(), "mixed: the move to waypoint 2 (line 3)"))
        << plan.status();
  }
}

// The toolpath of the next tests: a spike out of the robot's reach (x = `far` mm, inside
// the coordinate range) between reachable poses, all in one orientation, run so fast that
// the whole path lasts less than one controller period: the samples are t = 0 and the end,
// both reachable, and only the planner's walk sees the unreachable moves.
Toolpath SpikeBetweenSamples(double far_x, double far_y) {
  Toolpath toolpath;
  toolpath.source = "spike";
  toolpath.waypoints = {
      PaperWaypoint(550, 10, 700, 5, -25, 10, 1), PaperWaypoint(590, 10, 704, 5, -25, 10, 2),
      PaperWaypoint(far_x, far_y, 704, 5, -25, 10, 3), PaperWaypoint(590, 26, 708, 5, -25, 10, 4),
      PaperWaypoint(560, 26, 708, 5, -25, 10, 5)};
  return toolpath;
}

MotionOptions Fastest() {
  MotionOptions options = PaperCell().cell->motion;
  options.feed = kFeedRange.max;
  options.path_acceleration = kPathAccelerationRange.max;
  options.path_jerk = kPathJerkRange.max;
  options.period = kPeriodRange.max;
  // The paper's plan: the feed schedule's ramps would put samples into the unreachable
  // stretch that this scenario needs between samples.
  options.as_programmed = true;
  return options;
}

// Issue 10: an unreachable pose (y = 1e30 mm) made `cellpath plan` exit 0: its verdict counted
// the unreachable samples only, and a plan whose samples miss the unreachable stretch (one
// sample of a wrapped count then; a stretch shorter than a period now) had none. The verdict
// reads the planner's notes too. (The server and the command line use PlanPasses.)
TEST(InputExtremesTest, AnUnreachablePoseBetweenSamplesFailsThePlan) {
  for (const auto& [x, y] : {std::pair{2500.0, 10.0}, std::pair{1500.0, 40.0}}) {
    SCOPED_TRACE(absl::StrCat("spike to ", x, ", ", y));
    absl::StatusOr<MotionPlan> plan =
        PlanToolpath(PaperCell().context, SpikeBetweenSamples(x, y), Fastest());
    ASSERT_TRUE(plan.ok()) << plan.status();
    absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, Fastest().period);
    ASSERT_TRUE(samples.ok()) << samples.status();
    const TrajectorySummary summary = Summarize(*plan, *samples);
    // The scenario: no sample is unreachable...
    EXPECT_EQ(summary.unreachable_samples, 0);
    EXPECT_EQ(samples->size(), 2u);
    // ...but the walk found the unreachable moves.
    int unreachable = 0;
    for (const PlanNote& note : plan->notes) {
      unreachable += note.kind == PlanNoteKind::kUnreachable ? 1 : 0;
    }
    EXPECT_GE(unreachable, 1);
    EXPECT_FALSE(PlanPasses(summary, plan->notes));
  }
  // The same path, all reachable, passes.
  absl::StatusOr<MotionPlan> plan =
      PlanToolpath(PaperCell().context, SpikeBetweenSamples(600, 20), Fastest());
  ASSERT_TRUE(plan.ok()) << plan.status();
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, Fastest().period);
  ASSERT_TRUE(samples.ok()) << samples.status();
  EXPECT_TRUE(PlanPasses(Summarize(*plan, *samples), plan->notes));
}

// The jerk profile of a blend evaluated at a NaN time, or with no duration, stays inside its
// three segments (a NaN cast to int indexed far outside them: the SIGSEGV in the corner
// measurement).
TEST(InputExtremesTest, AJerkProfileEvaluatesNanAndZeroDurationsInside) {
  AxisState<kDof> start{Joints::Zero(), Joints::Ones(), Joints::Zero()};
  AxisState<kDof> end{Joints::Ones(), Joints::Ones(), Joints::Zero()};
  const ThreeSegmentProfile<kDof> profile(start, end, 0.3);
  Joints q, v, a, j;
  profile.Evaluate(kNan, &q, &v, &a, &j);
  EXPECT_EQ(q, start.s);
  profile.Evaluate(kInf, &q, &v, &a, &j);
  EXPECT_TRUE(q.isApprox(end.s, 1e-9));
  // No duration (0/0 for the segment): evaluated in the first segment, not outside.
  const ThreeSegmentProfile<kDof> empty(start, end, 0.0);
  empty.Evaluate(0.0, &q, &v, &a, &j);
  empty.Evaluate(kNan, &q, &v, &a, &j);
}

// ---- the property test: random extreme numbers into each reader and the options --------

// Extreme numbers, as written in a file: ±huge, tiny, denormal, NaN, infinities, zeros, the
// bounds of the ranges and just past them, and random magnitudes over the whole double range.
std::vector<double> ExtremeValues(std::mt19937* random) {
  std::vector<double> values = {1e300, -1e308, 1e154, -1e154, 1e30, -1e30, 1e-300, -1e-300, 1e-310,
                                4.9e-324, -4.9e-324, kNan, kInf, -kInf, 0.0, -0.0,
                                // coordinates [mm]
                                1e5, -1e5, 1e5 * (1 + 1e-9), -1e5 * (1 + 1e-9),
                                // angles [deg]
                                36000, -36000, 36000.001,
                                // feeds [mm/s], tolerances [mm], angular tolerances [deg]
                                1e-3, 1e-3 * (1 - 1e-9), 1e5 * (1 + 1e-9), 1e-4, 1e-4 * 0.999, 1e3,
                                1000.001, 90, 90.001, 5.73e-5};
  std::uniform_real_distribution<double> exponent(-323, 308);
  std::bernoulli_distribution negative(0.5);
  for (int i = 0; i < 24; ++i) {
    const double v = std::pow(10.0, exponent(*random));
    values.push_back(negative(*random) ? -v : v);
  }
  return values;
}

// How a number is written: %.17g (nan, inf), or for G-code (no exponent, no NaN) fixed.
std::string Written(double value, bool fixed) {
  if (!fixed) return absl::StrFormat("%.17g", value);
  return absl::StrFormat("%.340f", value);  // every digit of a denormal
}

// Checks the outcome of a mutated program: a reader's error naming a line, a planner's error
// naming the source, or a plan checked by PlanChecked.
void ExpectCleanOutcome(const std::string& text, ToolpathFormat format, const std::string& source,
                        int* refused, int* planned) {
  SCOPED_TRACE(text);
  absl::StatusOr<Toolpath> toolpath = ParseToolpath(text, format, source);
  if (!toolpath.ok()) {
    EXPECT_TRUE(NamesLine(toolpath.status(), source));
    ++*refused;
    return;
  }
  MotionOptions options = PaperCell().cell->motion;
  options.period = 0.05;
  const Outcome outcome = PlanChecked(*toolpath, options);
  if (!outcome.planned) {
    EXPECT_EQ(outcome.status.code(), absl::StatusCode::kInvalidArgument) << outcome.status;
    EXPECT_TRUE(absl::StrContains(outcome.status.message(), source)) << outcome.status;
    ++*refused;
    return;
  }
  ++*planned;
}

TEST(InputExtremesTest, RandomExtremeNumbersInEveryReaderAreRefusedOrPlanFinitely) {
  std::mt19937 random(20250110);
  const std::vector<double> values = ExtremeValues(&random);
  int refused = 0, planned = 0;

  // Pose CSV: every field and directive.
  const std::vector<std::string> csv_keys = {"FEED", "TOL", "ATOL", "X1", "Y1",
                                             "Z1",   "A1",  "B1",   "G1", "F1"};
  for (const std::string& key : csv_keys) {
    for (double value : values)
      ExpectCleanOutcome(CsvWith(key, Written(value, false)), ToolpathFormat::kPoseCsv, "p.csv",
                         &refused, &planned);
  }

  // G-code: the words of a move, an arc and the feed (fixed notation; G-code has no NaN).
  const std::string gcode =
      "G21 G90\nG1 X550 Y10 Z700 A5 B-25 C10 F4800\nG1 XV1 Y10 Z704 BV2 FV3\nG91 G1 YV4\n"
      "G90 G2 X610 Y15 IV5 J0\nG1 X590 Y26 Z708 A15 B-45 C15\n";
  for (const char* key : {"V1", "V2", "V3", "V4", "V5"}) {
    for (double value : values) {
      if (!std::isfinite(value)) continue;
      std::string text = gcode;
      for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
               {"V1", "590"}, {"V2", "-45"}, {"V3", "3600"}, {"V4", "5"}, {"V5", "10"}}) {
        text = absl::StrReplaceAll(text, {{k, k == key ? Written(value, true) : v}});
      }
      ExpectCleanOutcome(text, ToolpathFormat::kGcode, "p.nc", &refused, &planned);
    }
  }

  // APT CL data: GOTO coordinates, FEDRAT, a CIRCLE's centre and radius, MSYS.
  const std::string apt =
      "UNITS/MM\nMSYS/M1,0,0,1,0,0,0,1,0\nGOTO/550,10,700,0.4226,0,0.9063\nFEDRAT/MMPM,M2\n"
      "GOTO/M3,10,704\nCIRCLE/M4,20,704,0,0,1,M5\nGOTO/600,20,704\nGOTO/590,26,708\n";
  for (const char* key : {"M1", "M2", "M3", "M4", "M5"}) {
    for (double value : values) {
      std::string text = apt;
      for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
               {"M1", "0"}, {"M2", "4800"}, {"M3", "590"}, {"M4", "590"}, {"M5", "10"}}) {
        text = absl::StrReplaceAll(text, {{k, k == key ? Written(value, false) : v}});
      }
      ExpectCleanOutcome(text, ToolpathFormat::kAptCl, "p.cls", &refused, &planned);
    }
  }
  // Both outcomes occur: the property is not vacuous.
  EXPECT_GT(refused, 100);
  EXPECT_GT(planned, 20);
}

TEST(InputExtremesTest, RandomExtremeOptionsAreRefusedNamingTheFieldOrPlanFinitely) {
  std::mt19937 random(20250111);
  const Toolpath toolpath = Table3WithoutDirectives();
  struct Field {
    const char* name;
    double MotionOptions::*field;
    InputRange range;
    double unit;  // SI per file unit: the values below are in mm, deg, s
  };
  const Field fields[] = {
      {"feed", &MotionOptions::feed, kFeedRange, 1e-3},
      {"tolerance", &MotionOptions::tolerance, kToleranceRange, 1e-3},
      {"angular_tolerance", &MotionOptions::angular_tolerance, kAngularToleranceRange, kDeg},
      {"angular_feed", &MotionOptions::angular_feed, kAngularFeedRange, kDeg},
      {"path_acceleration", &MotionOptions::path_acceleration, kPathAccelerationRange, 1e-3},
      {"path_jerk", &MotionOptions::path_jerk, kPathJerkRange, 1e-3},
      {"angular_acceleration", &MotionOptions::angular_acceleration, kAngularAccelerationRange,
       kDeg},
      {"angular_jerk", &MotionOptions::angular_jerk, kAngularJerkRange, kDeg},
      {"period", &MotionOptions::period, kPeriodRange, 1.0},
  };
  const std::vector<double> values = ExtremeValues(&random);
  int refused = 0, planned = 0;
  for (const Field& f : fields) {
    for (double written : values) {
      for (const double value : {written * f.unit, written}) {
        SCOPED_TRACE(absl::StrCat(f.name, " = ", value));
        MotionOptions options = PaperCell().cell->motion;
        options.*f.field = value;
        if (f.field != &MotionOptions::period) options.period = 0.05;
        const bool inside = RangeViolation(value, f.range, kUnitNone).empty();
        const Outcome outcome = PlanChecked(toolpath, options);
        if (!outcome.planned) {
          EXPECT_FALSE(inside) << outcome.status;
          EXPECT_EQ(outcome.status.code(), absl::StatusCode::kInvalidArgument) << outcome.status;
          EXPECT_TRUE(
              absl::StrContains(outcome.status.message(), absl::StrCat("MotionOptions.", f.name)))
              << outcome.status;
          ++refused;
        } else {
          EXPECT_TRUE(inside);
          ++planned;
        }
      }
    }
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(planned, 50);
}

}  // namespace
}  // namespace cellpath::core
