#include "core/toolpath/gcode.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/toolpath/apt_cl.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kInch = 0.0254;

::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (absl::StrContains(text, part)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

std::string NxDir() { return std::string(CELLPATH_SHARED_DIR) + "/fixtures/toolpaths/nx_clsf/"; }

bool HaveNxFixtures() {
  return std::filesystem::exists(NxDir() + "PostProcessed_Variable_Axis.txt") &&
         std::filesystem::exists(NxDir() + "APT_Variable_Axis.txt");
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

// The Haas UMC-750 as its NX post declares it: B table about +Y carrying C table about +Z.
ToolpathReadOptions HaasUmc750() {
  ToolpathReadOptions options;
  options.machine = MachineKinematics{{{'B', RotaryAxisCarrier::kTable, Vector3::UnitY()},
                                       {'C', RotaryAxisCarrier::kTable, Vector3::UnitZ()}}};
  return options;
}

Vector3 ToolAxis(const Waypoint& waypoint) { return waypoint.R * Vector3::UnitZ(); }

absl::StatusOr<Toolpath> Parse(const std::string& text, const ToolpathReadOptions& options = {}) {
  return ParseGcode(text, "part.nc", options);
}

TEST(GcodeTest, LinearMovesAreModalWithFeedInMmPerMinute) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "G21 G90\n"
      "G0 X0 Y0 Z5\n"
      "G1 Z0 F600\n"
      "X10 Y5\n"
      "\n"
      "G1X20Y5F1200\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->source, "part.nc");
  EXPECT_EQ(toolpath->frame, "workpiece");
  ASSERT_EQ(toolpath->waypoints.size(), 4u);
  const std::vector<Vector3> expected = {
      {0, 0, 0.005}, {0, 0, 0}, {0.010, 0.005, 0}, {0.020, 0.005, 0}};
  const std::vector<int> lines = {2, 3, 4, 6};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_LT((toolpath->waypoints[i].p - expected[i]).norm(), 1e-15);
    EXPECT_EQ(toolpath->waypoints[i].source_line, lines[i]);
    EXPECT_LT((toolpath->waypoints[i].R - Matrix3::Identity()).norm(), 1e-15);
  }
  EXPECT_TRUE(toolpath->waypoints[0].rapid);
  EXPECT_FALSE(toolpath->waypoints[0].feed.has_value());  // no rapid_feed given
  EXPECT_FALSE(toolpath->waypoints[1].rapid);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[1].feed.value_or(0), 0.010);  // 600 mm/min
  EXPECT_DOUBLE_EQ(toolpath->waypoints[2].feed.value_or(0), 0.010);  // modal
  EXPECT_DOUBLE_EQ(toolpath->waypoints[3].feed.value_or(0), 0.020);
}

TEST(GcodeTest, CommentsSequenceNumbersAndTapeMarks) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "%\n"
      "O1234 (PROGRAM NAME)\n"
      "(header comment)\n"
      "N5 G90 G21 ; semicolon comment G41\n"
      "N10 G0 X1 (mid) Y2 Z3 (end)\n"
      "/N15 G1 x4 y 5 z 6 f100\n"
      "n20 M30\n"
      "%\n"
      "anything after the closing percent is not read G41\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  EXPECT_LT((toolpath->waypoints[0].p - Vector3(0.001, 0.002, 0.003)).norm(), 1e-15);
  EXPECT_EQ(toolpath->waypoints[0].source_line, 5);
  EXPECT_LT((toolpath->waypoints[1].p - Vector3(0.004, 0.005, 0.006)).norm(), 1e-15);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 6);
}

TEST(GcodeTest, InchUnitsScaleLengthsAndFeeds) {
  absl::StatusOr<Toolpath> toolpath = Parse("G20\nG0 X1 Y-.5 Z3.\nG1 X2. F10.\nG21 X25.4\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_LT((toolpath->waypoints[0].p - Vector3(kInch, -0.5 * kInch, 3 * kInch)).norm(), 1e-15);
  EXPECT_NEAR(toolpath->waypoints[1].p.x(), 2 * kInch, 1e-15);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[1].feed.value_or(0), 10 * kInch / 60);
  EXPECT_NEAR(toolpath->waypoints[2].p.x(), 0.0254, 1e-15);  // G21: 25.4 mm
  EXPECT_NEAR(toolpath->waypoints[2].p.y(), -0.5 * kInch, 1e-15);
  // The feed stays 10 in/min, whatever unit later lengths use.
  EXPECT_DOUBLE_EQ(toolpath->waypoints[2].feed.value_or(0), 10 * kInch / 60);
}

