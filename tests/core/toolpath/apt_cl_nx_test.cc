// APT CL data as NX writes it (issue 12, item 3): the listing header, the records around the
// GOTOs of a 15-operation file with three tools, each read, skipped with one note per word,
// or refused naming line and word.
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/toolpath/apt_cl.h"

namespace cellpath::core {
namespace {

std::string DataPath(const std::string& name) {
  return std::string(CELLPATH_SOURCE_DIR) + "/tests/core/toolpath/data/" + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

// A record of the file as read here, independently of the reader: continuation lines joined,
// `$$` comments cut, the word before '/' upper-cased, the numbers after it.
struct PlainRecord {
  int line = 0;
  std::string major;
  std::vector<std::string> fields;
  std::vector<double> numbers;
};

std::vector<PlainRecord> PlainRecords(const std::string& text) {
  std::vector<PlainRecord> records;
  std::vector<std::string> lines = absl::StrSplit(text, '\n');
  std::string joined;
  int first = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string line = lines[i];
    if (std::size_t c = line.find("$$"); c != std::string::npos) line.resize(c);
    absl::string_view trimmed = absl::StripAsciiWhitespace(line);
    if (trimmed.empty()) continue;
    if (joined.empty()) first = static_cast<int>(i) + 1;
    if (absl::ConsumeSuffix(&trimmed, "$")) {
      joined += std::string(trimmed);
      continue;
    }
    joined += std::string(trimmed);
    PlainRecord record;
    record.line = first;
    const std::size_t slash = joined.find('/');
    record.major = absl::AsciiStrToUpper(absl::StripAsciiWhitespace(joined.substr(0, slash)));
    if (slash != std::string::npos) {
      for (absl::string_view field : absl::StrSplit(joined.substr(slash + 1), ',')) {
        record.fields.emplace_back(absl::StripAsciiWhitespace(field));
        double value = 0;
        if (absl::SimpleAtod(field, &value)) record.numbers.push_back(value);
      }
    }
    records.push_back(record);
    joined.clear();
  }
  return records;
}

Vector3 ToolAxis(const Waypoint& waypoint) { return waypoint.R * Vector3::UnitZ(); }

const ToolpathNote* FindNote(const Toolpath& toolpath, absl::string_view part) {
  for (const ToolpathNote& note : toolpath.notes) {
    if (absl::StrContains(note.message, part)) return &note;
  }
  return nullptr;
}

TEST(AptClNxTest, FifteenOperationsWithThreeToolsReadRecordByRecord) {
  const std::string text = ReadText(DataPath("nx_15_operations.cls"));
  ASSERT_FALSE(text.empty());
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "nx_15_operations.cls");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  const std::vector<Waypoint>& w = toolpath->waypoints;
  const std::vector<PlainRecord> records = PlainRecords(text);

  // The waypoints of each line, in order.
  std::map<int, std::vector<std::size_t>> by_line;
  for (std::size_t i = 0; i < w.size(); ++i) by_line[w[i].source_line].push_back(i);

  int operations = 0, tool_paths = 0;
  bool in_cycle = false;
  double depth = 0, clear = 0, cycle_feed = 0;
  std::map<std::string, int> words;  // records by word (the header lines are not records)
  std::vector<int> operation_starts;
  for (const PlainRecord& record : records) {
    ++words[record.major];
    if (record.major == "TOOL PATH") {
      ++tool_paths;
      operation_starts.push_back(record.line);
    }
    if (record.major == "END-OF-PATH") ++operations;
    if (record.major == "CYCLE") {
      in_cycle = record.fields[0] != "OFF";
      if (in_cycle) {
        depth = record.numbers[0] * 1e-3;
        cycle_feed = record.numbers[1] * 1e-3 / 60;
        clear = record.numbers[2] * 1e-3;
      }
    }
    if (record.major != "GOTO") continue;
    SCOPED_TRACE(record.line);
    const Vector3 p = Vector3(record.numbers[0], record.numbers[1], record.numbers[2]) * 1e-3;
    ASSERT_EQ(by_line.count(record.line), 1u);
    const std::vector<std::size_t>& made = by_line[record.line];
    if (!in_cycle) {
      // One waypoint at the GOTO's point, its axis when it gives one.
      ASSERT_EQ(made.size(), 1u);
      EXPECT_LT((w[made[0]].p - p).norm(), 1e-12);
      if (record.numbers.size() == 6) {
        const Vector3 axis(record.numbers[3], record.numbers[4], record.numbers[5]);
        EXPECT_LT((ToolAxis(w[made[0]]) - axis.normalized()).norm(), 1e-9);
      }
      continue;
    }
    // A hole (tool axis +z): to the clearance, down at the cycle feed, back up; exact stops.
    ASSERT_EQ(made.size(), 3u);
    const Vector3 top = p + Vector3::UnitZ() * clear;
    EXPECT_LT((w[made[0]].p - top).norm(), 1e-12);
    EXPECT_LT((w[made[1]].p - (p - Vector3::UnitZ() * depth)).norm(), 1e-12);
    EXPECT_LT((w[made[2]].p - top).norm(), 1e-12);
    EXPECT_TRUE(w[made[1]].feed.has_value());
    EXPECT_DOUBLE_EQ(w[made[1]].feed.value_or(0), cycle_feed);
    EXPECT_FALSE(w[made[1]].rapid);
    EXPECT_TRUE(w[made[2]].rapid);
    for (std::size_t i : made) EXPECT_NE(w[i].stop, StopKind::kNone);
  }
  EXPECT_EQ(operations, 15);
  EXPECT_EQ(tool_paths, 15);

