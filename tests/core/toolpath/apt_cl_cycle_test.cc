// CYCLE/DRILL (PTC Creo's couplet form) expanded as G81 with G99, checked move by move
// against a hand expansion; other cycles and forms refused naming line and word.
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

struct Move {
  Vector3 p;  // [mm]
  bool rapid;
  StopKind stop;
  int line;
};

void ExpectMoves(const Toolpath& toolpath, const std::vector<Move>& moves, double cycle_feed) {
  ASSERT_EQ(toolpath.waypoints.size(), moves.size());
  for (std::size_t i = 0; i < moves.size(); ++i) {
    SCOPED_TRACE(i);
    const Waypoint& w = toolpath.waypoints[i];
    EXPECT_LT((w.p - moves[i].p * 1e-3).norm(), 1e-12) << w.p.transpose() * 1e3;
    EXPECT_EQ(w.rapid, moves[i].rapid);
    EXPECT_EQ(w.stop, moves[i].stop);
    EXPECT_EQ(w.source_line, moves[i].line);
    if (i > 0 && !moves[i].rapid && moves[i].stop != StopKind::kNone) {
      EXPECT_DOUBLE_EQ(w.feed.value_or(0), cycle_feed);
    }
  }
}

constexpr StopKind kExact = StopKind::kExactStop;
constexpr StopKind kNone = StopKind::kNone;

TEST(AptClCycleTest, DrillCycleExpandsEachHoleAsG81) {
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(
      "UNITS/MM\n"
      "FEDRAT/MMPM,600\n"
      "RAPID\n"
      "GOTO/0,0,50\n"                            // 4
      "CYCLE/DRILL,DEPTH,10,MMPM,120,CLEAR,3\n"  // 5
      "GOTO/10,20,0\n"                           // 6: the first hole
      "GOTO/30,20,-5\n"                          // 7: a lower hole top
      "CYCLE/OFF\n"
      "GOTO/30,20,20\n",  // 9: feed move at FEDRAT again
      "drill.cls");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ExpectMoves(*toolpath,
              {
                  {{0, 0, 50}, true, kNone, 4},
                  // Over at the current level (above the clearance), down to it, feed to the
                  // depth, back up to the clearance.
                  {{10, 20, 50}, true, kNone, 6},
                  {{10, 20, 3}, true, kExact, 6},
                  {{10, 20, -10}, false, kExact, 6},
                  {{10, 20, 3}, true, kExact, 6},
                  // The next hole is lower: over at the clearance level 3 (8 above its top),
                  // down to its clearance −2.
                  {{30, 20, 3}, true, kNone, 7},
                  {{30, 20, -2}, true, kExact, 7},
                  {{30, 20, -15}, false, kExact, 7},
                  {{30, 20, -2}, true, kExact, 7},
                  {{30, 20, 20}, false, kNone, 9},
              },
              0.120 / 60);
  EXPECT_DOUBLE_EQ(toolpath->waypoints.back().feed.value_or(0), 0.600 / 60);
  bool noted = false;
  for (const ToolpathNote& note : toolpath->notes) {
    noted |= absl::StartsWith(note.message, "CYCLE/DRILL at line 5 (1 record): a drilling cycle");
  }
  EXPECT_TRUE(noted);
}

TEST(AptClCycleTest, RaptoAndAStartBelowTheClearanceAndInches) {
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(
      "UNITS/INCHES\n"
      "GOTO/0,0,0.05\n"  // below the clearance 0.1
      "CYCLE/DRILL,DEPTH,0.5,IPM,5,CLEAR,0.1,RAPTO,0.06\n"
      "GOTO/1,0,0\n"
      "CYCLE/OFF\n",
      "drill.cls");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const double in = 25.4;
  ExpectMoves(*toolpath,
              {
                  {Vector3(0, 0, 0.05) * in, false, kNone, 2},
                  {Vector3(0, 0, 0.1) * in, true, kNone, 4},    // up to the clearance first
                  {Vector3(1, 0, 0.1) * in, true, kExact, 4},   // over (the clearance point)
                  {Vector3(1, 0, 0.04) * in, true, kExact, 4},  // RAPTO: 0.06 nearer the hole
                  {Vector3(1, 0, -0.5) * in, false, kExact, 4},
                  {Vector3(1, 0, 0.1) * in, true, kExact, 4},
              },
              5 * 0.0254 / 60);
}

TEST(AptClCycleTest, TiltedHoleFollowsItsToolAxis) {
  const double s = std::sqrt(0.5);
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(
      "UNITS/MM\nCYCLE/DRILL,DEPTH,4,MMPM,100,CLEAR,2\nGOTO/0,0,0,0.7071068,0,0.7071068\n"
      "CYCLE/OFF\n",
      "drill.cls");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const Vector3 axis(s, 0, s);
  ExpectMoves(
      *toolpath,
      {{axis * 2, true, kExact, 3}, {axis * -4, false, kExact, 3}, {axis * 2, true, kExact, 3}},
      0.1 / 60);
}

TEST(AptClCycleTest, UnreadCycleFormsAreRefused) {
  const std::string start = "UNITS/MM\nGOTO/0,0,10\n";
  struct Case {
    std::string text;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{
           {"CYCLE/DRILL,5,MMPM,100,3\n", "drill.cls:3: unsupported CYCLE/DRILL word '5'"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100,CLEAR,3,RETURN,0\n",
            "drill.cls:3: unsupported CYCLE/DRILL word 'RETURN'"},
           {"CYCLE/DRILL,DEPTH,5,MMPR,0.1,CLEAR,3\n",
            "drill.cls:3: unsupported CYCLE/DRILL word 'MMPR'"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100\n",
            "drill.cls:3: CYCLE/DRILL needs DEPTH, a feed (MMPM or IPM) and CLEAR"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100,CLEAR\n",
            "drill.cls:3: CYCLE/DRILL word 'CLEAR' has no value after it"},
           {"CYCLE/DRILL,DEPTH,-5,MMPM,100,CLEAR,3\n", "drill.cls:3: CYCLE/DRILL DEPTH must be"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,0,CLEAR,3\n", "drill.cls:3: CYCLE/DRILL feed must be"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100,CLEAR,3,RAPTO,4\n",
            "drill.cls:3: CYCLE/DRILL RAPTO must not exceed CLEAR"},
           {"CYCLE\n", "drill.cls:3: CYCLE needs a cycle type"},
           {"CYCLE/OFF,1\n", "drill.cls:3: CYCLE/OFF takes nothing more"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100,CLEAR,3\nCIRCLE/0,0,0,0,0,1,5\n",
            "drill.cls:4: CIRCLE inside the drilling cycle from line 3"},
           {"CYCLE/DRILL,DEPTH,5,MMPM,100,CLEAR,3\nFROM/0,0,0\n",
            "drill.cls:4: FROM inside the drilling cycle from line 3"},
       }) {
    absl::StatusOr<Toolpath> toolpath = ParseAptCl(start + c.text, "drill.cls", Nx());
    ASSERT_FALSE(toolpath.ok()) << c.text;
    EXPECT_TRUE(absl::StrContains(toolpath.status().message(), c.message))
        << toolpath.status().message();
  }
}

}  // namespace
}  // namespace cellpath::core