TEST(GcodeTest, DefaultLengthUnitAppliesBeforeG20OrG21) {
  ToolpathReadOptions options;
  options.default_length_unit = LengthUnit::kIn;
  absl::StatusOr<Toolpath> toolpath = Parse("G0 X1 Y2 Z3\nG21 G1 X1\n", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  EXPECT_NEAR(toolpath->waypoints[0].p.x(), kInch, 1e-15);
  EXPECT_NEAR(toolpath->waypoints[1].p.x(), 0.001, 1e-15);
}

TEST(GcodeTest, IncrementalMoves) {
  absl::StatusOr<Toolpath> toolpath = Parse("G0 X10 Y10 Z10\nG91 G1 X5 Z-2 F60\nX5\nG90 X0\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 4u);
  EXPECT_LT((toolpath->waypoints[1].p - Vector3(0.015, 0.010, 0.008)).norm(), 1e-15);
  EXPECT_LT((toolpath->waypoints[2].p - Vector3(0.020, 0.010, 0.008)).norm(), 1e-15);
  EXPECT_LT((toolpath->waypoints[3].p - Vector3(0.000, 0.010, 0.008)).norm(), 1e-15);
}

TEST(GcodeTest, AbcAreThePapersAnglesInDegrees) {
  absl::StatusOr<Toolpath> toolpath =
      Parse("(cellpath: abc=angles)\nG0 X550 Y30 Z700 A30 B-25 C-10\nG1 X590 F6000\nB-30\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  const auto expect_angles = [](const Waypoint& waypoint, double a, double b, double g) {
    const Matrix3 R = (Eigen::AngleAxisd(a * kDeg, Vector3::UnitX()) *
                       Eigen::AngleAxisd(b * kDeg, Vector3::UnitY()) *
                       Eigen::AngleAxisd(g * kDeg, Vector3::UnitZ()))
                          .toRotationMatrix();
    EXPECT_LT((waypoint.R - R).norm(), 1e-12);
    EXPECT_LT((ToolAxis(waypoint) - ToolAxisFromPaperAngles(a * kDeg, b * kDeg)).norm(), 1e-12);
    ASSERT_TRUE(waypoint.gamma.has_value());
    EXPECT_NEAR(*waypoint.gamma, g * kDeg, 1e-15);
  };
  expect_angles(toolpath->waypoints[0], 30, -25, -10);
  expect_angles(toolpath->waypoints[1], 30, -25, -10);  // angles are modal
  expect_angles(toolpath->waypoints[2], 30, -30, -10);
  EXPECT_LT((toolpath->waypoints[2].p - Vector3(0.590, 0.030, 0.700)).norm(), 1e-15);
}

TEST(GcodeTest, RapidFeedOption) {
  ToolpathReadOptions options;
  options.rapid_feed = 0.5;
  absl::StatusOr<Toolpath> toolpath =
      Parse("F300\nG0 X0 Y0 Z10\nG1 Z0\nG0 Z10\nX5\nG1 X6\n", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 5u);
  const std::vector<bool> rapid = {true, false, true, true, false};
  for (std::size_t i = 0; i < rapid.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(toolpath->waypoints[i].rapid, rapid[i]);
    EXPECT_DOUBLE_EQ(toolpath->waypoints[i].feed.value_or(0), rapid[i] ? 0.5 : 0.005);
  }
}

TEST(GcodeTest, WordsThatDoNotMoveAreAcceptedKnowingly) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "%\n"
      "O0001\n"
      "N5 G40 G17 G94 G98 G90 G00 G49 G21 G80\n"
      "N10 T1 M06\n"
      "N15 G54 S12000 M03\n"
      "N20 G43 H01 G0 X0 Y0 Z50 M08\n"
      "N25 G18 G99\n"
      "N26 G19\n"
      "N27 G17\n"
      "N30 G4 P500\n"
      "N35 G4 X1.5\n"
      "N40 M11 M13 G1 Z0 F500\n"
      "N45 M10 M12 M7 M9 M5 M4 M1 M0\n"
      "N50 G255 G54 G1 X10\n"
      "N55 M2\n"
      "%\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_EQ(toolpath->waypoints[0].source_line, 6);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 12);
  EXPECT_EQ(toolpath->waypoints[1].stop, StopKind::kProgramStop);  // M1 M0 on line 13
  EXPECT_EQ(toolpath->waypoints[2].source_line, 14);
}

TEST(GcodeTest, HomeAndMachineMovesMakeNoWaypoints) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "G0 X1 Y2 Z3\n"
      "G91 G28 Z0\n"    // home Z: Z unknown now
      "G90 G0 X5 Y5\n"  // Z unknown: a positioning move, no waypoint
      "G1 Z1 F100\n"    // Z known again
      "G53 G0 Z0\n"     // machine Z
      "G0 Z20\n"
      "G28\n");  // all axes home
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_EQ(toolpath->waypoints[0].source_line, 1);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 4);
  EXPECT_LT((toolpath->waypoints[1].p - Vector3(0.005, 0.005, 0.001)).norm(), 1e-15);
  EXPECT_EQ(toolpath->waypoints[2].source_line, 6);
  EXPECT_LT((toolpath->waypoints[2].p - Vector3(0.005, 0.005, 0.020)).norm(), 1e-15);
}

