#include "core/toolpath/apt_cl.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core {
namespace {

// CIRCLE records here are NX's: the sense is said, as a file without NX's marks must.
ToolpathReadOptions Nx(ToolpathReadOptions options = {}) {
  if (!options.apt_circle_sense) options.apt_circle_sense = AptCircleSense::kClockwise;
  return options;
}

constexpr double kInch = 0.0254;

::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (absl::StrContains(text, part)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

std::string NxDir() { return std::string(CELLPATH_SHARED_DIR) + "/fixtures/toolpaths/nx_clsf/"; }

bool HaveNxFixtures() {
  return std::filesystem::exists(NxDir() + "APT_Variable_Axis.txt") &&
         std::filesystem::exists(NxDir() + "APT_Zig_Zag_Smoothed.txt");
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

// The numbers of each line starting with `prefix` (e.g. "GOTO/"), by 1-based line, read here
// with a plain split, independently of the reader.
std::map<int, std::vector<double>> RecordsOf(const std::string& text, absl::string_view prefix) {
  std::map<int, std::vector<double>> records;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (!absl::StartsWith(line, prefix)) continue;
    std::vector<double>& values = records[line_number];
    for (absl::string_view field : absl::StrSplit(line.substr(prefix.size()), ',')) {
      double value = 0;
      if (absl::SimpleAtod(field, &value)) values.push_back(value);
    }
  }
  return records;
}

Vector3 ToolAxis(const Waypoint& waypoint) { return waypoint.R * Vector3::UnitZ(); }

absl::StatusOr<Toolpath> Parse(const std::string& text, const ToolpathReadOptions& options = {}) {
  return ParseAptCl(text, "part.cls", Nx(options));
}

TEST(AptClTest, NxVariableAxisFileAccountsForEveryGoto) {
  if (!HaveNxFixtures()) GTEST_SKIP() << "no shared fixtures at " << NxDir();
  const std::string text = ReadText(NxDir() + "APT_Variable_Axis.txt");
  const std::map<int, std::vector<double>> gotos = RecordsOf(text, "GOTO/");
  ASSERT_EQ(gotos.size(), 348u);  // as the fixture README says
  absl::StatusOr<Toolpath> toolpath = ReadAptCl(NxDir() + "APT_Variable_Axis.txt");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->source, "APT_Variable_Axis.txt");
  EXPECT_EQ(toolpath->frame, "workpiece");
  ASSERT_EQ(toolpath->waypoints.size(), gotos.size());
  // Each waypoint is one GOTO, in order, in inches (FEDRAT/IPM: an inch part), the tool axis
  // carried over where a GOTO has only x, y, z.
  Vector3 axis = Vector3::UnitZ();
  auto record = gotos.begin();
  for (std::size_t i = 0; i < gotos.size(); ++i, ++record) {
    SCOPED_TRACE(record->first);
    const Waypoint& waypoint = toolpath->waypoints[i];
    const std::vector<double>& v = record->second;
    ASSERT_TRUE(v.size() == 3 || v.size() == 6);
    EXPECT_EQ(waypoint.source_line, record->first);
    EXPECT_LT((waypoint.p - Vector3(v[0], v[1], v[2]) * kInch).norm(), 1e-12);
    if (v.size() == 6) axis = Vector3(v[3], v[4], v[5]).normalized();
    EXPECT_LT((ToolAxis(waypoint) - axis).norm(), 1e-12);
    EXPECT_LT((waypoint.R.transpose() * waypoint.R - Matrix3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(waypoint.R.determinant(), 1.0, 1e-12);
    EXPECT_FALSE(waypoint.gamma.has_value());
    // The spin carries over: neighbours differ by the turn of the axis alone.
    if (i > 0) {
      const Waypoint& previous = toolpath->waypoints[i - 1];
      EXPECT_NEAR(RotationAngle(previous.R, waypoint.R),
                  AngleBetween(ToolAxis(previous), ToolAxis(waypoint)), 1e-12);
    }
  }
  // Spot checks: the first GOTO (line 10) and FEDRAT/IPM,10 from line 15 on.
  const Waypoint& first = toolpath->waypoints.front();
  EXPECT_EQ(first.source_line, 10);
  EXPECT_NEAR(first.p.x(), -4.2721 * 0.0254, 1e-15);
  EXPECT_NEAR(first.p.y(), -3.0148 * 0.0254, 1e-15);
  EXPECT_NEAR(first.p.z(), 3.0 * 0.0254, 1e-15);
  EXPECT_NEAR(ToolAxis(first).x(), -0.3778015, 1e-6);
  EXPECT_TRUE(first.rapid);
  EXPECT_TRUE(toolpath->waypoints[1].rapid);
  EXPECT_FALSE(toolpath->waypoints[1].feed.has_value());
  EXPECT_FALSE(toolpath->waypoints[2].rapid);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[2].feed.value_or(0), 10 * kInch / 60);
  EXPECT_TRUE(toolpath->waypoints.back().rapid);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[toolpath->waypoints.size() - 2].feed.value_or(0),
                   10 * kInch / 60);
}

TEST(AptClTest, NxZigZagFileInterpolatesItsCircles) {
  if (!HaveNxFixtures()) GTEST_SKIP() << "no shared fixtures at " << NxDir();
  const std::string text = ReadText(NxDir() + "APT_Zig_Zag_Smoothed.txt");
  const std::map<int, std::vector<double>> gotos = RecordsOf(text, "GOTO/");
  const std::map<int, std::vector<double>> circles = RecordsOf(text, "CIRCLE/");
  ASSERT_EQ(gotos.size(), 75u);
  ASSERT_EQ(circles.size(), 35u);
  ToolpathReadOptions options;
  absl::StatusOr<Toolpath> toolpath = ReadAptCl(NxDir() + "APT_Zig_Zag_Smoothed.txt", options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  // Every GOTO is one waypoint; every other waypoint is a point of a CIRCLE.
  std::map<int, std::vector<const Waypoint*>> by_line;
  for (const Waypoint& waypoint : toolpath->waypoints)
    by_line[waypoint.source_line].push_back(&waypoint);
  std::size_t circle_points = 0;
  for (const auto& [line, points] : by_line) {
    if (gotos.count(line)) {
      EXPECT_EQ(points.size(), 1u) << line;
    } else {
      ASSERT_TRUE(circles.count(line)) << "waypoint from line " << line;
      circle_points += points.size();
    }
  }
  EXPECT_EQ(toolpath->waypoints.size(), gotos.size() + circle_points);
  EXPECT_GT(circle_points, 35u * 5);
  // Spot check in mm: the first GOTO and FEDRAT/MMPM,250.
  EXPECT_LT((toolpath->waypoints[0].p - Vector3(-2.5559, 157.5807, 43.0) * 1e-3).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[2].feed.value_or(0), 0.250 / 60);
  // Each arc: its points on the circle, chords within the tolerance, turning clockwise about
  // the CIRCLE's axis, a quarter turn at most (NX's zig-zag corners and lead arcs).
  for (const auto& [line, v] : circles) {
    SCOPED_TRACE(line);
    const Vector3 center = Vector3(v[0], v[1], v[2]) * 1e-3;
    const Vector3 normal = -Vector3(v[3], v[4], v[5]);  // clockwise about (i, j, k)
    const double radius = v[6] * 1e-3;
    // The arc ends at the first GOTO after the CIRCLE; its points (a short arc may have
    // none) come right before, and the waypoint before them is the start.
    const int end_line = gotos.upper_bound(line)->first;
    ASSERT_EQ(by_line[end_line].size(), 1u);
    const std::size_t end =
        static_cast<std::size_t>(by_line[end_line].front() - toolpath->waypoints.data());
    const std::size_t count = by_line.count(line) ? by_line[line].size() : 0;
    ASSERT_GE(end, count + 1);
    for (std::size_t k = end - count; k < end; ++k) {
      EXPECT_EQ(toolpath->waypoints[k].source_line, line);
    }
    double turned = 0;
    for (std::size_t k = end - count; k <= end; ++k) {
      const Vector3 a = toolpath->waypoints[k - 1].p - center;
      const Vector3 b = toolpath->waypoints[k].p - center;
      EXPECT_NEAR(b.norm(), radius, 5e-8);  // the file rounds to 0.1 µm
      const double step = std::atan2(normal.dot(a.cross(b)), a.dot(b));
      EXPECT_GT(step, 0);
      turned += step;
      const double chord = (b - a).norm();
      EXPECT_LE(radius - std::sqrt(radius * radius - chord * chord / 4),
                options.arc_tolerance * (1 + 1e-6));
    }
    EXPECT_LE(turned, 90.01 * std::numbers::pi / 180);
    // As few points as the tolerance allows: equal chords of r·(1 − cos(Δ/2)) ≤ tolerance.
    const double step = 2 * std::acos(1 - options.arc_tolerance / radius);
    EXPECT_EQ(count, static_cast<std::size_t>(std::ceil(turned / step - 1e-9)) - 1);
  }
}

TEST(AptClTest, CircleSenseOptionTurnsTheOtherWay) {
  const std::string text = "UNITS/MM\nGOTO/10,0,0\nCIRCLE/0,0,0,0,0,1,10\nGOTO/0,10,0\n";
  ToolpathReadOptions creo;
  creo.apt_circle_sense = AptCircleSense::kCounterclockwise;
  absl::StatusOr<Toolpath> ccw = Parse(text, creo);
  absl::StatusOr<Toolpath> cw = Parse(text);
  ASSERT_TRUE(ccw.ok()) << ccw.status();
  ASSERT_TRUE(cw.ok()) << cw.status();
  // Counterclockwise about +z from (10,0) to (0,10): a quarter; clockwise: three quarters.
  EXPECT_GT(cw->waypoints.size(), 2 * ccw->waypoints.size());
  EXPECT_GT(ccw->waypoints[1].p.x(), 0);
  EXPECT_GT(ccw->waypoints[1].p.y(), 0);
  EXPECT_LT(cw->waypoints[1].p.y(), 0);
}

// A CIRCLE's sense differs between CAM systems: without the option, it is NX's only where
// the file shows NX wrote it (a TOOL PATH record or its listing header); elsewhere refused,
// naming both senses and the flag.
TEST(AptClTest, ACircleWhoseSenseTheFileDoesNotShowIsRefused) {
  const std::string arc = "UNITS/MM\nGOTO/10,0,0\nCIRCLE/0,0,0,0,0,1,10\nGOTO/0,10,0\n";
  absl::StatusOr<Toolpath> unknown = ParseAptCl(arc, "part.cls");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("part.cls:3"), std::string::npos) << unknown.status();
  EXPECT_NE(unknown.status().message().find("--apt-circle-sense cw|ccw"), std::string::npos);
  absl::StatusOr<Toolpath> nx = ParseAptCl("TOOL PATH/FLOOR,TOOL,MILL_10\n" + arc, "part.cls");
  ASSERT_TRUE(nx.ok()) << nx.status();
  absl::StatusOr<Toolpath> said = ParseAptCl(arc, "part.cls", Nx());
  ASSERT_TRUE(said.ok()) << said.status();
  ASSERT_EQ(nx->waypoints.size(), said->waypoints.size());
  EXPECT_LT((nx->waypoints[1].p - said->waypoints[1].p).norm(), 1e-12);
  // A TOOL PATH after the CIRCLE does not count: the sense must be known when it is read.
  EXPECT_FALSE(ParseAptCl(arc + "TOOL PATH/FLOOR,TOOL,MILL_10\n", "part.cls").ok());
}

TEST(AptClTest, FullCircleHelixAndAxisTurn) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "UNITS/MM\n"
      "GOTO/5,0,0,0,0,1\n"
      "CIRCLE/0,0,0,0,0,1,5\n"
      "GOTO/5,0,0\n"                // back to the start: a full circle
      "CIRCLE/0,0,-2,0,0,1,5\n"     // helix down to z = -2
      "GOTO/-5,0,-2,0,0.6,0.8\n");  // half a turn, the axis tilting
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  std::vector<const Waypoint*> full, helix;
  for (const Waypoint& waypoint : toolpath->waypoints) {
    if (waypoint.source_line == 3) full.push_back(&waypoint);
    if (waypoint.source_line == 5) helix.push_back(&waypoint);
  }
  // r(1 − cos(Δ/2)) ≤ 10 µm on r = 5 mm: Δ ≤ 7.25°, so ≥ 50 segments on a full turn.
  EXPECT_GE(full.size(), 49u);
  EXPECT_GE(helix.size(), 24u);
  double previous_z = 0, previous_tilt = 0;
  for (const Waypoint* point : helix) {
    EXPECT_LT(point->p.z(), previous_z);
    const double tilt = AngleBetween(ToolAxis(*point), Vector3::UnitZ());
    EXPECT_GT(tilt, previous_tilt);
    previous_z = point->p.z();
    previous_tilt = tilt;
    EXPECT_NEAR(Vector3(point->p.x(), point->p.y(), 0).norm(), 0.005, 1e-12);
  }
  EXPECT_LT((ToolAxis(toolpath->waypoints.back()) - Vector3(0, 0.6, 0.8)).norm(), 1e-12);
}

