// The APT records around the GOTOs (issue 12, item 3): tool changes, stops and dwells, the
// end of a section, MSYS changes, NX's listing header, and the notes of skipped records.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/toolpath/apt_cl.h"

namespace cellpath::core {
namespace {

// CIRCLE records here are NX's: the sense is said, as a file without NX's marks must.
ToolpathReadOptions Nx(ToolpathReadOptions options = {}) {
  if (!options.apt_circle_sense) options.apt_circle_sense = AptCircleSense::kClockwise;
  return options;
}

absl::StatusOr<Toolpath> Parse(const std::string& text, const ToolpathReadOptions& options = {}) {
  return ParseAptCl(text, "part.cls", Nx(options));
}

std::vector<const ToolpathNote*> NotesWith(const Toolpath& toolpath, absl::string_view part) {
  std::vector<const ToolpathNote*> found;
  for (const ToolpathNote& note : toolpath.notes) {
    if (absl::StrContains(note.message, part)) found.push_back(&note);
  }
  return found;
}

::testing::AssertionResult Refused(const absl::StatusOr<Toolpath>& toolpath,
                                   absl::string_view part) {
  if (toolpath.ok()) return ::testing::AssertionFailure() << "read without an error";
  if (toolpath.status().code() != absl::StatusCode::kInvalidArgument) {
    return ::testing::AssertionFailure() << toolpath.status();
  }
  if (!absl::StrContains(toolpath.status().message(), part)) {
    return ::testing::AssertionFailure()
           << "'" << toolpath.status().message() << "' does not contain '" << part << "'";
  }
  return ::testing::AssertionSuccess();
}

TEST(AptClToolChangeTest, ThreeLoadtlToolsGiveThreeStopsAndThreeNotes) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "UNITS/MM\n"
      "LOADTL/1\n"  // 2: before the first move: at the start
      "TLDATA/MILL,10.0,0,50,0,0\n"
      "GOTO/0,0,50\n"  // 4: waypoint 0
      "GOTO/0,0,5\n"
      "GOTO/10,0,5\n"  // 6: waypoint 2
      "LOADTL/2\n"     // 7
      "CUTTER/6\n"
      "GOTO/10,0,50\n"         // 9: waypoint 3
      "GOTO/20,0,50\n"         // 10: waypoint 4
      "LOADTL/2\n"             // 11: the tool in the spindle: no change
      "GOTO/30,0,50\n"         // 12: waypoint 5
      "LOADTL/3,LENGTH,120\n"  // 13
      "GOTO/40,0,50\n");       // 14: waypoint 6
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), 7u);
  std::vector<std::size_t> changes;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i].stop == StopKind::kToolChange) changes.push_back(i);
    EXPECT_EQ(w[i].dwell, 0.0);
  }
  // Where the tool is when the next move begins: the start, then the last point cut.
  EXPECT_EQ(changes, (std::vector<std::size_t>{0, 2, 5}));
  const std::vector<const ToolpathNote*> notes = NotesWith(*toolpath, "Tool change");
  ASSERT_EQ(notes.size(), 3u);
  EXPECT_EQ(notes[0]->message,
            "Tool change at line 2 (LOADTL, TLDATA): tool 1, diameter 10 mm; the tool comes to "
            "rest for it");
  EXPECT_EQ(notes[0]->waypoint, 0);
  EXPECT_EQ(notes[1]->message,
            "Tool change at line 7 (LOADTL, CUTTER): tool 2, diameter 6 mm; the tool comes to "
            "rest for it");
  EXPECT_EQ(notes[1]->waypoint, 2);
  EXPECT_EQ(notes[1]->source_line, 7);
  EXPECT_TRUE(absl::StrContains(notes[2]->message, "line 13 (LOADTL): tool 3;"));
  EXPECT_EQ(notes[2]->waypoint, 5);
}