  // Three tools: three tool changes, each noted with the tool's number, name and diameter, at
  // the waypoint where the tool is when the operation that takes it begins.
  std::vector<std::size_t> changes;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i].stop == StopKind::kToolChange) changes.push_back(i);
  }
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_EQ(changes[0], 0u);
  const char* kTools[] = {"tool 1 'EM10', diameter 10 mm", "tool 2 'BALL_MILL_6', diameter 6 mm",
                          "tool 3 'DRILL_5', diameter 5 mm"};
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const ToolpathNote* note = FindNote(*toolpath, kTools[k]);
    ASSERT_NE(note, nullptr);
    EXPECT_TRUE(absl::StartsWith(note->message, "Tool change at line")) << note->message;
    EXPECT_EQ(note->source_line, operation_starts[static_cast<std::size_t>(5 * k)]);
    EXPECT_EQ(note->waypoint, static_cast<int>(changes[static_cast<std::size_t>(k)]));
    EXPECT_FALSE(note->warning);
    // The change happens where the previous operation left the tool: its last waypoint, the
    // one made before the new operation's TOOL PATH line.
    if (k > 0) {
      const std::size_t at = changes[static_cast<std::size_t>(k)];
      EXPECT_LT(w[at].source_line, note->source_line);
      EXPECT_GT(w[at + 1].source_line, note->source_line);
    }
  }
  int tool_change_notes = 0;
  for (const ToolpathNote& note : toolpath->notes) {
    if (absl::StartsWith(note.message, "Tool change")) ++tool_change_notes;
  }
  EXPECT_EQ(tool_change_notes, 3);  // SELECT/TOOL (a preselection) and LOAD/TOOL again: none

  // DELAY/2.0 in operation 3: a 2 s dwell where the tool is (the GOTO before it).
  int dwells = 0;
  for (const Waypoint& waypoint : w) {
    if (waypoint.stop == StopKind::kDwell) {
      ++dwells;
      EXPECT_DOUBLE_EQ(waypoint.dwell, 2.0);
    }
  }
  EXPECT_EQ(dwells, 1);
  // OPSTOP (operation 5) and STOP (10): program stops, which the tool change there outranks.
  for (const char* word : {"OPSTOP", "STOP"}) {
    const ToolpathNote* note = FindNote(*toolpath, absl::StrCat(word, " at line "));
    ASSERT_NE(note, nullptr) << word;
    EXPECT_GE(w[static_cast<std::size_t>(note->waypoint)].stop, StopKind::kProgramStop);
  }

  // The header: one note. Every skipped word: one note with its count.
  const ToolpathNote* header = FindNote(*toolpath, "NX's listing header at lines 1-6");
  ASSERT_NE(header, nullptr);
  EXPECT_EQ(header->waypoint, 0);
  EXPECT_TRUE(absl::StrContains(header->message, "'cam_engineer'"));
  for (const char* word : {"PAINT", "SPINDL", "COOLNT", "PPRINT", "END-OF-PATH", "CUTCOM/OFF",
                           "INSERT", "TLDATA", "MSYS", "LOAD/TOOL", "SELECT/TOOL", "TOOL PATH"}) {
    SCOPED_TRACE(word);
    const std::string major = absl::StrContains(word, "/")
                                  ? std::string(absl::string_view(word).substr(0, 4))
                                  : std::string(word);
    int count = words[major == "CUTC"   ? "CUTCOM"
                      : major == "LOAD" ? "LOAD"
                      : major == "SELE" ? "SELECT"
                                        : major];
    const ToolpathNote* note = FindNote(*toolpath, absl::StrCat(word, " at line"));
    ASSERT_NE(note, nullptr);
    EXPECT_TRUE(absl::StrContains(note->message, absl::StrCat("(", count, " record")))
        << note->message;
    int notes_of_word = 0;
    for (const ToolpathNote& other : toolpath->notes) {
      if (absl::StartsWith(other.message, absl::StrCat(word, " at line"))) ++notes_of_word;
    }
    EXPECT_EQ(notes_of_word, 1);
  }
  EXPECT_TRUE(FindNote(*toolpath, "Tool Path Listing at line 463 (1 record)") != nullptr);
  EXPECT_LE(toolpath->notes.size(), 30u);  // 463 lines, a few hundred records: a few notes
  for (std::size_t i = 1; i < toolpath->notes.size(); ++i) {
    EXPECT_LE(toolpath->notes[i - 1].waypoint, toolpath->notes[i].waypoint);
  }
  for (const ToolpathNote& note : toolpath->notes) {
    EXPECT_FALSE(note.warning) << note.message;
    EXPECT_GE(note.waypoint, 0);
    EXPECT_LT(note.waypoint, static_cast<int>(w.size()));
  }

  // Operation 2's helical entry: two turns and three quarters, down from z 5 to 1 mm.
  const std::vector<std::size_t>* helix = nullptr;
  for (const PlainRecord& record : records) {
    if (record.major == "CIRCLE" && record.fields.back() == "2") helix = &by_line[record.line];
  }
  ASSERT_NE(helix, nullptr);
  const Vector3 centre(0.040, 0.013, 0);
  double turned = 0;
  Vector3 previous = w[helix->front() - 1].p;
  for (std::size_t k = helix->front(); k <= helix->back() + 1; ++k) {
    const Vector3 a = previous - centre, b = w[k].p - centre;
    // NX: clockwise about (0, 0, 1).
    turned += -std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
    EXPECT_NEAR(Vector3(b.x(), b.y(), 0).norm(), 0.003, 1e-9);
    EXPECT_NEAR(w[k].p.z(), 0.005 - 0.004 * turned / (2.75 * 2 * std::numbers::pi), 1e-9);
    previous = w[k].p;
  }
  EXPECT_NEAR(turned, 2.75 * 2 * std::numbers::pi, 1e-9);
}