TEST(AptClTest, UnitsRecordsAndTheirDefaults) {
  // A UNITS record governs what follows it.
  absl::StatusOr<Toolpath> inch =
      Parse("UNITS/INCHES\nGOTO/1,2,3\nFEDRAT/10\nUNITS/MM\nGOTO/1,2,3\n");
  ASSERT_TRUE(inch.ok()) << inch.status();
  EXPECT_LT((inch->waypoints[0].p - Vector3(1, 2, 3) * kInch).norm(), 1e-15);
  EXPECT_LT((inch->waypoints[1].p - Vector3(1, 2, 3) * 1e-3).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(inch->waypoints[1].feed.value_or(0), 10 * kInch / 60);  // plain: inch/min then
  // Without UNITS, the FEDRAT unit word says the part's unit, even after the first GOTO.
  absl::StatusOr<Toolpath> ipm = Parse("GOTO/1,2,3\nFEDRAT/IPM,20\nGOTO/2,2,3\n");
  ASSERT_TRUE(ipm.ok()) << ipm.status();
  EXPECT_NEAR(ipm->waypoints[0].p.x(), kInch, 1e-15);
  absl::StatusOr<Toolpath> mmpm = Parse("GOTO/1,2,3\nFEDRAT/ 250.0 , MMPM\nGOTO/2,2,3\n");
  ASSERT_TRUE(mmpm.ok()) << mmpm.status();
  EXPECT_NEAR(mmpm->waypoints[0].p.x(), 0.001, 1e-15);
  EXPECT_DOUBLE_EQ(mmpm->waypoints[1].feed.value_or(0), 0.250 / 60);
  // Nothing says: the option's default (mm unless set).
  absl::StatusOr<Toolpath> plain = Parse("GOTO/1,2,3\nFEDRAT/100\nGOTO/2,2,3\n");
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_NEAR(plain->waypoints[0].p.x(), 0.001, 1e-15);
  EXPECT_DOUBLE_EQ(plain->waypoints[1].feed.value_or(0), 0.100 / 60);
  ToolpathReadOptions options;
  options.default_length_unit = LengthUnit::kIn;
  absl::StatusOr<Toolpath> by_option = Parse("GOTO/1,2,3\n", options);
  ASSERT_TRUE(by_option.ok()) << by_option.status();
  EXPECT_NEAR(by_option->waypoints[0].p.x(), kInch, 1e-15);
  // An explicit feed unit applies whatever the length unit.
  absl::StatusOr<Toolpath> mixed = Parse("UNITS/MM\nGOTO/1,2,3\nFEDRAT/IPM,10\nGOTO/2,2,3\n");
  ASSERT_TRUE(mixed.ok()) << mixed.status();
  EXPECT_NEAR(mixed->waypoints[0].p.x(), 0.001, 1e-15);
  EXPECT_DOUBLE_EQ(mixed->waypoints[1].feed.value_or(0), 10 * kInch / 60);
}

TEST(AptClTest, RapidAppliesToTheNextMoveOnly) {
  ToolpathReadOptions options;
  options.rapid_feed = 0.4;
  absl::StatusOr<Toolpath> toolpath =
      Parse("FEDRAT/MMPM,600\nRAPID\nGOTO/0,0,50\nPAINT/COLOR,3\nGOTO/0,0,5\nRAPID\nGOTO/0,0,60\n",
            options);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_TRUE(toolpath->waypoints[0].rapid);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[0].feed.value_or(0), 0.4);
  EXPECT_FALSE(toolpath->waypoints[1].rapid);
  EXPECT_DOUBLE_EQ(toolpath->waypoints[1].feed.value_or(0), 0.010);
  EXPECT_TRUE(toolpath->waypoints[2].rapid);
}