TEST(AptClToolChangeTest, NxToolPathNamesAndPreselectionsAreNotChanges) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "TOOL PATH/OP1,TOOL,EM10\n"
      "TLDATA/MILL,10.0,0,50,0,0\n"
      "LOAD/TOOL,1,ADJUST,1\n"
      "SELECT/TOOL,2\n"  // NX's preselection of the next tool: the load wins
      "GOTO/0,0,5\n"
      "END-OF-PATH\n"
      "TOOL PATH/OP2,TOOL,EM10\n"  // the same tool: no change
      "TLDATA/MILL,10.0,0,50,0,0\n"
      "GOTO/1,0,5\n"
      "END-OF-PATH\n"
      "TOOL PATH/OP3,TOOL,BALL6\n"  // another name, no number: a change
      "TLDATA/MILL,6.0,3.0,50,0,0\n"
      "GOTO/2,0,5\n"
      "END-OF-PATH\n"
      "TOOL PATH/OP4,TOOL,BALL6\n"  // the same name with a number: the same tool, now tool 7
      "SELECT/TOOL,7\n"
      "GOTO/3,0,5\n"
      "SELECT/TOOL,8\n"  // 18: a number alone by SELECT/TOOL: the tool, another one
      "GOTO/4,0,5\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<const ToolpathNote*> notes = NotesWith(*toolpath, "Tool change");
  ASSERT_EQ(notes.size(), 3u);
  EXPECT_TRUE(absl::StrContains(notes[0]->message,
                                "line 1 (TOOL PATH, TLDATA, LOAD/TOOL, SELECT/TOOL): tool 1 "
                                "'EM10', diameter 10 mm"))
      << notes[0]->message;
  EXPECT_TRUE(absl::StrContains(notes[1]->message,
                                "line 11 (TOOL PATH, TLDATA): tool 'BALL6', "
                                "diameter 6 mm"))
      << notes[1]->message;
  EXPECT_TRUE(absl::StrContains(notes[2]->message, "line 18 (SELECT/TOOL): tool 8;"))
      << notes[2]->message;
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), 5u);
  EXPECT_EQ(w[0].stop, StopKind::kToolChange);
  EXPECT_EQ(w[1].stop, StopKind::kToolChange);  // before OP3's move
  EXPECT_EQ(w[2].stop, StopKind::kNone);        // OP4: the same tool
  EXPECT_EQ(w[3].stop, StopKind::kToolChange);  // before tool 8's move
  EXPECT_EQ(w[4].stop, StopKind::kNone);
}

TEST(AptClToolChangeTest, ToolRecordsAreRefusedWhenTheyDoNotNameATool) {
  const std::string start = "GOTO/0,0,0\n";
  EXPECT_TRUE(
      Refused(Parse(start + "LOADTL/ABC\n"), "part.cls:2: LOADTL needs a whole tool number"));
  EXPECT_TRUE(
      Refused(Parse(start + "LOADTL/1.5\n"), "part.cls:2: LOADTL needs a whole tool number"));
  EXPECT_TRUE(Refused(Parse(start + "LOAD/TOOL\n"), "part.cls:2: LOAD needs a whole tool number"));
  EXPECT_TRUE(Refused(Parse(start + "LOAD/SPINDL,1\n"),
                      "part.cls:2: unsupported record 'LOAD' (only LOAD/TOOL,n is read)"));
  EXPECT_TRUE(Refused(Parse(start + "SELECT/HEAD,1\n"),
                      "part.cls:2: unsupported record 'SELECT' (only SELECT/TOOL,n is read)"));
}