// Issue 12: the first moves before X, Y and Z are all known make waypoints whose unknown
// axes the job takes from the cell's start pose (they were dropped before).
TEST(GcodeTest, MovesBeforeXyzIsKnownComeFromTheStart) {
  absl::StatusOr<Toolpath> toolpath = Parse("G1 X10 Y5 F600\nG1 Z1\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  EXPECT_EQ(toolpath->waypoints[0].axes_from_start, 4);  // z
  EXPECT_EQ(toolpath->waypoints[0].p, Vector3(0.010, 0.005, 0));
  EXPECT_EQ(toolpath->waypoints[1].axes_from_start, 0);
  absl::StatusOr<Toolpath> none = Parse("G21 G90\n");
  ASSERT_FALSE(none.ok());
  EXPECT_TRUE(Contains(none.status().message(), "part.nc: has no moves"));
}

// The points of an arc lie on its circle and every chord keeps within the tolerance.
void ExpectArc(const std::vector<Waypoint>& points, const Vector3& start, const Vector3& center,
               const Vector3& normal, double radius, double sweep, double tolerance) {
  ASSERT_GE(points.size(), 1u);
  Vector3 previous = start;
  double turned = 0;
  for (const Waypoint& point : points) {
    Vector3 offset = point.p - center;
    offset -= normal * normal.dot(offset);
    EXPECT_NEAR(offset.norm(), radius, 1e-12);
    Vector3 previous_offset = previous - center;
    previous_offset -= normal * normal.dot(previous_offset);
    const double step =
        std::atan2(normal.dot(previous_offset.cross(offset)), previous_offset.dot(offset));
    EXPECT_GT(step, 0);  // turns the right way
    turned += step;
    const double chord = (offset - previous_offset).norm();  // in the plane (a helix: projected)
    EXPECT_LE(radius - std::sqrt(radius * radius - chord * chord / 4), tolerance * (1 + 1e-9));
    previous = point.p;
  }
  EXPECT_NEAR(turned, sweep, 1e-9);
}

TEST(GcodeTest, ArcsAreInterpolatedWithinTheTolerance) {
  ToolpathReadOptions options;
  options.arc_tolerance = 0.005e-3;
  // G2 clockwise (seen from +Z) from (10,0) to (0,-10) about the origin: a quarter turn.
  absl::StatusOr<Toolpath> toolpath =
      Parse("G17 G0 X10 Y0 Z0\nG2 X0 Y-10 I-10 J0 F100\nG3 X-10 Y0 R10\n", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  std::vector<Waypoint> first, second;
  for (const Waypoint& waypoint : toolpath->waypoints) {
    if (waypoint.source_line == 2) first.push_back(waypoint);
    if (waypoint.source_line == 3) second.push_back(waypoint);
  }
  ASSERT_EQ(first.size() + second.size() + 1, toolpath->waypoints.size());
  // r·(1 − cos(Δ/2)) ≤ 5 µm on r = 10 mm: Δ ≤ 3.62°, so at least 25 segments per quarter.
  EXPECT_GE(first.size(), 25u);
  ExpectArc(first, Vector3(0.010, 0, 0), Vector3::Zero(), -Vector3::UnitZ(), 0.010,
            std::numbers::pi / 2, options.arc_tolerance);
  EXPECT_LT((first.back().p - Vector3(0, -0.010, 0)).norm(), 1e-15);
  // G3 by radius, counterclockwise from (0,-10) to (-10,0): the short way about (0,0)?
  // Counterclockwise from -90° the short way to 180° is 270°; R > 0 takes the arc ≤ 180°,
  // whose centre is (-10,-10).
  ExpectArc(second, Vector3(0, -0.010, 0), Vector3(-0.010, -0.010, 0), Vector3::UnitZ(), 0.010,
            std::numbers::pi / 2, options.arc_tolerance);
  EXPECT_DOUBLE_EQ(second.back().feed.value_or(0), 0.1 / 60);
}

TEST(GcodeTest, FullCircleAndHelixInOtherPlanes) {
  // G18 (ZX plane, normal +Y): a full circle with I K, then a G19 helix going up in X.
  absl::StatusOr<Toolpath> toolpath =
      Parse("G0 X5 Y0 Z0\nG18 G3 X5 Z0 I-5 K0 F100\nG19 G2 Y0 Z-10 J0 K-5 X7\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  std::vector<Waypoint> circle, helix;
  for (const Waypoint& waypoint : toolpath->waypoints) {
    if (waypoint.source_line == 2) circle.push_back(waypoint);
    if (waypoint.source_line == 3) helix.push_back(waypoint);
  }
  ExpectArc(circle, Vector3(0.005, 0, 0), Vector3::Zero(), Vector3::UnitY(), 0.005,
            2 * std::numbers::pi, 0.01e-3);
  ExpectArc(helix, Vector3(0.005, 0, 0), Vector3(0.005, 0, -0.005), -Vector3::UnitX(), 0.005,
            std::numbers::pi, 0.01e-3);
  EXPECT_LT((helix.back().p - Vector3(0.007, 0, -0.010)).norm(), 1e-15);
  for (std::size_t i = 1; i < helix.size(); ++i) EXPECT_GT(helix[i].p.x(), helix[i - 1].p.x());
}

// Issue 12: A B C need a declaration (the machine, or the directive / option for the paper's
// angles); the message names both ways out.
TEST(GcodeTest, PostedProgramWithoutMachineIsRefusedAtItsFirstRotaryWord) {
  if (!HaveNxFixtures()) GTEST_SKIP() << "no shared fixtures at " << NxDir();
  absl::StatusOr<Toolpath> toolpath = ReadGcode(NxDir() + "PostProcessed_Variable_Axis.txt");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
  // Line 21 is "N20 G91 G28 B0.0 C0.0".
  EXPECT_TRUE(Contains(toolpath.status().message(),
                       "PostProcessed_Variable_Axis.txt:21: 'B0.0': the program does not say "
                       "what its A B C words are"));
  EXPECT_TRUE(Contains(toolpath.status().message(), "--rotary-axes"));
  EXPECT_TRUE(Contains(toolpath.status().message(), "(cellpath: abc=angles)"));
}

// Issue 12: any A/B/C word without a declaration is refused (not only after a machine's
// signature), however the program goes on.
TEST(GcodeTest, UndeclaredRotaryWordsAreRefusedWithOrWithoutSignature) {
  absl::StatusOr<Toolpath> toolpath = Parse("G0 X0 Y0 Z10\nG1 Z0 B10 C5 F100\nX1\nG43.4 H1\nX2\n");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_TRUE(Contains(toolpath.status().message(),
                       "part.nc:2: 'B10': the program does not say what its A B C words are"));
  absl::StatusOr<Toolpath> after = Parse("G234 H1\nG0 X0 Y0 Z10\nG1 Z0 A5 F100\n");
  ASSERT_FALSE(after.ok());
  EXPECT_TRUE(Contains(after.status().message(), "part.nc:3: 'A5': the program does not say"));

  // A program with such a signature but no A/B/C word is a 3-axis program: fine.
  EXPECT_TRUE(Parse("G234 H1\nG0 X0 Y0 Z10\nG1 Z0 F100\n").ok());
}

// Pairs the posted program's moves with the CL file's GOTOs, in order.
TEST(GcodeTest, PostedHaasProgramMatchesItsClFileWithDeclaredRotaryAxes) {
  if (!HaveNxFixtures()) GTEST_SKIP() << "no shared fixtures at " << NxDir();
  ToolpathReadOptions options = HaasUmc750();
  absl::StatusOr<Toolpath> posted = ReadGcode(NxDir() + "PostProcessed_Variable_Axis.txt", options);
  ASSERT_TRUE(posted.ok()) << posted.status();
  absl::StatusOr<Toolpath> cl = ReadAptCl(NxDir() + "APT_Variable_Axis.txt");
  ASSERT_TRUE(cl.ok()) << cl.status();
  ASSERT_EQ(posted->waypoints.size(), 348u);
  ASSERT_EQ(cl->waypoints.size(), posted->waypoints.size());
  EXPECT_EQ(posted->frame, "workpiece");
  EXPECT_EQ(posted->waypoints.front().source_line, 33);  // N80, the first move after G234
  EXPECT_EQ(posted->waypoints.back().source_line, 380);  // N1815
  double max_angle = 0, max_distance = 0;
  for (std::size_t i = 0; i < cl->waypoints.size(); ++i) {
    SCOPED_TRACE(i);
    const Waypoint& g = posted->waypoints[i];
    const Waypoint& a = cl->waypoints[i];
    max_angle = std::max(max_angle, AngleBetween(ToolAxis(g), ToolAxis(a)));
    max_distance = std::max(max_distance, (g.p - a.p).norm());
    EXPECT_EQ(g.rapid, a.rapid);
    EXPECT_EQ(g.feed.has_value(), a.feed.has_value());
    if (g.feed && a.feed) {
      EXPECT_NEAR(*g.feed, *a.feed, 1e-15);
    }
    EXPECT_FALSE(g.gamma.has_value());
    EXPECT_LT((g.R.transpose() * g.R - Matrix3::Identity()).norm(), 1e-12);
  }
  std::cout << "posted vs CL: max tool-axis difference " << max_angle / kDeg
            << " deg, max tip distance " << max_distance * 1e3 << " mm over "
            << cl->waypoints.size() << " moves\n";
  EXPECT_LT(max_angle, 0.01 * kDeg);
  EXPECT_LT(max_distance, 1.01e-4 * kInch);  // both files round to 0.0001 in
  // Feed of N90 "G01 ... F10." (in/min).
  EXPECT_DOUBLE_EQ(posted->waypoints[2].feed.value_or(0), 10 * kInch / 60);
}

TEST(GcodeTest, HeadAxesTurnTheToolAndTableAxesTheWorkpiece) {
  // A swivel head A about +X: A30 tilts the tool as Rx(30°) does.
  ToolpathReadOptions head;
  head.machine = MachineKinematics{{{'A', RotaryAxisCarrier::kHead, Vector3::UnitX()}}};
  absl::StatusOr<Toolpath> toolpath = Parse("G43.4 H1\nG0 X0 Y0 Z10 A30\n", head);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_LT((ToolAxis(toolpath->waypoints[0]) -
             Eigen::AngleAxisd(30 * kDeg, Vector3::UnitX()) * Vector3::UnitZ())
                .norm(),
            1e-12);
  // The same relative motion from a table A about +X.
  ToolpathReadOptions table;
  table.machine = MachineKinematics{{{'A', RotaryAxisCarrier::kTable, Vector3::UnitX()}}};
  absl::StatusOr<Toolpath> same = Parse("G43.4 H1\nG0 X0 Y0 Z10 A30\n", table);
  ASSERT_TRUE(same.ok()) << same.status();
  EXPECT_LT((ToolAxis(same->waypoints[0]) - ToolAxis(toolpath->waypoints[0])).norm(), 1e-12);
}

TEST(GcodeTest, MachineAxesNeedToolCentrePointControlWhenTurned) {
  const ToolpathReadOptions options = HaasUmc750();
  // Rotary axes at 0 (or a full turn): machine X Y Z are workpiece X Y Z.
  absl::StatusOr<Toolpath> flat = Parse("G0 B0 C360\nG0 X1 Y2 Z3\nG1 Z0 F100\n", options);
  ASSERT_TRUE(flat.ok()) << flat.status();
  EXPECT_EQ(flat->waypoints.size(), 3u);  // the first from the start pose (issue 12)
  EXPECT_EQ(flat->waypoints[0].axes_from_start, 7);
  EXPECT_LT((ToolAxis(flat->waypoints[0]) - Vector3::UnitZ()).norm(), 1e-12);

  absl::StatusOr<Toolpath> turned = Parse("G0 B0 C0\nG0 X1 Y2 Z3\nG1 B10 F100\n", options);
  ASSERT_FALSE(turned.ok());
  EXPECT_TRUE(Contains(turned.status().message(),
                       "part.nc:3: the rotary axes are turned (B10 C0) but no tool centre point "
                       "control (G43.4, G234, M429) is active"));
  // G49 ends TCPC (same modal group).
  absl::StatusOr<Toolpath> cancelled =
      Parse("G234 H1\nG0 B10 C0\nG0 X1 Y2 Z3\nG49\nG1 Z0 F100\n", options);
  ASSERT_FALSE(cancelled.ok());
  EXPECT_TRUE(Contains(cancelled.status().message(), "part.nc:5: the rotary axes are turned"));

  absl::StatusOr<Toolpath> unknown = Parse("G234 H1\nG0 B10\nG0 X1 Y2 Z3\n", options);
  ASSERT_FALSE(unknown.ok());
  EXPECT_TRUE(
      Contains(unknown.status().message(), "part.nc:2: rotary axis C has no known position here"));

  absl::StatusOr<Toolpath> undeclared = Parse("G234 H1\nG0 X1 Y2 Z3 A5\n", options);
  ASSERT_FALSE(undeclared.ok());
  EXPECT_TRUE(Contains(undeclared.status().message(),
                       "part.nc:2: word 'A5' names a rotary axis the declared machine does not "
                       "have (B, C)"));
}

TEST(GcodeTest, ParseToolpathDispatchesToTheGcodeReader) {
  absl::StatusOr<Toolpath> toolpath =
      ParseToolpath("G0 X1 Y2 Z3\n", ToolpathFormat::kGcode, "p.ngc");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->waypoints.size(), 1u);
  EXPECT_EQ(ToolpathFormatFromPath("a/b/part.NC").value_or(ToolpathFormat::kPoseCsv),
            ToolpathFormat::kGcode);
}

TEST(GcodeTest, InvalidOptionsNameTheField) {
  ToolpathReadOptions options;
  options.arc_tolerance = 0;
  absl::StatusOr<Toolpath> toolpath = Parse("G0 X1 Y2 Z3\n", options);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_TRUE(
      Contains(toolpath.status().message(), "ToolpathReadOptions.arc_tolerance must be > 0"));

  options = HaasUmc750();
  options.machine->rotary_axes[1].letter = 'B';
  toolpath = Parse("G0 X1 Y2 Z3\n", options);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_TRUE(Contains(toolpath.status().message(),
                       "ToolpathReadOptions.machine.rotary_axes[1].letter 'B' is already"));

  options = HaasUmc750();
  options.machine->rotary_axes[0].direction = Vector3::Zero();
  EXPECT_FALSE(Parse("G0 X1 Y2 Z3\n", options).ok());
  options = {};
  options.rapid_feed = -1;
  EXPECT_FALSE(Parse("G0 X1 Y2 Z3\n", options).ok());
}

struct ErrorCase {
  const char* name;
  std::string text;
  absl::StatusCode code;
  const char* message;
};

void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class GcodeErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(GcodeErrorTest, FailsWithCodeAndMessage) {
  const ErrorCase& c = GetParam();
  absl::StatusOr<Toolpath> toolpath = ParseGcode(c.text, "bad.nc");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), c.code) << toolpath.status();
  EXPECT_TRUE(Contains(toolpath.status().message(), c.message));
}

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;
const std::string kStart = "G0 X0 Y0 Z0\n";