TEST(AptClTest, ContinuationLinesCommentsAndSkippedRecords) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "$$ a comment line\r\n"
      "PARTNO/TEST PART\r\n"
      "MACHIN/MILL,1\r\n"
      "TOOL PATH/OP1,TOOL,EM10\r\n"
      "TLDATA/MILL,10.0,0.0,50.0,0.0,0.0\r\n"
      "LOADTL/1\r\n"
      "SPINDL/RPM,12000,CLW\r\n"
      "COOLNT/ON\r\n"
      "MULTAX/ON\r\n"
      "units / mm $$ lower case and blanks\r\n"
      "GOTO / 1.0, 2.0, $\r\n"
      "   3.0, 0.0, $ $$ a comment inside the record\r\n"
      "0.0, 1.0\r\n"
      "goto/4,5,6 $$ trailing comment\r\n"
      "PPRINT/ANY TEXT, EVEN 1,2,3\r\n"
      "DELAY/2\r\n"
      "OPSTOP\r\n"
      "SELCTL/2\r\nCUTTER/10\r\nTOOLNO/2\r\nLOAD/TOOL,2\r\nSTOP\r\n"
      "END-OF-PATH\r\n"
      "END\r\n"  // the end of a program section: the next section is read
      "GOTO/7,8,9\r\n"
      "end\r\n"
      "FINI\r\n"
      "$$ comments and the listing note may follow FINI\r\n"
      "\r\n"
      "Tool Path Listing has 30 lines.");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_EQ(toolpath->waypoints[0].source_line, 11);  // a continued record: its first line
  EXPECT_LT((toolpath->waypoints[0].p - Vector3(1, 2, 3) * 1e-3).norm(), 1e-15);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 14);
  EXPECT_EQ(toolpath->waypoints[2].source_line, 25);
  EXPECT_LT((toolpath->waypoints[2].p - Vector3(7, 8, 9) * 1e-3).norm(), 1e-15);
}

