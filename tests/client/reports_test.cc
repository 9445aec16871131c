// Reports that stay right on long jobs: partial outputs that say they are partial (a
// deadline, Ctrl-C, a server gone mid-stream), their exit codes, one move count in the CLI,
// the report and the server's log, the reachable and unreachable deviations apart, the
// plot's marker cap said in the plot, and messages that name the flag the user typed.
// The end-to-end tests run the `cellpath` binary against real `cellpathd` processes.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include "tests/common/cli_run.h"

#include "client/flags.h"
#include "client/plot.h"
#include "client/report.h"
#include "tests/common/cellpathd_process.h"

namespace cellpath::client {
namespace {

using Clock = std::chrono::steady_clock;

const std::string kCells = std::string(CELLPATH_SOURCE_DIR) + "/cells";

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (std::to_string(getpid()) + "_reports_test_" + name))
      .string();
}

std::string WriteTemp(const std::string& name, const std::string& content) {
  const std::string path = Temp(name);
  std::ofstream(path) << content;
  return path;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The last non-empty line of a file.
std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

using Result = cellpath::testing::CliResult;

Result RunCli(const std::string& arguments) {
  return cellpath::testing::RunCommand(std::string(CELLPATH_CLI) + " " + arguments);
}

// `cellpath args...` as a child process (stdout and stderr to `output`), for the tests that
// signal it or its server mid-stream.
pid_t StartCli(const std::vector<std::string>& args, const std::string& output) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (std::FILE* out = std::fopen(output.c_str(), "w"); out != nullptr) {
      dup2(fileno(out), STDOUT_FILENO);
      dup2(fileno(out), STDERR_FILENO);
    }
    std::vector<std::string> all = {CELLPATH_CLI};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(CELLPATH_CLI, argv.data());
    _exit(127);
  }
  return pid;
}