INSTANTIATE_TEST_SUITE_P(
    Errors, GcodeErrorTest,
    ::testing::Values(
        ErrorCase{"WordWithoutNumber", kStart + "G1 X F100\n", kInvalid,
                  "bad.nc:2: word 'X' has no number: 'X F100'"},
        ErrorCase{"TruncatedBlock", kStart + "G1 X1 Y\n", kInvalid,
                  "bad.nc:2: word 'Y' has no number: 'Y'"},
        ErrorCase{"TwoDecimalPoints", kStart + "G1 X1.2.3\n", kInvalid,
                  "bad.nc:2: unexpected character: '.'"},
        ErrorCase{"NanIsNotANumber", kStart + "G1 Xnan\n", kInvalid,
                  "bad.nc:2: word 'X' has no number: 'Xnan'"},
        ErrorCase{"ExponentIsNotGcode", kStart + "G1 X1e3\n", kInvalid,
                  "bad.nc:2: unsupported word: 'e3'"},
        ErrorCase{"DoubleSign", kStart + "G1 X--1\n", kInvalid,
                  "bad.nc:2: word 'X' has no number: 'X--1'"},
        ErrorCase{"HugeNumber", kStart + "G1 X" + std::string(400, '9') + "\n", kInvalid,
                  "bad.nc:2: number out of range: 'X999"},
        ErrorCase{"CutterCompensation", kStart + "G41 D1 G1 X1\n", kInvalid,
                  "bad.nc:2: unsupported word: 'G41' (cutter radius compensation"},
        ErrorCase{"CannedCycleWithoutFeed", kStart + "G81 X1 Y1 Z-1 R1\n", kInvalid,
                  "bad.nc:2: canned cycle G81 with no feed F programmed"},
        ErrorCase{"InverseTimeWithoutF", kStart + "G93 G1 X1\n", kInvalid,
                  "bad.nc:2: a feed move in inverse time mode (G93) needs its own F"},
        ErrorCase{"VectorTcp", "G43.5 H1\n", kInvalid,
                  "bad.nc:1: unsupported word: 'G43.5' (tool centre point control with I J K"},
        ErrorCase{"UnknownG", kStart + "G12.3\n", kInvalid, "bad.nc:2: unsupported word: 'G12.3'"},
        ErrorCase{"FractionalM", kStart + "M50.5\n", kInvalid,
                  "bad.nc:2: unsupported word: 'M50.5' (an M code is a whole number)"},
        ErrorCase{"SubprogramNotInTheFile", kStart + "M98 P100\n", kInvalid,
                  "bad.nc:2: M98 P100 calls O100, which the file does not hold"},
        ErrorCase{"QOutsideItsCodes", kStart + "G1 X1 Q5\n", kInvalid,
                  "bad.nc:2: word 'Q5' is only read with G64"},
        ErrorCase{"UnsupportedLetter", kStart + "G1 X1 W5\n", kInvalid,
                  "bad.nc:2: unsupported word: 'W5'"},
        ErrorCase{"DLetter", kStart + "G40 D1\n", kInvalid, "bad.nc:2: unsupported word: 'D1'"},
        ErrorCase{"CommentNotClosed", kStart + "G1 X1 (open\n", kInvalid,
                  "bad.nc:2: comment is not closed: '(open'"},
        ErrorCase{"BinaryGarbage", kStart + "G1 X1 \x01\xff\n", kInvalid,
                  "bad.nc:2: unexpected character: '\\x01'"},
        ErrorCase{"NulByte", kStart + std::string("G1 X\0", 5) + "\n", kInvalid,
                  "bad.nc:2: word 'X' has no number: 'X\\x00'"},
        ErrorCase{"TwoMotionCodes", kStart + "G0 G1 X1\n", kInvalid,
                  "bad.nc:2: two codes of one modal group in a block: 'G0' and 'G1'"},
        ErrorCase{"TwoUnits", "G20 G21\n", kInvalid, "bad.nc:1: two codes of one modal group"},
        ErrorCase{"LetterTwice", kStart + "G1 X1 X2\n", kInvalid,
                  "bad.nc:2: word 'X' appears twice in the block: 'X1' and 'X2'"},
        ErrorCase{"ZeroFeed", kStart + "G1 X1 F0\n", kInvalid, "bad.nc:2: feed must be > 0: 'F0'"},
        ErrorCase{"NegativeFeed", kStart + "G1 X1 F-5\n", kInvalid,
                  "bad.nc:2: feed must be > 0: 'F-5'"},
        ErrorCase{"NegativeSpindle", "S-100\n", kInvalid, "bad.nc:1: spindle speed must be >= 0"},
        ErrorCase{"FractionalH", "G43 H1.5\n", kInvalid,
                  "bad.nc:1: tool length offset number must be a whole number"},
        ErrorCase{"WorkOffsetNeverSet", "G54\n" + kStart + "G55 G1 X1\n", kInvalid,
                  "bad.nc:3: the program switches to G55 but never sets its X offset"},
        ErrorCase{"BlockAfterEnd", kStart + "M30\nG1 X1\n", kInvalid,
                  "bad.nc:3: block after the end of the program (M2/M30 on line 2)"},
        ErrorCase{"NoMotionMode", "X1 Y2 Z3\n", kInvalid,
                  "bad.nc:1: axis words with no motion mode in effect"},
        ErrorCase{"ArcWordOutsideArc", kStart + "G1 X1 I5\n", kInvalid,
                  "bad.nc:2: word 'I5' is only read in an arc (G2/G3)"},
        ErrorCase{"DwellWordOutsideG4", kStart + "G1 X1 P5\n", kInvalid,
                  "bad.nc:2: word 'P5' is only read with G4 (dwell)"},
        ErrorCase{"DwellWithAxis", kStart + "G4 P1 Y2\n", kInvalid,
                  "bad.nc:2: word 'Y2' in a G4 (dwell) block"},
        ErrorCase{"ArcFromUnknownPosition", "G2 X1 Y1 I1\n", kInvalid,
                  "bad.nc:1: arc (G2/G3) from an unknown position"},
        ErrorCase{"ArcWithoutCentre", kStart + "G2 X1 Y1\n", kInvalid,
                  "bad.nc:2: an arc (G2/G3) needs its centre (I J K) or its radius (R)"},
        ErrorCase{"ArcNotOnOneCircle", kStart + "G2 X10 Y0 I1 J0\n", kInvalid,
                  "bad.nc:2: arc start and end are not on one circle"},
        ErrorCase{"ArcRadiusTooSmall", kStart + "G2 X10 Y0 R2\n", kInvalid,
                  "bad.nc:2: arc radius 'R2' is smaller than half the distance"},
        ErrorCase{"ArcWithRotary", "(cellpath: abc=angles)\n" + kStart + "G2 X10 Y0 I5 A3\n",
                  kInvalid, "bad.nc:3: rotary or angle words (A B C) in an arc block"},
        ErrorCase{"ArcOffPlaneCentre", kStart + "G17 G2 X10 Y0 I5 K1\n", kInvalid,
                  "bad.nc:2: word 'K1' is along the normal of the arc's plane"},
        ErrorCase{"NoMoves", "%\nG21 G90\nM30\n%\n", kInvalid, "bad.nc: has no moves"},
        ErrorCase{"Empty", "", kInvalid, "bad.nc: has no moves"},
        ErrorCase{"OverlongLine", kStart + "(" + std::string(kMaxGcodeLineBytes, 'x') + ")\n",
                  kInvalid, "bad.nc:2: line is 4098 bytes long"}),
    [](const ::testing::TestParamInfo<ErrorCase>& param) { return std::string(param.param.name); });