// The tool axis circles −z at 10° twice, 5° a step: the reader's spin follows it (parallel
// transport), where the smallest rotation from e_z of each axis alone would swing the spin
// by almost twice the azimuth step between neighbours.
TEST(AptClTest, SpinVariesContinuouslyAsTheAxisCirclesMinusZ) {
  constexpr double kTilt = 10 * std::numbers::pi / 180;
  constexpr int kSteps = 72;  // per loop
  std::string text = "UNITS/MM\n";
  std::vector<Vector3> axes;
  for (int i = 0; i <= 2 * kSteps; ++i) {
    const double azimuth = 2 * std::numbers::pi * i / kSteps;
    const Vector3 axis(std::sin(kTilt) * std::cos(azimuth), std::sin(kTilt) * std::sin(azimuth),
                       -std::cos(kTilt));
    axes.push_back(axis);
    char record[160];
    std::snprintf(record, sizeof record, "GOTO/%d,0,0,%.17g,%.17g,%.17g\n", i, axis.x(), axis.y(),
                  axis.z());
    text += record;
  }
  absl::StatusOr<Toolpath> toolpath = Parse(text);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), axes.size());
  // The first: the smallest rotation from e_z (about the horizontal normal of e_z and O_0).
  const Vector3 n0 = Vector3::UnitZ().cross(axes[0]).normalized();
  EXPECT_LT((w[0].R - AxisAngle(n0, AngleBetween(Vector3::UnitZ(), axes[0]))).norm(), 1e-12);
  double independent_jump = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_LT((ToolAxis(w[i]) - axes[i]).norm(), 1e-12);
    EXPECT_LT((w[i].R.transpose() * w[i].R - Matrix3::Identity()).norm(), 1e-12);
    EXPECT_FALSE(w[i].gamma.has_value());
    if (i == 0) continue;
    // No turn beyond the axis change: R_{i−1}ᵀ·R_i turns by the axis angle, about an axis
    // perpendicular to the tool axis (no spin).
    const double axis_change = AngleBetween(axes[i - 1], axes[i]);
    EXPECT_NEAR(RotationAngle(w[i - 1].R, w[i].R), axis_change, 1e-12);
    const Eigen::AngleAxisd local(w[i - 1].R.transpose() * w[i].R);
    EXPECT_NEAR(local.axis().z(), 0.0, 1e-9);
    EXPECT_LT(
        (w[i].R - AxisAngle(axes[i - 1].cross(axes[i]).normalized(), axis_change) * w[i - 1].R)
            .norm(),
        1e-12);
    independent_jump =
        std::max(independent_jump, RotationAngle(internal::RotationFromToolAxis(axes[i - 1]),
                                                 internal::RotationFromToolAxis(axes[i])) -
                                       axis_change);
  }
  // The old rule (each axis alone) turns neighbours by about 9° more than their axes.
  EXPECT_GT(independent_jump, 4 * std::numbers::pi / 180);
  RecordProperty("independent_jump_deg", std::to_string(independent_jump * 180 / std::numbers::pi));
  // Holonomy: after each loop the frame comes back turned about the axis by the solid angle
  // the axis enclosed (the spherical 72-gon about −z, Girard's theorem by a fan of
  // triangles), in the sense it went round (right-handed about +z, so −area about O ≈ −z).
  const Vector3 c = -Vector3::UnitZ();
  double area = 0;
  for (int i = 0; i < kSteps; ++i) {
    const Vector3& a = axes[i];
    const Vector3& b = axes[i + 1];
    area += 2 * std::atan2(std::abs(c.dot(a.cross(b))), 1 + a.dot(b) + b.dot(c) + c.dot(a));
  }
  EXPECT_NEAR(area, 2 * std::numbers::pi * (1 - std::cos(kTilt)), 2e-4);
  for (int loop = 1; loop <= 2; ++loop) {
    const Matrix3& start = w[0].R;
    const Matrix3& end = w[loop * kSteps].R;
    const Vector3 x0 = start.col(0), x1 = end.col(0);
    const double spin = std::atan2(axes[0].dot(x0.cross(x1)), x0.dot(x1));
    EXPECT_NEAR(spin, -loop * area, 1e-9) << loop;
  }
}