// The exit code of `pid` once it ends within `timeout`; −1 (and killed) otherwise.
int WaitExit(pid_t pid, std::chrono::seconds timeout) {
  const Clock::time_point until = Clock::now() + timeout * CELLPATH_SLOWDOWN;
  while (Clock::now() < until) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

// Waits until `path` holds at least `lines` lines (the CSV's header and samples streaming in).
bool WaitForLines(const std::string& path, int lines) {
  const Clock::time_point until = Clock::now() + std::chrono::seconds(60) * CELLPATH_SLOWDOWN;
  while (Clock::now() < until) {
    std::ifstream in(path);
    int n = 0;
    for (std::string line; n < lines && std::getline(in, line);) ++n;
    if (n >= lines) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// A long, slow program of the paper cell in its base frame: 400 poses on a circle of 20 mm,
// at 0.05 mm/s about 2,500 s of trajectory (625,000 samples): it streams for seconds.
const std::string& LongProgram() {
  static const std::string path = [] {
    std::string csv = "# frame: base\n# feed_mm_per_s: 0.05\n";
    for (int i = 0; i <= 400; ++i) {
      const double a = 2 * M_PI * i / 400;
      char row[128];
      std::snprintf(row, sizeof row, "%.4f,%.4f,705,5,-25,10\n", 570 + 20 * std::cos(a),
                    20 + 20 * std::sin(a));
      csv += row;
    }
    return WriteTemp("long.csv", csv);
  }();
  return path;
}

// Loads the paper cell on the server at `address` (a plan of Table 3 until one passes), so
// that a test's own deadline is spent on its program, not on the cell's first load.
void WarmUp(const std::string& address) {
  for (int i = 0; i < 5; ++i) {
    const std::string command = std::string(CELLPATH_CLI) +
                                " plan --cell paper --cell-toolpath table3 --server " + address +
                                " > /dev/null 2>&1";
    if (std::system(command.c_str()) == 0) return;
  }
}

// One cellpathd for the tests that need no server of their own, with the paper cell loaded;
// stopped when the program exits (a static, so that no server outlives the tests).
cellpath::testing::CellpathdProcess& SharedServer() {
  struct Shared {
    Shared() : process(CELLPATHD, kCells) { WarmUp(process.address()); }
    cellpath::testing::CellpathdProcess process;
  };
  static Shared shared;
  return shared.process;
}

// ---------------------------------------------------------------------------------------
// Messages name the flag the user typed.

TEST(NameFlagsTest, FieldPathsBecomeTheFlagsOfPlanAndIk) {
  struct Case {
    std::string message, expected;
  };
  const Case cases[] = {
      {"toolpath_file.format is unset and prog.xyz: unknown extension",
       "--format is unset and prog.xyz: unknown extension"},
      {"options.tolerance_mm must be within 0.0001 – 1000 mm, got 5000",
       "--tolerance must be within 0.0001 – 1000 mm, got 5000"},
      {"options.angular_tolerance_deg must be within 5.73e-05 – 90 deg, got 100",
       "--angular-tolerance must be within 5.73e-05 – 90 deg, got 100"},
      {"options.machine.rotary_axes[0].letter must be A, B or C, got 'Q'",
       "--rotary-axes (rotary_axes[0].letter) must be A, B or C, got 'Q'"},
      {"options.machine.rotary_axes must list 1 to 3 axes, got 4",
       "--rotary-axes must list 1 to 3 axes, got 4"},
      {"p.nc:3: B12 is a rotary axis word: declare the machine (ToolpathReadOptions::machine) "
       "to read it",
       "p.nc:3: B12 is a rotary axis word: declare the machine (--rotary-axes) to read it"},
      {"cell_toolpath_name 'nosuch' is not a toolpath of cell 'paper'",
       "--cell-toolpath 'nosuch' is not a toolpath of cell 'paper'"},
      {"set options.period_s.", "set --period."},
      // Not a field path: part of a longer name, or another path.
      {"options.tolerance_mmx and my.options.tolerance_mm stay",
       "options.tolerance_mmx and my.options.tolerance_mm stay"},
  };
  for (const Case& c : cases) EXPECT_EQ(NameFlags(c.message, PlanFieldFlags()), c.expected);
  EXPECT_EQ(
      NameFlags("tcp_pose.position.x_mm must be within ±100000 mm, got 1e+09", IkFieldFlags()),
      "--pose x must be within ±100000 mm, got 1e+09");
}

// Each message path a CLI user can reach, end to end: the flag, never the API field.
TEST(NameFlagsTest, TheCliSaysTheFlagOfEveryServerMessage) {
  const std::string server = " --server " + SharedServer().address();
  const std::string table3 = " --toolpath " + kCells + "/paper/toolpaths/table3.csv";
  const std::string unknown =
      WriteTemp("program.xyz", "550,10,700,5,-25,10\n590,10,704,5,-25,10\n");
  const std::string posted =
      WriteTemp("posted.nc", "G21 G90\nG43.4 H1\nG1 X10 Y0 Z5 F600\nG1 X20 B15 F600\n");
  struct Case {
    std::string arguments, flag, field;
  };
  const Case cases[] = {
      {"plan --cell paper --toolpath " + unknown, "--format", "toolpath_file.format"},
      {"plan --cell paper" + table3 + " --tolerance 5000", "--tolerance", "options.tolerance_mm"},
      {"plan --cell paper" + table3 + " --angular-tolerance 100", "--angular-tolerance",
       "options.angular_tolerance_deg"},
      {"plan --cell paper" + table3 + " --period 5", "--period", "options.period_s"},
      {"plan --cell paper" + table3 + " --feed 1e9", "--feed", "options.feed_override_mm_per_s"},
      {"plan --cell paper" + table3 + " --rapid-feed 1e9", "--rapid-feed",
       "options.rapid_feed_mm_per_s"},
      {"plan --cell paper" + table3 + " --arc-tolerance 5000", "--arc-tolerance",
       "options.arc_tolerance_mm"},
      {"plan --cell paper" + table3 + " --rotary-axes Q:table:0,1,0", "--rotary-axes",
       "options.machine"},
      {"plan --cell paper" + table3 + " --rotary-axes B:table:0,0,0", "--rotary-axes",
       "options.machine"},
      {"plan --cell paper --toolpath " + posted, "--rotary-axes", "ToolpathReadOptions"},
      {"plan --cell paper --cell-toolpath nosuch", "--cell-toolpath", "cell_toolpath_name"},
      {"ik --cell paper --pose 1e9,0,700,0,0,0", "--pose x", "tcp_pose"},
  };
  for (const Case& c : cases) {
    const Result r = RunCli(c.arguments + server);
    EXPECT_EQ(r.exit_code, 2) << c.arguments << "\n" << r.output;
    EXPECT_TRUE(Contains(r.output, c.flag)) << c.arguments << "\n" << r.output;
    EXPECT_FALSE(Contains(r.output, c.field)) << c.arguments << "\n" << r.output;
  }
}

// ---------------------------------------------------------------------------------------
// One move count everywhere.

TEST(MovesTextTest, SaysTheProgramsMovesAndThePlannedOnesWhereTheyDiffer) {
  EXPECT_EQ(MovesText(8, 7), "8 waypoints, 7 moves");
  EXPECT_EQ(MovesText(8, 7, 0), "8 waypoints, 7 moves");
  EXPECT_EQ(MovesText(15156, 15154, 1),
            "15156 waypoints, 15155 moves (15154 planned: 1 repeated pose dropped)");
  EXPECT_EQ(MovesText(6, 3, 2), "6 waypoints, 5 moves (3 planned: 2 repeated poses dropped)");
  EXPECT_EQ(MovesText(100, 90, 1),
            "100 waypoints, 99 moves (90 planned: 1 repeated pose dropped, 8 waypoints joined "
            "into chords)");
  EXPECT_EQ(MovesText(100, 97, 0),
            "100 waypoints, 99 moves (97 planned: 2 waypoints joined "
            "into chords)");
  EXPECT_EQ(MovesText(6, 3),
            "6 waypoints, 5 moves (3 planned: repeated poses dropped, dense stretches joined "
            "into chords)");
}

// A program with a repeated pose in the middle and one at the end: the CLI, the JSON report
// (header and summary) and the server's log line give the same counts.
TEST(MoveCountTest, TheCliTheReportAndTheServerLogAgree) {
  const std::string log = Temp("server.log");
  cellpath::testing::CellpathdProcess server(CELLPATHD, kCells, {}, log);
  const std::string program = WriteTemp("repeated.csv",
                                        "# frame: base\n# feed_mm_per_s: 80\n"
                                        "550,10,700,5,-25,10\n"
                                        "590,10,704,5,-25,10\n"
                                        "590,10,704,5,-25,10\n"
                                        "590,26,708,5,-25,10\n"
                                        "560,26,708,5,-25,10\n"
                                        "560,26,708,5,-25,10\n");
  const std::string json = Temp("repeated.json");
  const Result r = RunCli("validate --cell paper --toolpath " + program + " --json " + json +
                          " --server " + server.address());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Contains(r.output, "6 waypoints, 5 moves (3 planned: 2 repeated poses dropped)"))
      << r.output;
  const std::string report = ReadAll(json);
  EXPECT_TRUE(Contains(report, "\"waypoint_count\": 6")) << report.substr(0, 2000);
  EXPECT_TRUE(Contains(report, "\"move_count\": 3")) << "the header's planned moves";
  EXPECT_TRUE(Contains(report, "\"move_count\": 5")) << "the summary's program moves";
  EXPECT_TRUE(Contains(report, "\"planned_move_count\": 3"));
  EXPECT_TRUE(Contains(report, "\"repeated_pose_count\": 2"));
  // The middle one is a note (the trailing one is core/motion's to note).
  EXPECT_TRUE(Contains(report, "PLAN_NOTE_KIND_DROPPED_POSE")) << report.substr(0, 4000);
  // The log line is written when the call ends, just after the client has its answer.
  std::string line;
  for (const Clock::time_point until = Clock::now() + std::chrono::seconds(10);
       Clock::now() < until && line.empty();
       std::this_thread::sleep_for(std::chrono::milliseconds(20))) {
    std::istringstream text(ReadAll(log));
    for (std::string l; std::getline(text, l);) {
      if (Contains(l, "PlanToolpath")) line = l;
    }
  }
  EXPECT_TRUE(Contains(line, " moves=5 (3 planned: 2 repeated poses dropped) ")) << line;
  std::filesystem::remove(log);
}

// ---------------------------------------------------------------------------------------
// Partial outputs say they are partial; a deadline has its own exit code.

TEST(PartialOutputTest, ACompleteCsvEndsWithItsFooter) {
  const std::string csv = Temp("t3.csv");
  const Result r = RunCli("plan --cell paper --cell-toolpath table3 --out " + csv + " --server " +
                          SharedServer().address());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string last = LastLine(csv);
  EXPECT_EQ(last.rfind("# complete: ", 0), 0u) << last;
  // validate --trajectory reads it back, footer and all.
  const Result again =
      RunCli("validate --cell paper --trajectory " + csv + " --server " + SharedServer().address());
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

void ExpectIncomplete(const std::string& csv, const std::string& json,
                      const std::string& stopped_by, const std::string& csv_reason) {
  const std::string last = LastLine(csv);
  EXPECT_EQ(last.rfind("# incomplete: ", 0), 0u) << last;
  EXPECT_TRUE(Contains(last, csv_reason)) << last;
  EXPECT_TRUE(Contains(last, "the last at t_s")) << last;
  const std::string report = ReadAll(json);
  EXPECT_TRUE(Contains(report, "\"complete\": false")) << report.substr(0, 600);
  EXPECT_TRUE(Contains(report, "\"verdict\": \"incomplete\"")) << report.substr(0, 600);
  EXPECT_TRUE(Contains(report, "\"stopped_by\": \"" + stopped_by + "\"")) << report.substr(0, 600);
  EXPECT_FALSE(Contains(report, "\"summary\"")) << "a stream stopped early has no summary";
}

// The server's own time limit (cellpathd --max-request-s) ends the call DEADLINE_EXCEEDED:
// exit code 5, the CSV's footer and the report say so.
TEST(PartialOutputTest, TheServersTimeLimitIsExitFiveWithIncompleteOutputs) {
  cellpath::testing::CellpathdProcess server(CELLPATHD, kCells, {"--max-request-s", "3"});
  WarmUp(server.address());
  const std::string csv = Temp("limit.csv"), json = Temp("limit.json");
  const Result r = RunCli("validate --cell paper --toolpath " + LongProgram() + " --out " + csv +
                          " --json " + json + " --server " + server.address());
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_TRUE(Contains(r.output, "DEADLINE_EXCEEDED")) << r.output;
  EXPECT_TRUE(Contains(r.output, "is incomplete")) << r.output;
  ExpectIncomplete(csv, json, "deadline", "stopped by the deadline (DEADLINE_EXCEEDED");
  EXPECT_TRUE(Contains(LastLine(csv), "--max-request-s")) << LastLine(csv);
}

// The client's own deadline (--timeout) is the same exit code and the same marks.
TEST(PartialOutputTest, TheClientsTimeoutIsExitFiveWithIncompleteOutputs) {
  const std::string csv = Temp("timeout.csv"), json = Temp("timeout.json");
  const Result r = RunCli("plan --cell paper --toolpath " + LongProgram() + " --out " + csv +
                          " --json " + json + " --timeout 3 --server " + SharedServer().address());
  EXPECT_EQ(r.exit_code, 5) << r.output;
  ExpectIncomplete(csv, json, "deadline", "stopped by the deadline (DEADLINE_EXCEEDED");
}

// Ctrl-C cancels the call: exit code 130, outputs marked.
TEST(PartialOutputTest, SigintCancelsTheCallAndMarksTheOutputs) {
  const std::string csv = Temp("sigint.csv"), json = Temp("sigint.json");
  const std::string output = Temp("sigint.out");
  const pid_t pid = StartCli({"plan", "--cell", "paper", "--toolpath", LongProgram(), "--out", csv,
                              "--json", json, "--server", SharedServer().address()},
                             output);
  ASSERT_TRUE(WaitForLines(csv, 3)) << ReadAll(output);
  kill(pid, SIGINT);
  EXPECT_EQ(WaitExit(pid, std::chrono::seconds(10)), 130) << ReadAll(output);
  ExpectIncomplete(csv, json, "interrupt", "stopped by an interrupt (SIGINT)");
  EXPECT_TRUE(Contains(ReadAll(output), "interrupted")) << ReadAll(output);
}

// A server that goes away mid-stream: exit code 3 (no server), outputs marked.
TEST(PartialOutputTest, AServerGoneMidStreamMarksTheOutputs) {
  auto server = std::make_unique<cellpath::testing::CellpathdProcess>(CELLPATHD, kCells);
  WarmUp(server->address());
  const std::string csv = Temp("gone.csv"), json = Temp("gone.json");
  const std::string output = Temp("gone.out");
  const pid_t pid = StartCli({"plan", "--cell", "paper", "--toolpath", LongProgram(), "--out", csv,
                              "--json", json, "--server", server->address()},
                             output);
  ASSERT_TRUE(WaitForLines(csv, 3)) << ReadAll(output);
  server->Signal(SIGKILL);
  // gRPC reports the lost stream as UNAVAILABLE (exit 3) or, mid-message, UNKNOWN (exit 4).
  const int code = WaitExit(pid, std::chrono::seconds(20));
  EXPECT_TRUE(code == 3 || code == 4) << code << "\n" << ReadAll(output);
  const std::string report = ReadAll(json);
  const bool lost = Contains(report, "\"stopped_by\": \"connection_lost\"");
  ExpectIncomplete(csv, json, lost ? "connection_lost" : "error",
                   lost ? "stopped by the lost connection (UNAVAILABLE" : "stopped by an error (");
}

TEST(ReportJsonTest, AnIncompleteReportSaysWhyAndHowFar) {
  PlanResult result;
  result.has_header = true;
  result.header.set_cell_id("paper");
  result.end.complete = false;
  result.end.stopped_by = "deadline";
  result.end.status_code = "DEADLINE_EXCEEDED";
  result.end.status_message = "the request ran for the server's limit of 600 s";
  result.end.samples = 475000;
  result.end.last_t_s = 1900.004;
  const std::string json = PlanReportJson(result);
  EXPECT_TRUE(Contains(json, "\"verdict\": \"incomplete\""));
  EXPECT_TRUE(Contains(json, "\"complete\": false"));
  EXPECT_TRUE(Contains(json, "\"stopped_by\": \"deadline\""));
  EXPECT_TRUE(Contains(json, "\"samples_received\": 475000"));
  EXPECT_TRUE(Contains(json, "\"last_sample_t_s\": 1900.004000"));
  EXPECT_EQ(IncompleteSentence(result.end),
            "475000 samples, the last at t_s 1900.004000; stopped by the deadline "
            "(DEADLINE_EXCEEDED: the request ran for the server's limit of 600 s)");
  result.end = StreamEnd{};
  result.end.complete = true;
  result.has_summary = true;
  EXPECT_TRUE(Contains(PlanReportJson(result), "\"complete\": true"));
  EXPECT_FALSE(Contains(PlanReportJson(result), "stopped_by"));
}

// ---------------------------------------------------------------------------------------
// Max deviation: the unreachable samples are stated apart, in the same line.

TEST(DeviationTest, UnreachableSamplesAreStatedApartInTheSameLine) {
  const std::string program =
      WriteTemp("spike.csv",
                "# frame: base\n550,10,700,5,-25,10\n2500,10,700,5,-25,10\n590,26,708,15,-45,15\n");
  const std::string json = Temp("spike.json");
  const Result r = RunCli("validate --cell paper --toolpath " + program + " --json " + json +
                          " --server " + SharedServer().address());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  std::string line;
  std::istringstream text(r.output);
  for (std::string l; std::getline(text, l);) {
    if (l.rfind("max deviation", 0) == 0) line = l;
  }
  EXPECT_TRUE(Contains(line, "mm over reachable samples")) << r.output;
  EXPECT_TRUE(Contains(line, "unreachable samples up to")) << line;
  EXPECT_TRUE(Contains(line, "mm off the path")) << line;
  const std::string report = ReadAll(json);
  EXPECT_TRUE(Contains(report, "\"unreachable_sample_count\":")) << report.substr(0, 400);
  EXPECT_TRUE(Contains(report, "\"max_unreachable_deviation_mm\":"));
  EXPECT_FALSE(Contains(report, "\"max_unreachable_deviation_mm\": 0,"));
}

// ---------------------------------------------------------------------------------------
// No silent caps: the plot says how many event markers it shows.

PlotData ManyEvents(size_t events) {
  PlotData data;
  data.title = "many events";
  for (int i = 0; i < 2000; ++i) {
    PlotSample s;
    s.t_s = 0.004 * i;
    s.x_mm = 500 + 0.1 * i;
    s.y_mm = 20 * std::sin(0.01 * i);
    s.z_mm = 700;
    s.feed_mm_per_s = 50;
    s.move = i / 10;
    data.samples.push_back(s);
  }
  for (size_t k = 0; k < events; ++k) {
    const double t = 8.0 * static_cast<double>(k) / static_cast<double>(events);
    data.events.push_back(PlotEvent{"clearance", k % 2 == 0 ? "error" : "warning", t, t,
                                    static_cast<int>(k), 1, "an event"});
  }
  return data;
}

TEST(PlotMarkerTest, ThePlotSaysHowManyEventMarkersItShows) {
  const std::string svg = RenderSvg(ManyEvents(7806));
  EXPECT_TRUE(Contains(svg, "event markers: first 200 of 7,806 events shown")) << "no cap note";
  EXPECT_TRUE(Contains(svg, "--json lists every event"));
  // Few events, each at its own place: every one has a marker, and no note.
  EXPECT_FALSE(Contains(RenderSvg(ManyEvents(5)), "event markers:"));
  EXPECT_EQ(MarkerNote(10, 10, 0, 0, 0), "");
  // A text cut for the plot says how much was cut.
  PlotData long_title = ManyEvents(1);
  long_title.title = std::string(400, 'a');
  EXPECT_TRUE(Contains(RenderSvg(long_title), "\xE2\x80\xA6 (100 more characters)"));
  EXPECT_EQ(MarkerNote(300, 150, 0, 150, 0),
            "event markers: 150 of 300 events shown (150 share a marker's spot); --json lists "
            "every event");
}

}  // namespace
}  // namespace cellpath::client