TEST(GcodeTest, OversizeTextIsResourceExhaustedQuickly) {
  const auto begin = std::chrono::steady_clock::now();
  std::string text(100u << 20, ' ');  // 100 MiB
  text.replace(0, kStart.size(), kStart);
  absl::StatusOr<Toolpath> toolpath = ParseGcode(text, "big.nc");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "big.nc: is 104857600 bytes"));
  EXPECT_LT(seconds, 2.0);
}

TEST(GcodeTest, TooManyLinesIsResourceExhausted) {
  const std::string text = kStart + std::string(kMaxGcodeLines, '\n');
  absl::StatusOr<Toolpath> toolpath = ParseGcode(text, "many.nc");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "many.nc:4000001: more than the limit"));
}

TEST(GcodeTest, TooManyArcPointsIsResourceExhausted) {
  // An arc tolerance below its range (core/common/input_ranges.h) is refused first; within
  // the ranges one arc needs at most some 10^5 points (a 141 m radius at 0.1 µm), below the
  // waypoint limit, which the interpolation still honours.
  ToolpathReadOptions options;
  options.arc_tolerance = 1e-15;
  absl::StatusOr<Toolpath> toolpath =
      ParseGcode("G0 X1000 Y0 Z0\nG2 X1000 Y0 I-1000 F100\n", "arc.nc", options);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(toolpath.status().message(),
                       "ToolpathReadOptions.arc_tolerance must be within [1e-07, 1] m"));
  internal::Arc arc{Vector3(100, 0, 0), Vector3(100, 0, 0), Vector3::Zero(), Vector3::UnitZ(),
                    2 * std::numbers::pi};
  std::vector<internal::ArcPoint> points;
  EXPECT_FALSE(internal::InterpolateArc(arc, 1e-7, 1000, &points));
  EXPECT_TRUE(points.empty());
  EXPECT_TRUE(internal::InterpolateArc(arc, 1e-7, 100000, &points));
  EXPECT_GT(points.size(), 1000u);
}