// A tool axis that reverses exactly turns half a turn about the previous R's x axis; one a
// hair from reversal (closer than kToolAxisReversalAngle) likewise, and one further off
// about the normal of the two axes, the tool axis landing on the given one either way.
TEST(AptClTest, ExactReversalTurnsAboutThePreviousXAxis) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "UNITS/MM\n"
      "GOTO/0,0,0,0,0,1\n"
      "GOTO/0,0,1,0,0,-1\n"  // reversal from R = I: a half turn about x
      "GOTO/0,0,2,1,0,0\n"
      "GOTO/0,0,3,-1,0,0\n"  // reversal from a turned R
      "GOTO/0,0,4,1,1e-12,0\n"
      "GOTO/0,0,5,-1,2e-6,0\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), 6u);
  EXPECT_LT((w[0].R - Matrix3::Identity()).norm(), 1e-15);
  EXPECT_LT((w[1].R - AxisAngle(Vector3::UnitX(), std::numbers::pi)).norm(), 1e-12);
  for (int i : {1, 3, 4}) {
    SCOPED_TRACE(i);
    const Matrix3& previous = w[i - 1].R;
    EXPECT_LT((w[i].R - AxisAngle(previous.col(0), std::numbers::pi) * previous).norm(), 1e-9);
    EXPECT_NEAR(RotationAngle(previous, w[i].R), std::numbers::pi, 1e-9);
  }
  EXPECT_LT((ToolAxis(w[3]) + Vector3::UnitX()).norm(), 1e-12);
  EXPECT_LT((ToolAxis(w[4]) - Vector3(1, 1e-12, 0).normalized()).norm(), 1e-15);
  // 2e-6 rad from the reversal: about the normal (+z here) by π − 2e-6, exact to rounding.
  const Vector3 last = Vector3(-1, 2e-6, 0).normalized();
  EXPECT_LT((ToolAxis(w[5]) - last).norm(), 1e-15);
  const double change = AngleBetween(ToolAxis(w[4]), last);
  EXPECT_NEAR(RotationAngle(w[4].R, w[5].R), change, 1e-12);
  const Vector3 normal = ToolAxis(w[4]).cross(last).normalized();
  EXPECT_LT((w[5].R - AxisAngle(normal, change) * w[4].R).norm(), 1e-9);
  for (const Waypoint& waypoint : w) {
    EXPECT_LT((waypoint.R.transpose() * waypoint.R - Matrix3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(waypoint.R.determinant(), 1.0, 1e-12);
  }
}

TEST(AptClTest, MsysIsReadAndAppliedOnRequest) {
  const std::string text =
      "UNITS/MM\n"
      "MSYS/100,0,0,0,1,0,-1,0,0\n"  // MCS origin (100,0,0), x along +y, y along −x
      "GOTO/10,0,0,1,0,0\n";
  absl::StatusOr<Toolpath> mcs = Parse(text);
  ASSERT_TRUE(mcs.ok()) << mcs.status();
  EXPECT_LT((mcs->waypoints[0].p - Vector3(0.010, 0, 0)).norm(), 1e-15);
  EXPECT_LT((ToolAxis(mcs->waypoints[0]) - Vector3::UnitX()).norm(), 1e-12);
  ToolpathReadOptions options;
  options.apt_apply_msys = true;
  absl::StatusOr<Toolpath> absolute = Parse(text, options);
  ASSERT_TRUE(absolute.ok()) << absolute.status();
  EXPECT_LT((absolute->waypoints[0].p - Vector3(0.100, 0.010, 0)).norm(), 1e-15);
  EXPECT_LT((ToolAxis(absolute->waypoints[0]) - Vector3::UnitY()).norm(), 1e-12);
}

TEST(AptClTest, ToolAxisCloseToUnitIsNormalized) {
  absl::StatusOr<Toolpath> toolpath = Parse("GOTO/0,0,0,0,0,1.0005\nGOTO/1,0,0,0.6,0,0.7998\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_LT((ToolAxis(toolpath->waypoints[0]) - Vector3::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(ToolAxis(toolpath->waypoints[1]).norm(), 1.0, 1e-12);
  // An axis pointing down (machining from below) is a half turn about x.
  absl::StatusOr<Toolpath> down = Parse("GOTO/0,0,0,0,0,-1\n");
  ASSERT_TRUE(down.ok()) << down.status();
  EXPECT_LT((ToolAxis(down->waypoints[0]) + Vector3::UnitZ()).norm(), 1e-12);
}

TEST(AptClTest, ParseToolpathDispatchesToTheAptReader) {
  absl::StatusOr<Toolpath> toolpath =
      ParseToolpath("GOTO/1,2,3\n", ToolpathFormat::kAptCl, "p.cls");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->waypoints.size(), 1u);
}

struct ErrorCase {
  const char* name;
  std::string text;
  absl::StatusCode code;
  const char* message;
};

void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class AptClErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(AptClErrorTest, FailsWithCodeAndMessage) {
  const ErrorCase& c = GetParam();
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(c.text, "bad.cls", Nx());
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), c.code) << toolpath.status();
  EXPECT_TRUE(Contains(toolpath.status().message(), c.message));
}

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;
const std::string kStart = "UNITS/MM\nGOTO/0,0,0\n";