TEST(AptClStopTest, StopOpstopDelayAndEndStopTheToolWhereItIs) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "UNITS/MM\n"
      "DELAY/1.5\n"   // 2: before the first move: at the start
      "GOTO/0,0,0\n"  // 3: waypoint 0
      "GOTO/1,0,0\n"  // 4: waypoint 1
      "STOP\n"        // 5
      "GOTO/2,0,0\n"  // 6: waypoint 2
      "OPSTOP\n"      // 7
      "DELAY/0.5\n"   // 8: a dwell there too (the stop kind stays program stop)
      "GOTO/3,0,0\n"  // 9: waypoint 3
      "SPINDL/RPM,600,CLW\n"
      "DELAY/REV,5\n"  // 11: 5 revolutions at 600 rev/min: 0.5 s
      "DELAY/2,SEC\n"  // 12
      "GOTO/4,0,0\n"   // 13: waypoint 4
      "END\n"          // 14: end of a section: a stop; the next section is read
      "GOTO/5,0,0\n"   // 15: waypoint 5
      "FINI\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), 6u);
  EXPECT_EQ(w[0].stop, StopKind::kDwell);
  EXPECT_DOUBLE_EQ(w[0].dwell, 1.5);
  EXPECT_EQ(w[1].stop, StopKind::kProgramStop);
  EXPECT_EQ(w[1].dwell, 0.0);
  EXPECT_EQ(w[2].stop, StopKind::kProgramStop);
  EXPECT_DOUBLE_EQ(w[2].dwell, 0.5);
  EXPECT_EQ(w[3].stop, StopKind::kDwell);
  EXPECT_DOUBLE_EQ(w[3].dwell, 2.5);
  EXPECT_EQ(w[4].stop, StopKind::kProgramStop);
  EXPECT_EQ(w[5].stop, StopKind::kNone);
  // One note per word, at the waypoint of its first stop, with its count and lines.
  ASSERT_EQ(NotesWith(*toolpath, "DELAY at lines 2, 8, 11 and 1 more (4 records)").size(), 1u);
  EXPECT_EQ(NotesWith(*toolpath, "DELAY at lines")[0]->waypoint, 0);
  EXPECT_TRUE(absl::StrContains(NotesWith(*toolpath, "DELAY at lines")[0]->message,
                                "4.5 s at rest in all"));
  ASSERT_EQ(NotesWith(*toolpath, "STOP at line 5 (1 record): program stop").size(), 1u);
  EXPECT_EQ(NotesWith(*toolpath, "STOP at line 5")[0]->waypoint, 1);
  ASSERT_EQ(NotesWith(*toolpath, "OPSTOP at line 7 (1 record)").size(), 1u);
  ASSERT_EQ(NotesWith(*toolpath, "END at line 14 (1 record): end of a program section").size(), 1u);
  EXPECT_EQ(NotesWith(*toolpath, "END at line 14")[0]->waypoint, 4);
}

TEST(AptClStopTest, BadDelaysAreRefusedNamingLineAndField) {
  const std::string start = "GOTO/0,0,0\n";
  EXPECT_TRUE(Refused(Parse(start + "DELAY/-1\n"), "part.cls:2: DELAY must be within [0, 3600] s"));
  EXPECT_TRUE(Refused(Parse(start + "DELAY/7200\n"), "part.cls:2: DELAY must be within"));
  EXPECT_TRUE(Refused(Parse(start + "DELAY\n"), "part.cls:2: DELAY needs a time in seconds"));
  EXPECT_TRUE(Refused(Parse(start + "DELAY/1,2\n"), "part.cls:2: DELAY has two numbers"));
  EXPECT_TRUE(Refused(Parse(start + "DELAY/nan\n"), "part.cls:2: DELAY field 1 must be finite"));
  EXPECT_TRUE(Refused(Parse(start + "DELAY/REV,10\n"),
                      "part.cls:2: DELAY in spindle revolutions needs the spindle speed"));
  EXPECT_TRUE(Refused(Parse(start + "SPINDL/OFF\nDELAY/REV,10\n"),
                      "part.cls:3: DELAY in spindle revolutions needs the spindle speed"));
  EXPECT_TRUE(Refused(Parse(start + "STOP/2\n"), "part.cls:2: STOP takes no arguments"));
}