// Issue 10: every number within its range, refused naming the line and the word.
TEST(GcodeTest, NumbersOutOfRangeAreRefusedNamingTheLineAndWord) {
  const std::pair<std::string, std::string> cases[] = {
      {"G1 X1000000000 Y0 Z0 F600\n", "bad.nc:1: X must be within ±100000 mm, got 1e+09"},
      {"G20 G1 X0 Y0 Z4000 F60\n", "bad.nc:1: Z must be within ±3937.01 in, got 4000"},
      {"G1 X0 Y0 Z0 F600\nG2 X0 Y0 I200000\n", "bad.nc:2: I must be within"},
      {"(cellpath: abc=angles)\nG1 X0 Y0 Z0 A40000 F600\n",
       "bad.nc:2: A must be within ±36000 deg"},
      {"G1 X0 Y0 Z0 F0.000000001\n",
       "bad.nc:1: feed must be within [0.06, 6e+06] mm/min, got 1e-09"},
      {"G1 X0 Y0 Z0 F100000000000\n", "bad.nc:1: feed must be within"},
      // Increments add up past the range: the position is refused, not the word.
      {"G90 G1 X0 Y0 Z0 F600\nG91 X60000\nX60000\n",
       "bad.nc:3: the position's X must be within ±100000 mm, got 120000"},
      {"(cellpath: abc=angles)\nG90 G1 X0 Y0 Z0 C30000 F600\nG91 C30000\n",
       "bad.nc:3: the angle C must be within ±36000 deg"},
  };
  for (const auto& [text, message] : cases) {
    SCOPED_TRACE(text);
    absl::StatusOr<Toolpath> toolpath = ParseGcode(text, "bad.nc");
    ASSERT_FALSE(toolpath.ok());
    EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(Contains(toolpath.status().message(), message));
  }
}