INSTANTIATE_TEST_SUITE_P(
    Errors, AptClErrorTest,
    ::testing::Values(
        ErrorCase{"TruncatedGoto", kStart + "GOTO/1.0,2.0\n", kInvalid,
                  "bad.cls:3: GOTO needs 3 numbers (x,y,z) or 6 (x,y,z,i,j,k), got 2: "
                  "'GOTO/1.0,2.0'"},
        ErrorCase{"FiveFields", kStart + "GOTO/1,2,3,0,0\n", kInvalid,
                  "bad.cls:3: GOTO needs 3 numbers"},
        ErrorCase{"BadNumber", kStart + "GOTO/1,2,abc\n", kInvalid,
                  "bad.cls:3: GOTO field 3 is not a number: 'abc'"},
        ErrorCase{"TrailingGarbage", kStart + "GOTO/1,2,3x\n", kInvalid,
                  "bad.cls:3: GOTO field 3 is not a number: '3x'"},
        ErrorCase{"EmptyField", kStart + "GOTO/1,,3\n", kInvalid,
                  "bad.cls:3: GOTO field 2 is not a number: ''"},
        ErrorCase{"Nan", kStart + "GOTO/1,nan,3\n", kInvalid,
                  "bad.cls:3: GOTO field 2 must be finite, got 'nan'"},
        ErrorCase{"Inf", kStart + "GOTO/1,2,-inf\n", kInvalid,
                  "bad.cls:3: GOTO field 3 must be finite, got '-inf'"},
        ErrorCase{"OutOfRange", kStart + "GOTO/1e999,2,3\n", kInvalid,
                  "bad.cls:3: GOTO field 1 is out of range: '1e999'"},
        ErrorCase{"ZeroAxis", kStart + "GOTO/1,2,3,0,0,0\n", kInvalid,
                  "bad.cls:3: tool axis (0, 0, 0) has length 0, not 1 within 0.001"},
        ErrorCase{"NonUnitAxis", kStart + "GOTO/1,2,3,0,0,2\n", kInvalid,
                  "bad.cls:3: tool axis (0, 0, 2) has length 2"},
        ErrorCase{"UnknownRecord", kStart + "FOO/1,2\n", kInvalid,
                  "bad.cls:3: unknown record 'FOO': 'FOO/1,2'"},
        ErrorCase{"NoName", kStart + "/1,2\n", kInvalid, "bad.cls:3: record has no name"},
        // CYCLE/DRILL in its keyword form is expanded (AptClCycleTest); a positional form
        // or another cycle is refused, naming the word.
        ErrorCase{"Cycle", kStart + "CYCLE/DRILL,1,2\n", kInvalid,
                  "bad.cls:3: unsupported CYCLE/DRILL word '1'"},
        ErrorCase{"Cutcom", kStart + "CUTCOM/LEFT\n", kInvalid,
                  "bad.cls:3: unsupported record 'CUTCOM'"},
        ErrorCase{"PerRevolution", kStart + "FEDRAT/IPR,0.1\n", kInvalid,
                  "bad.cls:3: feed per revolution is not supported"},
        ErrorCase{"ZeroFeed", kStart + "FEDRAT/0\n", kInvalid, "bad.cls:3: FEDRAT must be > 0"},
        ErrorCase{"FeedWord", kStart + "FEDRAT/10,RAPTO\n", kInvalid,
                  "bad.cls:3: unsupported FEDRAT word 'RAPTO'"},
        ErrorCase{"NoFeed", kStart + "FEDRAT/MMPM\n", kInvalid,
                  "bad.cls:3: FEDRAT has no feed value"},
        ErrorCase{"TwoFeeds", kStart + "FEDRAT/1,2\n", kInvalid,
                  "bad.cls:3: FEDRAT has two numbers"},
        ErrorCase{"NanFeed", kStart + "FEDRAT/nan\n", kInvalid,
                  "bad.cls:3: FEDRAT field 1 must be finite"},
        ErrorCase{"AmbiguousUnits", "FEDRAT/IPM,10\nGOTO/0,0,0\nFEDRAT/MMPM,250\n", kInvalid,
                  "bad.cls:3: FEDRAT 'MMPM' disagrees with the FEDRAT unit on line 1"},
        ErrorCase{"BadUnits", "UNITS/FEET\nGOTO/0,0,0\n", kInvalid,
                  "bad.cls:1: UNITS must be INCHES or MM"},
        ErrorCase{"RapidArgument", kStart + "RAPID/5\n", kInvalid,
                  "bad.cls:3: RAPID takes no arguments"},
        ErrorCase{"CircleFirst", "CIRCLE/0,0,0,0,0,1,5\nGOTO/1,0,0\n", kInvalid,
                  "bad.cls:1: CIRCLE before the first GOTO"},
        ErrorCase{"CircleWithoutEnd", kStart + "CIRCLE/0,0,0,0,0,1,5\nEND-OF-PATH\n", kInvalid,
                  "bad.cls:3: CIRCLE is not followed by a GOTO to its end point"},
        ErrorCase{"CircleTwice", kStart + "CIRCLE/0,0,0,0,0,1,5\nCIRCLE/0,0,0,0,0,1,5\n", kInvalid,
                  "bad.cls:4: CIRCLE follows the CIRCLE on line 3"},
        ErrorCase{"CircleShort", kStart + "CIRCLE/0,0,0,0,0,1\n", kInvalid,
                  "bad.cls:3: CIRCLE needs 7 to 11 numbers"},
        // CIRCLE with TIMES is read (AptClHelixTest); a malformed TIMES is refused.
        ErrorCase{"CircleTimes", kStart + "CIRCLE/0,0,0,0,0,1,5,TIMES,2.5\nGOTO/5,0,0\n", kInvalid,
                  "bad.cls:3: CIRCLE TIMES must be a whole number of turns"},
        ErrorCase{"CircleRadius", kStart + "CIRCLE/0,0,0,0,0,1,-5\n", kInvalid,
                  "bad.cls:3: CIRCLE radius must be > 0"},
        ErrorCase{"CircleMisses", "UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5\nGOTO/0,7,0\n",
                  kInvalid,
                  "bad.cls:4: the CIRCLE on line 3 does not pass through its start and this end"},
        ErrorCase{"CircleAtCentre", kStart + "CIRCLE/0,0,0,0,0,1,1\nGOTO/0,0,0\n", kInvalid,
                  "bad.cls:4: the CIRCLE on line 3 starts or ends at its centre"},
        // Issue 10: numbers within their ranges (core/common/input_ranges.h).
        ErrorCase{"CircleRadiusTiny", kStart + "CIRCLE/0,0,0,0,0,1,1e-9\nGOTO/0,0,0\n", kInvalid,
                  "bad.cls:3: CIRCLE radius must be within [0.001, 200000] mm, got 1e-09"},
        ErrorCase{"CircleCentreHuge", kStart + "CIRCLE/1e154,0,0,0,0,1,1\nGOTO/0,0,0\n", kInvalid,
                  "bad.cls:3: CIRCLE centre x must be within ±100000 mm, got 1e+154"},
        ErrorCase{"GotoHuge", kStart + "GOTO/1,-1e308,0\n", kInvalid,
                  "bad.cls:3: GOTO y must be within ±100000 mm, got -1e+308"},
        ErrorCase{"GotoHugeInches", "UNITS/INCHES\nGOTO/0,0,4000\n", kInvalid,
                  "bad.cls:2: GOTO z must be within ±3937.01 inch, got 4000"},
        ErrorCase{"GotoDenormal", kStart + "GOTO/1,1e-320,0\n", kInvalid,
                  "bad.cls:3: GOTO field 2 "},
        ErrorCase{"FedratTiny", kStart + "FEDRAT/MMPM,1e-300\n", kInvalid,
                  "bad.cls:3: FEDRAT must be within [0.06, 6e+06] mm/min, got 1e-300"},
        ErrorCase{"FedratHugeInches", kStart + "FEDRAT/IPM,1e9\n", kInvalid,
                  "bad.cls:3: FEDRAT must be within"},
        ErrorCase{"MsysOriginHuge", "MSYS/1e200,0,0,1,0,0,0,1,0\n", kInvalid,
                  "bad.cls:1: MSYS origin x must be within"},
        ErrorCase{"MsysShort", "MSYS/0,0,0,1,0,0\n", kInvalid, "bad.cls:1: MSYS needs 9 numbers"},
        ErrorCase{"MsysSkew", "MSYS/0,0,0,1,0,0,0.7071,0.7071,0\n", kInvalid,
                  "bad.cls:1: MSYS x and y axes are not perpendicular"},
        ErrorCase{"Continues", kStart + "GOTO/1,2,$\n", kInvalid,
                  "bad.cls:3: record continues ('$' at the end of a line) but the file ends"},
        ErrorCase{"BinaryGarbage", kStart + "GOTO/1,2,\x01\xff\n", kInvalid,
                  "bad.cls:3: GOTO field 3 is not a number: '\\x01\\xff'"},
        ErrorCase{"NulBytes", kStart + std::string("\0\0GOTO", 6) + "\n", kInvalid,
                  "bad.cls:3: unknown record"},
        ErrorCase{"ListingNoteMalformed", kStart + "Tool Path Listing has many lines.\n", kInvalid,
                  "bad.cls:3: unknown record"},
        ErrorCase{"RecordAfterFini", kStart + "FINI\n$$ done\nGOTO/1,2,3\n", kInvalid,
                  "bad.cls:5: record after the end of the CL data (FINI on line 3): "
                  "'GOTO/1,2,3'"},
        ErrorCase{"NoGoto", "UNITS/MM\nPAINT/PATH\n", kInvalid, "bad.cls: has no GOTO moves"},
        ErrorCase{"Empty", "", kInvalid, "bad.cls: has no GOTO moves"},
        ErrorCase{"OverlongLine", kStart + "$$" + std::string(kMaxAptClLineBytes, 'x') + "\n",
                  kInvalid, "bad.cls:3: line is 4098 bytes long"}),
    [](const ::testing::TestParamInfo<ErrorCase>& param) { return std::string(param.param.name); });