// The NX fixtures of ../shared (skipped when absent): read as before (apt_cl_test checks
// every pose), now with the first tool as a tool change at the start and nothing else
// stopping, and one note per record word.
TEST(AptClNxTest, SharedNxFixturesHaveOneToolAndTheirRecordsNoted) {
  const std::string dir = std::string(CELLPATH_SHARED_DIR) + "/fixtures/toolpaths/nx_clsf/";
  struct Fixture {
    const char* file;
    const char* tool;
    int paint;
  };
  for (const Fixture& fixture :
       {Fixture{"APT_Variable_Axis.txt", "tool 'BALL_MILL_1.00', diameter 1 inch", 31},
        Fixture{"APT_Zig_Zag_Smoothed.txt", "tool 0 'FACEMILL', diameter 10 mm", 42}}) {
    SCOPED_TRACE(fixture.file);
    const std::string text = ReadText(dir + fixture.file);
    if (text.empty()) GTEST_SKIP() << "no shared fixtures at " << dir;
    absl::StatusOr<Toolpath> toolpath = ReadAptCl(dir + fixture.file);
    ASSERT_TRUE(toolpath.ok()) << toolpath.status();
    for (std::size_t i = 0; i < toolpath->waypoints.size(); ++i) {
      EXPECT_EQ(toolpath->waypoints[i].stop, i == 0 ? StopKind::kToolChange : StopKind::kNone) << i;
      EXPECT_EQ(toolpath->waypoints[i].dwell, 0.0);
    }
    int paint = 0;
    for (const PlainRecord& record : PlainRecords(text)) paint += record.major == "PAINT";
    EXPECT_EQ(paint, fixture.paint);
    const ToolpathNote* change = FindNote(*toolpath, "Tool change at line 1 ");
    ASSERT_NE(change, nullptr);
    EXPECT_TRUE(absl::StrContains(change->message, fixture.tool)) << change->message;
    const ToolpathNote* note = FindNote(*toolpath, "PAINT at lines");
    ASSERT_NE(note, nullptr);
    EXPECT_TRUE(absl::StrContains(note->message, absl::StrCat("(", paint, " records)")));
    EXPECT_LE(toolpath->notes.size(), 10u);
    for (const ToolpathNote& n : toolpath->notes) EXPECT_FALSE(n.warning) << n.message;
  }
}

}  // namespace
}  // namespace cellpath::core