TEST(AptClMsysTest, ADifferentMsysIsRefusedUnlessApplied) {
  const std::string op1 =
      "UNITS/MM\nMSYS/0,0,0,1,0,0,0,1,0\nGOTO/10,0,0\nEND-OF-PATH\n"
      "MSYS/0,0,0,1,0,0,0,1,0\nGOTO/11,0,0\nEND-OF-PATH\n";  // the same MCS again: fine
  const std::string op2 = "MSYS/100,0,0,0,1,0,-1,0,0\nGOTO/10,0,0\n";
  absl::StatusOr<Toolpath> same = Parse(op1);
  ASSERT_TRUE(same.ok()) << same.status();
  EXPECT_EQ(NotesWith(*same,
                      "MSYS at lines 2, 5 (2 records): the machine coordinate system; "
                      "the poses stay in it")
                .size(),
            1u);
  EXPECT_TRUE(Refused(Parse(op1 + op2),
                      "part.cls:8: MSYS changes the machine coordinate system of the MSYS on "
                      "line 5: the poses after it would be in another frame"));
  // After poses in the part's frame (no MSYS before them), a non-identity MSYS too.
  EXPECT_TRUE(Refused(Parse("GOTO/1,0,0\n" + op2),
                      "part.cls:2: MSYS changes the machine coordinate system of the poses "
                      "before it (the part's frame)"));
  // Applied, both operations land in the part's frame.
  ToolpathReadOptions options;
  options.apt_apply_msys = true;
  absl::StatusOr<Toolpath> applied = Parse(op1 + op2, options);
  ASSERT_TRUE(applied.ok()) << applied.status();
  ASSERT_EQ(applied->waypoints.size(), 3u);
  EXPECT_LT((applied->waypoints[0].p - Vector3(0.010, 0, 0)).norm(), 1e-15);
  EXPECT_LT((applied->waypoints[2].p - Vector3(0.100, 0.010, 0)).norm(), 1e-15);
  EXPECT_EQ(NotesWith(*applied, "the poses after it are mapped from it to the part's frame").size(),
            1u);
  // Between a CIRCLE and its end, a new MSYS would put the centre and the end in two frames.
  EXPECT_TRUE(Refused(Parse("UNITS/MM\nGOTO/5,0,0\nCIRCLE/0,0,0,0,0,1,5\n" + op2, options),
                      "part.cls:4: MSYS between the CIRCLE on line 3 and its end point GOTO"));
}

TEST(AptClHeaderTest, NxListingHeaderIsSkippedWithOneNote) {
  const std::string body = "GOTO/1,2,3\n";
  for (const std::string& header : std::vector<std::string>{
           "Information listing created by : jdoe\n"
           "Date                           : 17.12.2026 02:41:44\n"
           "Current work part              : C:\\parts\\bracket.prt\n"
           "Node name                      : ws-01\n\n",
           "\xEF\xBB\xBF===========================\r\nINFORMATION LISTING CREATED BY : jdoe\r\n"
           "Date : today\r\nCurrent work part : /p/a.prt\r\nNode name : n\r\n"
           "===========================\r\n\r\n\r\n"}) {
    absl::StatusOr<Toolpath> toolpath = Parse(header + body);
    ASSERT_TRUE(toolpath.ok()) << toolpath.status();
    ASSERT_EQ(toolpath->waypoints.size(), 1u);
    EXPECT_EQ(toolpath->waypoints[0].source_line,
              static_cast<int>(std::count(header.begin(), header.end(), '\n')) + 1);
    const std::vector<const ToolpathNote*> notes = NotesWith(*toolpath, "NX's listing header");
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_TRUE(absl::StrContains(notes[0]->message, "at lines 1-"));
    EXPECT_TRUE(absl::StrContains(notes[0]->message, "'jdoe'"));
    EXPECT_EQ(notes[0]->source_line, 1);
    EXPECT_FALSE(notes[0]->warning);
  }
  // Header lines anywhere else, or a frame with no header after it, are records: refused.
  EXPECT_TRUE(Refused(Parse(body + "Information listing created by : jdoe\n"),
                      "part.cls:2: unknown record"));
  EXPECT_TRUE(Refused(Parse("=========\n" + body), "part.cls:1: unknown record '========='"));
  EXPECT_TRUE(Refused(Parse("Information listing created by : jdoe\nDate : x\nGOTO/1,2\n"),
                      "part.cls:3: GOTO needs 3 numbers"));
}

TEST(AptClSkippedTest, ManySkippedRecordsGiveOneNoteEach) {
  std::string text = "UNITS/MM\n";
  for (int i = 0; i < 5000; ++i) {
    absl::StrAppend(&text, "PAINT/COLOR,", i % 200, "\nGOTO/", i % 100, ",0,0\nCOOLNT/ON\n");
  }
  text += "CUTCOM/OFF\nINSERT/(A COMMENT)\nAUXFUN/99\n";
  absl::StatusOr<Toolpath> toolpath = Parse(text);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->notes.size(), 5u);
  EXPECT_EQ(toolpath->notes[0].message,
            "PAINT at lines 2, 5, 8 and 4997 more (5000 records): display settings of the CAM "
            "system; skipped, it does not move the tool");
  EXPECT_EQ(toolpath->notes[0].waypoint, 0);
  EXPECT_EQ(toolpath->notes[1].waypoint, 1);  // COOLNT's first: after the first GOTO
  EXPECT_TRUE(absl::StartsWith(toolpath->notes[1].message, "COOLNT at lines 4, 7, 10 and 4997"));
  EXPECT_TRUE(absl::StartsWith(toolpath->notes[2].message, "CUTCOM/OFF at line 15002 (1 record)"));
  EXPECT_TRUE(absl::StartsWith(toolpath->notes[3].message, "INSERT at line 15003"));
  // A vendor's M function: a warning.
  EXPECT_TRUE(absl::StartsWith(toolpath->notes[4].message, "AUXFUN at line 15004"));
  EXPECT_TRUE(toolpath->notes[4].warning);
  EXPECT_EQ(toolpath->notes[4].waypoint, 4999);  // after the last move: the last waypoint
}