TEST(AptClTest, OversizeTextIsResourceExhaustedQuickly) {
  const auto begin = std::chrono::steady_clock::now();
  std::string text(100u << 20, '\n');  // 100 MiB
  text.replace(0, kStart.size(), kStart);
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "big.cls", Nx());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "big.cls: is 104857600 bytes"));
  EXPECT_LT(seconds, 2.0);
}

TEST(AptClTest, TooManyLinesIsResourceExhausted) {
  const std::string text = kStart + std::string(kMaxAptClLines, '\n');
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "many.cls", Nx());
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "many.cls:4000001: more than the limit"));
}

TEST(AptClTest, OverlongContinuedRecordIsAnError) {
  std::string text = kStart + "GOTO/1,";
  for (int i = 0; i < 10; ++i) text += std::string(2000, '1') + "$\n";
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text + "2,3\n", "long.cls", Nx());
  ASSERT_FALSE(toolpath.ok());
  EXPECT_TRUE(Contains(toolpath.status().message(), "long.cls:3: record is longer than the limit"));
}

// Random corruption of real CL files: a status or a result, never a crash or a hang.
TEST(AptClTest, RandomCorruptionNeverCrashes) {
  std::vector<std::string> files = {
      "UNITS/MM\nRAPID\nGOTO/5,0,10,0,0,1\nFEDRAT/MMPM,250\nGOTO/5,0,0\n"
      "CIRCLE/0,0,0,0,0,-1,5,0.06,0.5,10,0\nGOTO/0,-5,0\nGOTO/0,-10,0,0.1,0,0.99499\n"
      "MSYS/0,0,0,1,0,0,0,1,0\nEND-OF-PATH\n"};
  if (HaveNxFixtures()) {
    files.push_back(ReadText(NxDir() + "APT_Variable_Axis.txt"));
    files.push_back(ReadText(NxDir() + "APT_Zig_Zag_Smoothed.txt"));
  }
  std::mt19937 random(20240613);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::string alphabet = "GOTCIRLE/,.-+0123456789$ \n";
  ToolpathReadOptions apply;
  apply.apt_apply_msys = true;
  int ok = 0, failed = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    std::string text = files[trial % files.size()];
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
    absl::StatusOr<Toolpath> toolpath =
        ParseAptCl(text, "fuzz.cls", trial % 2 ? apply : ToolpathReadOptions{});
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
