// CIRCLE with TIMES (helical turns, issue 12 item 3): n full turns plus the arc to the end
// GOTO, the pitch from the GOTO's height, checked against the helix computed here at each
// point's angle, in both senses and both length units.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "core/toolpath/apt_cl.h"

namespace cellpath::core {
namespace {

// CIRCLE records here are NX's: the sense is said, as a file without NX's marks must.
ToolpathReadOptions Nx(ToolpathReadOptions options = {}) {
  if (!options.apt_circle_sense) options.apt_circle_sense = AptCircleSense::kClockwise;
  return options;
}

constexpr double kPi = std::numbers::pi;

struct HelixCase {
  const char* name;
  bool inches;
  AptCircleSense sense;
  int turns;         // TIMES
  double end_angle;  // of the end GOTO about the centre [rad], the start at angle 0
  double radius;     // [file unit]
  double drop;       // z of the end below the start [file unit]
};

void PrintTo(const HelixCase& c, std::ostream* os) { *os << c.name; }

class AptClHelixTest : public ::testing::TestWithParam<HelixCase> {};

std::string Number(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10f", value);
  return text;
}

TEST_P(AptClHelixTest, PointsLieOnTheHelixAtTheirAngles) {
  const HelixCase& c = GetParam();
  const double unit = c.inches ? 0.0254 : 0.001;
  const Vector3 centre(10, 20, 30);  // [file unit]
  // The CIRCLE's axis (i, j, k) = +z. NX (clockwise) turns about −z, Creo about +z: the
  // angles of the path run negative or positive.
  const double sign = c.sense == AptCircleSense::kClockwise ? -1 : 1;
  const Vector3 start = centre + Vector3(c.radius, 0, 0);
  const Vector3 end = centre + Vector3(c.radius * std::cos(sign * c.end_angle),
                                       c.radius * std::sin(sign * c.end_angle), -c.drop);
  std::string text = c.inches ? "UNITS/INCHES\n" : "UNITS/MM\n";
  text += "GOTO/" + Number(start.x()) + "," + Number(start.y()) + "," + Number(start.z()) + "\n";
  text += "CIRCLE/" + Number(centre.x()) + "," + Number(centre.y()) + "," + Number(centre.z()) +
          ",0,0,1," + Number(c.radius) + ",0.06,0.5,10,0,TIMES," + std::to_string(c.turns) + "\n";
  text += "GOTO/" + Number(end.x()) + "," + Number(end.y()) + "," + Number(end.z()) + "\n";
  ToolpathReadOptions options;
  options.apt_circle_sense = c.sense;
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "helix.cls", Nx(options));
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_GE(w.size(), 3u);
  EXPECT_EQ(w.front().source_line, 2);
  EXPECT_EQ(w.back().source_line, 4);
  // The total angle: the full turns and the arc to the end's angle.
  const double total = 2 * kPi * c.turns + c.end_angle;
  const double pitch = c.drop / (total / (2 * kPi));  // [file unit per turn]
  // Each point: its angle along the path (unwrapped here, steps < π), then the helix there.
  double angle = 0;
  for (std::size_t i = 1; i < w.size(); ++i) {
    SCOPED_TRACE(i);
    const Vector3 a = w[i - 1].p / unit - centre, b = w[i].p / unit - centre;
    const double step =
        sign * std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
    ASSERT_GT(step, 0);
    ASSERT_LT(step, kPi / 2 + 1e-9);
    angle += step;
    const Vector3 expected =
        centre + Vector3(c.radius * std::cos(sign * angle), c.radius * std::sin(sign * angle),
                         -pitch * angle / (2 * kPi));
    EXPECT_LT((w[i].p / unit - expected).norm(), 1e-9 * std::max(1.0, c.radius));
    if (i + 1 < w.size()) {
      EXPECT_EQ(w[i].source_line, 3);
    }
    // Chords within the arc tolerance (10 µm) of the circle they cut.
    const double chord = Vector3(b.x() - a.x(), b.y() - a.y(), 0).norm() * unit;
    const double r = c.radius * unit;
    EXPECT_LE(r - std::sqrt(r * r - chord * chord / 4), options.arc_tolerance * (1 + 1e-6));
  }
  EXPECT_NEAR(angle, total, 1e-9);
  EXPECT_LT((w.back().p / unit - end).norm(), 1e-9);  // the file has 10 decimals
}

INSTANTIATE_TEST_SUITE_P(
    Helices, AptClHelixTest,
    ::testing::Values(
        HelixCase{"NxMmTwoTurnsAndAQuarter", false, AptCircleSense::kClockwise, 2, kPi / 2, 5, 3},
        HelixCase{"CreoMmTwoTurnsAndAQuarter", false, AptCircleSense::kCounterclockwise, 2, kPi / 2,
                  5, 3},
        HelixCase{"NxInchOneTurnAndThreeQuarters", true, AptCircleSense::kClockwise, 1, 1.5 * kPi,
                  0.25, 0.1},
        HelixCase{"CreoInchThreeTurnsAndAHalf", true, AptCircleSense::kCounterclockwise, 3, kPi,
                  0.4, 0.3},
        // The end at the start's angle: exactly TIMES turns (no extra turn).
        HelixCase{"NxMmFourWholeTurns", false, AptCircleSense::kClockwise, 4, 0, 8, 4},
        HelixCase{"CreoInchOneWholeTurn", true, AptCircleSense::kCounterclockwise, 1, 0, 0.5, 0.05},
        // Rising (a negative drop) and TIMES,0 (the arc alone).
        HelixCase{"NxMmRisingNoFullTurn", false, AptCircleSense::kClockwise, 0, 0.75 * kPi, 6, -2}),
    [](const ::testing::TestParamInfo<HelixCase>& param) { return std::string(param.param.name); });

// An end written to the file's 4 decimals a hair before or after the start's angle is at it:
// TIMES,2 gives two turns, not one and a hair or three less a hair.
TEST(AptClHelixRoundingTest, EndRoundedNearTheStartAngleIsWholeTurns) {
  for (const char* end_y : {"0.0001", "-0.0001"}) {
    SCOPED_TRACE(end_y);
    const std::string text = std::string("UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5,TIMES,2\n") +
                             "GOTO/5," + end_y + ",-4\n";
    absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "round.cls", Nx());
    ASSERT_TRUE(toolpath.ok()) << toolpath.status();
    double angle = 0;
    const std::vector<Waypoint>& w = toolpath->waypoints;
    for (std::size_t i = 1; i < w.size(); ++i) {
      const Vector3 a = w[i - 1].p, b = w[i].p;
      angle += -std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
    }
    EXPECT_NEAR(angle, 4 * kPi, 1e-4);
  }
  // Without TIMES the same end is a full circle, not a sliver.
  absl::StatusOr<Toolpath> full = ParseAptCl(
      "UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5\nGOTO/5,-0.0001,0\n", "full.cls", Nx());
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_GE(full->waypoints.size(), 50u);
  // A real short arc (0.5 degrees, 44 um of arc at r 5 mm, clockwise) stays one, with TIMES
  // and without.
  const std::string short_end = "GOTO/4.99981,-0.04363,0\n";
  absl::StatusOr<Toolpath> arc =
      ParseAptCl("UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5\n" + short_end, "short.cls", Nx());
  ASSERT_TRUE(arc.ok()) << arc.status();
  EXPECT_EQ(arc->waypoints.size(), 2u);
  absl::StatusOr<Toolpath> turn = ParseAptCl(
      "UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5,TIMES,1\n" + short_end, "short.cls", Nx());
  ASSERT_TRUE(turn.ok()) << turn.status();
  double angle = 0;
  for (std::size_t i = 1; i < turn->waypoints.size(); ++i) {
    const Vector3 a = turn->waypoints[i - 1].p, b = turn->waypoints[i].p;
    angle += -std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
  }
  EXPECT_NEAR(angle, 2 * kPi + 0.5 * kPi / 180, 1e-5);
}