TEST(AptClSkippedTest, RecordsThatWouldChangeTheMotionAreRefusedNamingLineAndWord) {
  const std::string start = "GOTO/0,0,0\n";
  struct Case {
    const char* record;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{
           {"CUTCOM/LEFT,1\n", "part.cls:2: unsupported record 'CUTCOM' (cutter compensation"},
           {"INSERT/G0 Z100\n", "part.cls:2: unsupported record 'INSERT' (the NC text"},
           {"INSERT/(A)(B)\n", "part.cls:2: unsupported record 'INSERT'"},
           {"PREFUN/91\n", "part.cls:2: unsupported record 'PREFUN'"},
           {"ROTABL/90,CLW\n", "part.cls:2: unsupported record 'ROTABL'"},
           {"INDEX/1\n", "part.cls:2: unsupported record 'INDEX' (repeated sections"},
           {"COPY/1,TRANSL,10,0,0,3\n", "part.cls:2: unsupported record 'COPY'"},
           {"CALSUB/7\n", "part.cls:2: unsupported record 'CALSUB' (subroutines"},
           {"ORIGIN/10,0,0\n", "part.cls:2: unsupported record 'ORIGIN'"},
           {"CYCLE/DEEP,DEPTH,10,STEP,2,MMPM,100,CLEAR,3\n",
            "part.cls:2: unsupported record 'CYCLE' (the 'DEEP' cycle is not expanded"},
           {"CYCLE/TAP,DEPTH,10\n", "part.cls:2: unsupported record 'CYCLE' (the 'TAP' cycle"},
       }) {
    EXPECT_TRUE(Refused(Parse(start + c.record), c.message)) << c.record;
  }
}

}  // namespace
}  // namespace cellpath::core

namespace cellpath::core {
namespace {

// PTC Creo: "GOTO / x, y, z" then further points as records of numbers alone.
TEST(AptClCreoTest, PointsAfterAGotoAreMoreGotos) {
  absl::StatusOr<Toolpath> toolpath = Parse(
      "UNITS/MM\n"
      "GOTO / 1.0, 2.0, 3.0\n"
      "4.0, 5.0, 6.0\n"
      "7.0, 8.0, 9.0, 0.0, 0.0, 1.0\n"
      "FEDRAT / 12.0, MMPM\n"
      "GOTO / 10.0, 0.0, 0.0\n"
      "-1.5, +2.5, .5\n");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  ASSERT_EQ(w.size(), 5u);
  EXPECT_LT((w[1].p - Vector3(4, 5, 6) * 1e-3).norm(), 1e-15);
  EXPECT_EQ(w[1].source_line, 3);
  EXPECT_LT((w[2].p - Vector3(7, 8, 9) * 1e-3).norm(), 1e-15);
  EXPECT_LT((w[4].p - Vector3(-1.5, 2.5, 0.5) * 1e-3).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(w[4].feed.value_or(0), 0.012 / 60);
  // Numbers alone after anything but a GOTO are refused: nothing says what they are.
  EXPECT_TRUE(Refused(Parse("GOTO/0,0,0\nFEDRAT/MMPM,100\n1,2,3\n"),
                      "part.cls:3: a record of numbers alone (a GOTO's next point) follows no "
                      "GOTO: '1,2,3'"));
  EXPECT_TRUE(Refused(Parse("1,2,3\n"), "part.cls:1: a record of numbers alone"));
  EXPECT_TRUE(Refused(Parse("GOTO/0,0,0\n1,2\n"), "part.cls:2: GOTO needs 3 numbers"));
}

}  // namespace
}  // namespace cellpath::core