// Random corruption of real programs: a status or a result, never a crash or a hang.
TEST(GcodeTest, RandomCorruptionNeverCrashes) {
  std::vector<std::string> programs = {
      "%\nO1\nN5 G21 G90 G17\nG0 X0 Y0 Z5 A10 B-5 C3\nG1 Z0 F600\nX10 Y5\n"
      "G2 X20 Y5 I5 J0\nG3 X10 Y5 R5\nG91 G1 X-1\nG90 G28 Z0\nM30\n%\n"};
  if (HaveNxFixtures()) programs.push_back(ReadText(NxDir() + "PostProcessed_Variable_Axis.txt"));
  const std::vector<ToolpathReadOptions> options = {ToolpathReadOptions{}, HaasUmc750()};
  std::mt19937 random(20240612);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::string alphabet = "GXYZABCFIJKRMN0123456789.-+ ()%;/\n";
  int ok = 0, failed = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    std::string text = programs[trial % programs.size()];
    const int edits = 1 + static_cast<int>(random() % 6);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = random() % text.size();
      switch (random() % 4) {
        case 0:
          text[at] = static_cast<char>(byte(random));
          break;
        case 1:
          text[at] = alphabet[random() % alphabet.size()];
          break;
        case 2:
          text.erase(at, 1 + random() % 8);
          break;
        default:
          text = text.substr(0, at) + alphabet[random() % alphabet.size()] + text.substr(at);
          break;
      }
      if (text.empty()) text.push_back('G');
    }
    absl::StatusOr<Toolpath> toolpath = ParseGcode(text, "fuzz.nc", options[trial % 2]);
    if (toolpath.ok()) {
      ++ok;
      for (const Waypoint& waypoint : toolpath->waypoints) {
        ASSERT_TRUE(waypoint.p.allFinite());
        ASSERT_TRUE(waypoint.R.allFinite());
      }
    } else {
      ++failed;
      EXPECT_TRUE(toolpath.status().code() == absl::StatusCode::kInvalidArgument ||
                  toolpath.status().code() == absl::StatusCode::kResourceExhausted)
          << toolpath.status();
    }
  }
  std::cout << ok << " corrupted inputs parsed, " << failed << " refused\n";
  EXPECT_EQ(ok + failed, 1500);
}

}  // namespace
}  // namespace cellpath::core