TEST(AptClHelixErrorsTest, MalformedTimesIsRefusedNamingLineAndWord) {
  const std::string start = "UNITS/MM\nGOTO/5,0,0\n";
  struct Case {
    std::string record;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{
           {"CIRCLE/0,0,0,0,0,1,5,TIMES\n", "part.cls:3: CIRCLE's TIMES must follow its 7 to 11"},
           {"CIRCLE/0,0,0,0,0,1,TIMES,2\n", "part.cls:3: CIRCLE's TIMES must follow its 7 to 11"},
           {"CIRCLE/0,0,0,0,0,1,5,TIMES,2,3\n", "part.cls:3: CIRCLE's TIMES must follow"},
           {"CIRCLE/0,0,0,0,0,1,5,TIMES,-1\n", "part.cls:3: CIRCLE TIMES must be a whole number"},
           {"CIRCLE/0,0,0,0,0,1,5,TIMES,1e9\n", "part.cls:3: CIRCLE TIMES must be a whole number"},
           {"CIRCLE/0,0,0,0,0,1,5,TIMES,x\n", "part.cls:3: CIRCLE TIMES field 9 is not a number"},
       }) {
    absl::StatusOr<Toolpath> toolpath =
        ParseAptCl(start + c.record + "GOTO/5,0,-1\n", "part.cls", Nx());
    ASSERT_FALSE(toolpath.ok()) << c.record;
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), c.message))
        << toolpath.status().message();
  }
}

}  // namespace
}  // namespace cellpath::core
