// End-to-end tests of the `cellpath` binary against a real `cellpathd` process on loopback
// (serving cells/): real processes, real cells, real files.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include "tests/common/cli_run.h"

#include "client/regress.h"
#include "tests/common/cellpathd_process.h"
#include "tests/common/test_certificates.h"

namespace {

// One cellpathd for every test of this program (cells load once and stay cached), stopped
// when the tests end.
class ServerEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    daemon_ = std::make_unique<cellpath::testing::CellpathdProcess>(
        CELLPATHD, std::string(CELLPATH_SOURCE_DIR) + "/cells");
    address_ = daemon_->address();
  }
  void TearDown() override { daemon_.reset(); }
  static const std::string& address() { return address_; }

 private:
  std::unique_ptr<cellpath::testing::CellpathdProcess> daemon_;
  static inline std::string address_;
};
const auto* const kServerEnvironment = ::testing::AddGlobalTestEnvironment(new ServerEnvironment);

const std::string& ServerAddress() { return ServerEnvironment::address(); }

using Result = cellpath::testing::CliResult;

// Runs `cellpath <arguments> --server <the test server>` (no --server for a bare command).
Result RunCli(const std::string& arguments, bool with_server = true) {
  return cellpath::testing::RunCommand(std::string(CELLPATH_CLI) + " " + arguments +
                                       (with_server ? " --server " + ServerAddress() : ""));
}

const std::string kCell = std::string(CELLPATH_SOURCE_DIR) + "/cells/paper";
const std::string kToolpaths = kCell + "/toolpaths/";

std::string TempFile(const std::string& name, const std::string& content) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << content;
  return p.string();
}

TEST(CliTest, PlanTable3WritesTrajectoryAndSummary) {
  const std::string out = (std::filesystem::temp_directory_path() / "cellpath_t3.csv").string();
  const Result r =
      RunCli("plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("cycle time"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corners           6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("straight sections deviation"), std::string::npos);
  std::ifstream f(out);
  std::string header;
  std::getline(f, header);
  for (const char* column : {"t_s", "j1_deg", "j6_deg", "x_mm", "y_mm", "z_mm", ",i,", ",j,", ",k,",
                             "feed_mm_per_s", "move"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column << " missing in " << header;
  }
  int rows = 0;
  for (std::string line; std::getline(f, line);) ++rows;
  EXPECT_GT(rows, 100);
}

// A dense program has a corner per move: the table shows the ten nearest their tolerance,
// in path order, and says how many there are; the JSON report lists every one.
TEST(CliTest, ADenseProgramsCornerTableShowsTheTenNearestTheirTolerance) {
  std::string csv = "# feed_mm_per_s: 50\n";
  for (int i = 0; i <= 120; ++i) {
    csv += std::to_string(560 + 2 * (i % 20)) + "," + std::to_string(10 + 0.5 * (i / 20)) +
           ",704,5," + std::to_string(-30 + (i % 7)) + ",10\n";
  }
  const std::string path = TempFile("cellpath_dense_corners.csv", csv);
  const std::string json =
      (std::filesystem::temp_directory_path() / "cellpath_dense.json").string();
  const Result r = RunCli("plan --cell " + kCell + " --toolpath " + path + " --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t note = r.output.find("(10 of ");
  ASSERT_NE(note, std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corners shown, those nearest their tolerance; 0 over it"),
            std::string::npos)
      << r.output;
  int rows = 0;
  for (size_t at = r.output.find("  ok\n"); at != std::string::npos && at < note;
       at = r.output.find("  ok\n", at + 1)) {
    ++rows;
  }
  EXPECT_EQ(rows, 10) << r.output;
  std::ifstream report(json);
  std::stringstream text;
  text << report.rdbuf();
  const std::string n = r.output.substr(note + 7, r.output.find(' ', note + 7) - note - 7);
  EXPECT_NE(text.str().find("\"corner_count\": " + n), std::string::npos) << n;
  EXPECT_GT(std::stoi(n), 30);
}

TEST(CliTest, OverridesChangeThePlan) {
  const Result slow =
      RunCli("plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed 40");
  const Result fast =
      RunCli("plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed 80");
  ASSERT_EQ(slow.exit_code, 0) << slow.output;
  ASSERT_EQ(fast.exit_code, 0) << fast.output;
  auto cycle = [](const std::string& s) { return std::stod(s.substr(s.find("cycle time") + 10)); };
  EXPECT_GT(cycle(slow.output), 1.5 * cycle(fast.output));
  const Result tight = RunCli("plan --cell " + kCell + " --toolpath " + kToolpaths +
                              "table3.csv --tolerance 0.1 --period 0.002");
  ASSERT_EQ(tight.exit_code, 0) << tight.output;
  EXPECT_NE(tight.output.find("tolerance 0.100 mm"), std::string::npos) << tight.output;
  EXPECT_NE(tight.output.find("at 2.0 ms"), std::string::npos) << tight.output;
}

TEST(CliTest, BadInputIsOneMessageAndExitTwo) {
  struct Case {
    std::string arguments, fragment;
  };
  const std::string malformed =
      TempFile("cellpath_bad.csv", "550,10,700,5,-25,10\n590,10,abc,5,-45,10\n");
  const std::string columns = TempFile("cellpath_cols.csv", "550,10,700,5,-25\n");
  const std::string nan =
      TempFile("cellpath_nan.csv", "550,10,700,5,-25,10\n590,nan,704,5,-45,10\n");
  const std::string feed =
      TempFile("cellpath_feed.csv", "550,10,700,5,-25,10,80\n590,10,704,5,-45,10,-5\n");
  const Case cases[] = {
      {"plan --cell " + kCell + " --toolpath /nonexistent.csv", "nonexistent.csv"},
      {"plan --cell " + kCell + " --toolpath " + malformed, "cellpath_bad.csv:2"},
      {"plan --cell " + kCell + " --toolpath " + columns, "cellpath_cols.csv:1"},
      {"plan --cell " + kCell + " --toolpath " + nan, "cellpath_nan.csv:2"},
      {"plan --cell " + kCell + " --toolpath " + feed, "cellpath_feed.csv:2"},
      {"plan --cell nonexistent --toolpath " + kToolpaths + "table3.csv", "nonexistent"},
      {"plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed -5",
       "--feed must be > 0"},
      {"plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --period x",
       "--period must be a number"},
      {"plan --cell " + kCell, "--toolpath FILE or --cell-toolpath NAME"},
      {"plan --cell " + kCell + " --cell-toolpath nosuch", "nosuch"},
      {"plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --frobnicate 3",
       "unknown flag --frobnicate"},
      {"ik --cell " + kCell + " --pose 1,2,3", "six numbers"},
  };
  for (const Case& c : cases) {
    const Result r = RunCli(c.arguments);
    EXPECT_EQ(r.exit_code, 2) << c.arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.arguments << "\n" << r.output;
  }
}

}  // namespace

namespace {

TEST(CliTest, ValidateTable3PassesAndWritesJson) {
  const std::string json = (std::filesystem::temp_directory_path() / "cellpath_t3.json").string();
  const Result r = RunCli("validate --cell " + kCell + " --toolpath " + kToolpaths +
                          "table3.csv --json " + json);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("verdict           PASS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("min clearance"), std::string::npos) << r.output;
  std::ifstream f(json);
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_NE(text.str().find("\"verdict\": \"pass\""), std::string::npos) << text.str();
  // The clearance to the cell: nothing within the margin on Table 3, so its bound.
  EXPECT_NE(text.str().find("\"at_least_mm\": 5"), std::string::npos) << text.str();
}

TEST(CliTest, ValidateTooFastIsAViolation) {
  // The paper's plan keeps 3000 mm/s and breaks the joint limits.
  const Result r = RunCli("validate --cell " + kCell + " --toolpath " + kToolpaths +
                          "table3.csv --feed 3000 --as-programmed");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("verdict           FAIL"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos);
  EXPECT_NE(r.output.find("limits not held"), std::string::npos) << r.output;
  // By default the feed schedule holds them and says where it slowed down and why.
  const Result held =
      RunCli("validate --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed 3000");
  EXPECT_EQ(held.exit_code, 0) << held.output;
  EXPECT_NE(held.output.find("verdict           PASS"), std::string::npos) << held.output;
  EXPECT_NE(held.output.find("feed_reduced"), std::string::npos) << held.output;
  EXPECT_NE(held.output.find("jerk limit"), std::string::npos) << held.output;
  EXPECT_NE(held.output.find("at the feeds"), std::string::npos) << held.output;
}

TEST(CliTest, ValidateBadInputExitsTwo) {
  const Result r = RunCli("validate --cell " + kCell + " --toolpath /nonexistent.csv");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const Result s = RunCli("validate --cell " + kCell + " --toolpath " + kToolpaths +
                          "table3.csv --json /nonexistent/dir/r.json");
  EXPECT_EQ(s.exit_code, 2) << s.output;
  EXPECT_NE(s.output.find("cannot write"), std::string::npos) << s.output;
}

}  // namespace

namespace {

// Issue 10: numbers out of range passed as PASS (a feed of 1e-300: one sample, a 1.4e302 s
// cycle; x = 1e300 mm: a NaN cycle) or exited 0 (y = 1e30 mm). They are bad input now: exit
// 2, naming the file, line and field.
TEST(CliTest, OutOfRangeNumbersExitTwoNamingTheLine) {
  const std::string header =
      "# frame: base\nx_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,feed_mm_per_s\n";
  const std::string first = "550,10,700,5,-25,10,\n", last = "590,26,708,15,-45,15,\n";
  struct Case {
    std::string command, name, row, fragment;
  };
  const Case cases[] = {
      {"validate", "cellpath_feed_1e-300.csv", "590,10,704,5,-45,10,1e-300\n",
       "cellpath_feed_1e-300.csv:4: feed_mm_per_s must be within"},
      {"validate", "cellpath_x_1e300.csv", "1e300,10,704,5,-45,10,\n",
       "cellpath_x_1e300.csv:4: x_mm must be within ±100000 mm"},
      {"plan", "cellpath_y_1e30.csv", "590,1e30,704,5,-45,10,\n",
       "cellpath_y_1e30.csv:4: y_mm must be within ±100000 mm, got 1e+30"},
  };
  for (const Case& c : cases) {
    const std::string path = TempFile(c.name, header + first + c.row + last);
    const Result r = RunCli(c.command + " --cell " + kCell + " --toolpath " + path);
    EXPECT_EQ(r.exit_code, 2) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("PASS"), std::string::npos) << r.output;
  }
}

// An unreachable pose inside the ranges makes `plan` exit 1, and `validate` FAIL, even when
// no sample falls on it: a spike out of reach at the largest feed, sampled once a second.
TEST(CliTest, AnUnreachablePoseMakesPlanExitOne) {
  const std::string path =
      TempFile("cellpath_spike.csv",
               "# frame: base\n# feed_mm_per_s: 80\n"
               "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,feed_mm_per_s\n"
               "550,10,700,5,-25,10,\n590,10,704,5,-25,10,\n590,26,708,5,-25,10,\n"
               "1500,26,708,5,-25,10,100000\n590,26,708,5,-25,10,100000\n"
               "560,26,708,5,-25,10,\n560,40,708,5,-25,10,\n");
  const std::string json =
      (std::filesystem::temp_directory_path() / "cellpath_spike.json").string();
  const Result plan =
      RunCli("plan --cell " + kCell + " --toolpath " + path + " --period 1 --json " + json);
  EXPECT_EQ(plan.exit_code, 1) << plan.output;
  EXPECT_NE(plan.output.find("has no IK solution"), std::string::npos) << plan.output;
  std::ifstream report(json);
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_NE(text.str().find("\"verdict\": \"fail\""), std::string::npos) << text.str();
  const Result validate =
      RunCli("validate --cell " + kCell + " --toolpath " + path + " --period 1");
  EXPECT_EQ(validate.exit_code, 1) << validate.output;
  EXPECT_NE(validate.output.find("verdict           FAIL"), std::string::npos) << validate.output;
  // Planned at the cell's feed and period, the samples see it too.
  const std::string slow = TempFile("cellpath_unreachable.csv",
                                    "# frame: base\n550,10,700,5,-25,10\n2500,10,700,5,-25,10\n"
                                    "590,26,708,15,-45,15\n");
  EXPECT_EQ(RunCli("plan --cell " + kCell + " --toolpath " + slow).exit_code, 1);
}

}  // namespace

namespace {

TEST(CliTest, WorkpieceFrameToolpathIsPlacedByTheCell) {
  // Table 1 written relative to the blank (placed at 577, 26, 695 mm in cells/paper): the
  // same motion as Table 1 in the base frame, so the same summary.
  const std::string path = TempFile("cellpath_t1_workpiece.csv",
                                    "# frame: workpiece\n"
                                    "# feed_mm_per_s: 100\n"
                                    "# tolerance_mm: 2\n"
                                    "-27,4,5,30,-25,-10\n"
                                    "13,-16,15,-20,-30,-5\n");
  const Result base = RunCli("plan --cell " + kCell + " --toolpath " + kToolpaths + "table1.csv");
  const Result work = RunCli("plan --cell " + kCell + " --toolpath " + path);
  ASSERT_EQ(base.exit_code, 0) << base.output;
  ASSERT_EQ(work.exit_code, 0) << work.output;
  // Cycle time, corners and every joint's peaks agree (the straight-section deviation is
  // rounding noise, ~1e-13 mm, and differs).
  auto before = [](const std::string& s) {
    const size_t from = s.find("cycle time");
    return s.substr(from, s.find("straight sections") - from);
  };
  auto joints = [](const std::string& s) {
    const size_t from = s.find("joint  peak");
    return s.substr(from, s.find("note:") - from);
  };
  EXPECT_EQ(before(base.output), before(work.output));
  EXPECT_EQ(joints(base.output), joints(work.output));
}

}  // namespace

namespace {

TEST(CliTest, UnknownCommandAndNoServer) {
  const Result unknown = RunCli("frobnicate", false);
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("unknown command"), std::string::npos) << unknown.output;
  // Nothing listens on port 1 of loopback: exit code 3, naming the address.
  const Result none = RunCli("cells --server 127.0.0.1:1", false);
  EXPECT_EQ(none.exit_code, 3) << none.output;
  EXPECT_NE(none.output.find("127.0.0.1:1"), std::string::npos) << none.output;
}

// A deadline that passed is exit code 5, apart from bad input (2), no server (3) and a
// server that could not finish now (4): a job script may retry it with a longer --timeout.
TEST(CliTest, ADeadlineIsExitCode5NotBadInput) {
  const Result late = RunCli("plan --cell paper --cell-toolpath table3 --timeout 0.000001");
  EXPECT_EQ(late.exit_code, 5) << late.output;
  EXPECT_NE(late.output.find("DEADLINE_EXCEEDED"), std::string::npos) << late.output;
}

TEST(CliTest, CellsListsTheCellsAndShowsOne) {
  const Result list = RunCli("cells");
  ASSERT_EQ(list.exit_code, 0) << list.output;
  for (const char* cell : {"paper", "violations", "deburring"}) {
    EXPECT_NE(list.output.find(cell), std::string::npos) << list.output;
  }
  const Result one = RunCli("cells paper");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_NE(one.output.find("joint_a6"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("table3"), std::string::npos) << one.output;
  const Result json = RunCli("cells paper --json");
  ASSERT_EQ(json.exit_code, 0) << json.output;
  EXPECT_NE(json.output.find("\"cell_id\": \"paper\""), std::string::npos) << json.output;
}

// Issue 13, item 6: the global flags (connection flags, --json) mean the same before the
// command as after it; an unknown flag before the command is refused naming it.
TEST(CliTest, GlobalFlagsWorkBeforeOrAfterTheCommand) {
  const std::string cli = std::string(CELLPATH_CLI);
  const std::string server = ServerAddress();
  using cellpath::testing::RunCommand;
  const Result after = RunCommand(cli + " cells paper --server " + server);
  ASSERT_EQ(after.exit_code, 0) << after.output;
  for (const std::string& before : {cli + " --server " + server + " cells paper",
                                    cli + " --server=" + server + " cells paper"}) {
    SCOPED_TRACE(before);
    const Result r = RunCommand(before);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output, after.output);
  }
  // Every command, --json too.
  const Result list = RunCommand(cli + " --server " + server + " cells");
  EXPECT_EQ(list.exit_code, 0) << list.output;
  EXPECT_NE(list.output.find("deburring"), std::string::npos) << list.output;
  const Result json = RunCommand(cli + " --json --server " + server + " cells paper");
  EXPECT_EQ(json.exit_code, 0) << json.output;
  EXPECT_NE(json.output.find("\"cell_id\": \"paper\""), std::string::npos) << json.output;
  const Result plan =
      RunCommand(cli + " --server " + server + " --json plan --cell paper --cell-toolpath table1");
  EXPECT_EQ(plan.exit_code, 0) << plan.output;
  EXPECT_EQ(plan.output.rfind("{", 0), 0u) << plan.output.substr(0, 200);
  const Result ik = RunCommand(cli + " --server " + server +
                               " ik --cell paper --pose 550,10,700,5,-25,10 --frame workpiece");
  EXPECT_EQ(ik.exit_code, 0) << ik.output;
  // Where the server is not, before the command as after it: exit 3 naming the address.
  const Result none = RunCommand(cli + " --server 127.0.0.1:1 cells");
  EXPECT_EQ(none.exit_code, 3) << none.output;
  EXPECT_NE(none.output.find("127.0.0.1:1"), std::string::npos) << none.output;
  // The same flag before and after the command is given twice.
  const Result twice = RunCommand(cli + " --server " + server + " cells --server " + server);
  EXPECT_EQ(twice.exit_code, 2) << twice.output;
  EXPECT_NE(twice.output.find("flag --server given twice"), std::string::npos) << twice.output;
  // Unknown flags before the command, a value missing, a flag the command does not take.
  const Result unknown = RunCommand(cli + " --frobnicate cells --server " + server);
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("unknown flag --frobnicate before the command"), std::string::npos)
      << unknown.output;
  const Result command_flag = RunCommand(cli + " --cell paper plan --server " + server);
  EXPECT_EQ(command_flag.exit_code, 2) << command_flag.output;
  EXPECT_NE(command_flag.output.find("unknown flag --cell before the command"), std::string::npos)
      << command_flag.output;
  const Result no_value = RunCommand(cli + " --server");
  EXPECT_EQ(no_value.exit_code, 2) << no_value.output;
  EXPECT_NE(no_value.output.find("flag --server needs a value"), std::string::npos)
      << no_value.output;
  const Result regress_json = RunCommand(cli + " --json regress /nonexistent --server " + server);
  EXPECT_EQ(regress_json.exit_code, 2) << regress_json.output;
  EXPECT_NE(regress_json.output.find("unknown flag --json"), std::string::npos)
      << regress_json.output;
  // A token on the command line stays refused, before the command too.
  const Result token = RunCommand(cli + " --token abc cells --server " + server);
  EXPECT_EQ(token.exit_code, 2) << token.output;
  EXPECT_NE(token.output.find("--token-file"), std::string::npos) << token.output;
  // Help before the command.
  const Result help = RunCommand(cli + " --server " + server + " --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  EXPECT_NE(help.output.find("usage: cellpath"), std::string::npos) << help.output;
}

TEST(CliTest, IkListsEverySolutionWithItsConfiguration) {
  // The first pose of Table 3: four solutions inside the KR6's limits (one arm branch, two
  // wrists, and the 2π copy of A6 of each).
  const Result r = RunCli("ik --cell paper --pose 550,10,700,5,-25,10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 solutions (analytic OPW solver: ortho-parallel arm with a spherical "
                          "wrist)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("front    up     +"), std::string::npos) << r.output;
  const Result far = RunCli("ik --cell paper --pose 5000,0,0,0,0,0");
  ASSERT_EQ(far.exit_code, 0) << far.output;
  EXPECT_NE(far.output.find("0 solutions"), std::string::npos) << far.output;
}

TEST(CliTest, PlannedTrajectoryValidatesAgainAndPlots) {
  const auto temp = std::filesystem::temp_directory_path();
  const std::string csv = (temp / "cellpath_t3_again.csv").string();
  const std::string svg = (temp / "cellpath_t3.svg").string();
  const std::string html = (temp / "cellpath_t3.html").string();
  const Result plan = RunCli("plan --cell paper --toolpath " + kToolpaths + "table3.csv --out " +
                             csv + " --plot " + svg);
  ASSERT_EQ(plan.exit_code, 0) << plan.output;
  std::ifstream plot(svg);
  std::stringstream text;
  text << plot.rdbuf();
  EXPECT_NE(text.str().find("<svg"), std::string::npos) << text.str().substr(0, 80);
  EXPECT_NE(text.str().find("</svg>"), std::string::npos);
  const Result again = RunCli("validate --cell paper --trajectory " + csv + " --plot " + html);
  EXPECT_EQ(again.exit_code, 2) << again.output;  // --plot is not for --trajectory
  const Result check = RunCli("validate --cell paper --trajectory " + csv);
  ASSERT_EQ(check.exit_code, 0) << check.output;
  // As many samples as the plan printed.
  const size_t at = plan.output.find("cycle time");
  ASSERT_NE(at, std::string::npos) << plan.output;
  const size_t open = plan.output.find('(', at);
  const std::string count = plan.output.substr(open + 1, plan.output.find(' ', open) - open - 1);
  EXPECT_NE(check.output.find("(" + count + " samples)"), std::string::npos) << count << "\n"
                                                                             << check.output;
  EXPECT_NE(check.output.find("verdict           PASS"), std::string::npos) << check.output;
}

TEST(CliTest, JsonAloneGoesToStandardOutput) {
  const Result r = RunCli("validate --cell paper --cell-toolpath table3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("{", 0), 0u) << r.output.substr(0, 200);
  EXPECT_NE(r.output.find("\"verdict\": \"pass\""), std::string::npos);
  EXPECT_EQ(r.output.find("cycle time"), std::string::npos);  // no table
}

TEST(CliTest, RegressReplaysEveryCellFixture) {
  // The committed expected files under cells/*/regress/ match what the server answers now.
  const Result r = RunCli("regress " + std::string(CELLPATH_SOURCE_DIR) + "/cells");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // Table 3 passes with one warning: the feed schedule slows two corners (feed_reduced).
  EXPECT_NE(r.output.find("ok    paper/table3 (pass, 1 events)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 differ"), std::string::npos) << r.output;
}

TEST(RegressTest, ComparisonNamesThePathAndHonoursUnitTolerances) {
  const std::string expected = R"({"summary": {"cycle_time_s": 1.5, "corners": [
      {"deviation_mm": 0.48, "waypoint": 2, "message": "a"}]}, "events": [], "verdict": "pass"})";
  EXPECT_TRUE(cellpath::client::CompareJson(expected, expected).empty());
  // Within tolerance (1e-4 mm) and a different message: the same.
  const std::string close = R"({"summary": {"cycle_time_s": 1.5000000001, "corners": [
      {"deviation_mm": 0.48005, "waypoint": 2, "message": "b"}]}, "events": [], "verdict": "pass"})";
  EXPECT_TRUE(cellpath::client::CompareJson(expected, close).empty());
  const std::string changed = R"({"summary": {"cycle_time_s": 1.5, "corners": [
      {"deviation_mm": 0.49, "waypoint": 2}]}, "events": [{"kind": "EVENT_KIND_COLLISION",
      "move": 4}], "verdict": "fail"})";
  const std::vector<std::string> d = cellpath::client::CompareJson(expected, changed);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NE(d[0].find("events[0]: unexpected {kind=\"EVENT_KIND_COLLISION\" move=4}"),
            std::string::npos)
      << d[0];
  EXPECT_NE(d[1].find("summary.corners[0].deviation_mm: expected 0.48, got 0.49"),
            std::string::npos)
      << d[1];
  EXPECT_NE(d[2].find("verdict: expected \"pass\", got \"fail\""), std::string::npos) << d[2];
  EXPECT_EQ(cellpath::client::CompareJson("{", expected).size(), 1u);
  EXPECT_EQ(cellpath::client::ToleranceFor("peak_velocity_deg_per_s"), 1e-3);
  EXPECT_EQ(cellpath::client::ToleranceFor("t_start_s"), 1e-6);
}

}  // namespace

namespace {

TEST(CliTest, PostedGcodeOfATrunnionMachineNeedsItsRotaryAxes) {
  // NX's Haas UMC-750 program speaks in the machine's B/C axes: refused, naming the first
  // rotary word, unless the axes are declared; with them it plans as its CL file does.
  const std::string nx = std::string(CELLPATH_SHARED_DIR) + "/fixtures/toolpaths/nx_clsf/";
  if (!std::filesystem::exists(nx + "PostProcessed_Variable_Axis.txt")) {
    GTEST_SKIP() << "shared fixtures absent";
  }
  const std::string gcode =
      "plan --cell paper --format gcode --toolpath " + nx + "PostProcessed_Variable_Axis.txt";
  const Result refused = RunCli(gcode);
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("PostProcessed_Variable_Axis.txt:21: 'B0.0'"), std::string::npos)
      << refused.output;
  const Result posted = RunCli(gcode + " --rotary-axes B:table:0,1,0/C:table:0,0,1");
  const Result cl =
      RunCli("plan --cell paper --toolpath " + nx + "APT_Variable_Axis.txt --format apt_cl");
  ASSERT_NE(posted.exit_code, 2) << posted.output;
  ASSERT_NE(cl.exit_code, 2) << cl.output;
  // The same moves and cycle time: within 0.5% (source lines, near-collinear corners' Eq. 17,
  // the dense curve's knots, made where a blend measures within the tolerance, and the feed
  // schedule's slow-downs differ a little with the files' rounding: 0.12% here).
  const auto moves = [](const std::string& s) {
    const size_t from = s.find("(348 waypoints");
    return from == std::string::npos ? std::string("missing")
                                     : s.substr(from, s.find(')', from) - from);
  };
  const auto cycle = [](const std::string& s) {
    const size_t from = s.find("cycle time");
    return from == std::string::npos ? -1.0 : std::atof(s.c_str() + from + 10);
  };
  EXPECT_NE(moves(posted.output), "missing") << posted.output;
  EXPECT_EQ(moves(posted.output), moves(cl.output));
  EXPECT_GT(cycle(cl.output), 0) << cl.output;
  EXPECT_NEAR(cycle(posted.output), cycle(cl.output), 5e-3 * cycle(cl.output));
  const Result bad = RunCli(gcode + " --rotary-axes D:table:0,1,0");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  // The server's options.machine.rotary_axes[0].letter, as the flag the user typed.
  EXPECT_NE(bad.output.find("--rotary-axes (rotary_axes[0].letter) must be A, B or C"),
            std::string::npos)
      << bad.output;
}

// ---------------------------------------------------------------------------------------------
// TLS, client certificates and tokens: cellpathd with --tls-cert/--tls-key (and --token-file or
// --tls-client-ca), certificates made by openssl at test time.

const std::string kToken = "cli-test-token-5b8e1f0c2d7a";

// A token file for the secure servers.
const std::string& TokenFile() {
  static const std::string path = TempFile("cellpath_cli_tokens", "# test\n" + kToken + "\n");
  return path;
}

// One cellpathd per flag set, started on first use and stopped when the tests end.
const cellpath::testing::CellpathdProcess& SecureServer(bool client_certificates) {
  static std::unique_ptr<cellpath::testing::CellpathdProcess> servers[2];
  std::unique_ptr<cellpath::testing::CellpathdProcess>& server = servers[client_certificates];
  if (server == nullptr) {
    const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
    std::vector<std::string> flags = {"--tls-cert", certificates.server_cert, "--tls-key",
                                      certificates.server_key};
    if (client_certificates) {
      flags.insert(flags.end(), {"--tls-client-ca", certificates.ca});
    } else {
      flags.insert(flags.end(), {"--token-file", TokenFile()});
    }
    server = std::make_unique<cellpath::testing::CellpathdProcess>(
        CELLPATHD, std::string(CELLPATH_SOURCE_DIR) + "/cells", flags);
  }
  return *server;
}

// `cellpath <arguments> --server <a secure server>`.
Result RunSecure(const std::string& arguments, bool client_certificates = false) {
  return RunCli(arguments + " --server " + SecureServer(client_certificates).address(), false);
}

TEST(CliSecurityTest, TlsCaAndTokenFileReachATlsServerThatWantsAToken) {
  const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
  ASSERT_TRUE(certificates.ok);
  const std::string tls = " --tls-ca " + certificates.ca;
  const Result cell = RunSecure("cells paper" + tls + " --token-file " + TokenFile());
  EXPECT_EQ(cell.exit_code, 0) << cell.output;
  EXPECT_NE(cell.output.find("kuka_kr6_r900"), std::string::npos) << cell.output;
  const Result plan = RunSecure("plan --cell paper --toolpath " + kToolpaths + "table1.csv" + tls +
                                " --token-file " + TokenFile());
  EXPECT_EQ(plan.exit_code, 0) << plan.output;
  EXPECT_NE(plan.output.find("cycle time"), std::string::npos) << plan.output;
  // The token from the environment.
  setenv("CELLPATH_TOKEN", kToken.c_str(), 1);  // popen's child inherits it
  const Result environment = RunSecure("cells paper" + tls);
  unsetenv("CELLPATH_TOKEN");
  EXPECT_EQ(environment.exit_code, 0) << environment.output;
  // The certificate names localhost too; --tls-server-name overrides the name checked.
  const Result named =
      RunSecure("cells paper" + tls + " --tls-server-name localhost --token-file " + TokenFile());
  EXPECT_EQ(named.exit_code, 0) << named.output;
}

// The TLS and token flags before the command (issue 13, item 6).
TEST(CliSecurityTest, TlsAndTokenFlagsBeforeTheCommand) {
  const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
  ASSERT_TRUE(certificates.ok);
  const std::string cli = std::string(CELLPATH_CLI);
  const Result cell = cellpath::testing::RunCommand(
      cli + " --server " + SecureServer(false).address() + " --tls-ca " + certificates.ca +
      " --token-file=" + TokenFile() + " cells paper");
  EXPECT_EQ(cell.exit_code, 0) << cell.output;
  EXPECT_NE(cell.output.find("kuka_kr6_r900"), std::string::npos) << cell.output;
  // Without the CA (before the command) the handshake fails as it does after it.
  const Result plaintext =
      cellpath::testing::RunCommand(cli + " --token-file " + TokenFile() + " --server " +
                                    SecureServer(false).address() + " cells paper");
  EXPECT_EQ(plaintext.exit_code, 2) << plaintext.output;
  EXPECT_NE(plaintext.output.find("--tls-ca FILE"), std::string::npos) << plaintext.output;
  const Result client_certificate = cellpath::testing::RunCommand(
      cli + " --tls-cert " + certificates.client_cert + " --tls-key " + certificates.client_key +
      " --tls-ca " + certificates.ca + " --server " + SecureServer(true).address() +
      " cells paper");
  EXPECT_EQ(client_certificate.exit_code, 0) << client_certificate.output;
}

TEST(CliSecurityTest, AMissingOrWrongTokenIsExitTwoSayingWhatToPass) {
  const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
  ASSERT_TRUE(certificates.ok);
  const std::string tls = " --tls-ca " + certificates.ca;
  const Result none = RunSecure("cells paper" + tls);
  EXPECT_EQ(none.exit_code, 2) << none.output;
  EXPECT_NE(none.output.find("UNAUTHENTICATED"), std::string::npos) << none.output;
  EXPECT_NE(none.output.find("--token-file FILE"), std::string::npos) << none.output;
  EXPECT_NE(none.output.find("CELLPATH_TOKEN"), std::string::npos) << none.output;
  const std::string wrong_token = "wrong-cli-token-00112233";
  const Result wrong = RunSecure("cells paper" + tls + " --token-file " +
                                 TempFile("cellpath_cli_wrong_token", wrong_token + "\n"));
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("UNAUTHENTICATED"), std::string::npos) << wrong.output;
  EXPECT_NE(wrong.output.find("--token-file"), std::string::npos) << wrong.output;
  EXPECT_EQ(wrong.output.find(wrong_token), std::string::npos) << wrong.output;
  EXPECT_EQ(wrong.output.find(kToken), std::string::npos) << wrong.output;
  // A token on the command line is refused before anything is sent.
  const Result argument = RunSecure("cells paper" + tls + " --token " + kToken);
  EXPECT_EQ(argument.exit_code, 2) << argument.output;
  EXPECT_NE(argument.output.find("--token-file"), std::string::npos) << argument.output;
}

TEST(CliSecurityTest, AFailedTlsHandshakeIsExitTwoSayingWhatToPass) {
  const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
  ASSERT_TRUE(certificates.ok);
  const std::string token = " --token-file " + TokenFile();
  // Plaintext to a TLS server.
  const Result plaintext = RunSecure("cells paper" + token);
  EXPECT_EQ(plaintext.exit_code, 2) << plaintext.output;
  EXPECT_NE(plaintext.output.find("--tls-ca FILE"), std::string::npos) << plaintext.output;
  // A CA that did not sign the server's certificate; a name it does not carry.
  const Result other_ca = RunSecure("cells paper --tls-ca " + certificates.other_ca + token);
  EXPECT_EQ(other_ca.exit_code, 2) << other_ca.output;
  EXPECT_NE(other_ca.output.find("certificate"), std::string::npos) << other_ca.output;
  EXPECT_NE(other_ca.output.find("--tls-ca FILE"), std::string::npos) << other_ca.output;
  const Result misnamed = RunSecure("cells paper --tls-ca " + certificates.ca +
                                    " --tls-server-name wrong.example" + token);
  EXPECT_EQ(misnamed.exit_code, 2) << misnamed.output;
  // TLS to the plaintext server of the other tests.
  const Result to_plaintext = RunCli("cells paper --tls-ca " + certificates.ca);
  EXPECT_EQ(to_plaintext.exit_code, 2) << to_plaintext.output;
  EXPECT_NE(to_plaintext.output.find("does not speak TLS"), std::string::npos)
      << to_plaintext.output;
  // Nothing listening stays exit 3.
  const Result nobody = RunCli("cells --server 127.0.0.1:1 --tls-ca " + certificates.ca, false);
  EXPECT_EQ(nobody.exit_code, 3) << nobody.output;
}

TEST(CliSecurityTest, TlsCertAndTlsKeyGiveTheClientCertificateAServerRequires) {
  const cellpath::testing::TestCertificates& certificates = cellpath::testing::Certificates();
  ASSERT_TRUE(certificates.ok);
  const std::string tls = " --tls-ca " + certificates.ca;
  const Result with = RunSecure("cells paper" + tls + " --tls-cert " + certificates.client_cert +
                                    " --tls-key " + certificates.client_key,
                                true);
  EXPECT_EQ(with.exit_code, 0) << with.output;
  const Result without = RunSecure("cells paper" + tls, true);
  EXPECT_EQ(without.exit_code, 2) << without.output;
  EXPECT_NE(without.output.find("--tls-cert FILE --tls-key FILE"), std::string::npos)
      << without.output;
  const Result wrong_ca =
      RunSecure("cells paper" + tls + " --tls-cert " + certificates.other_client_cert +
                    " --tls-key " + certificates.other_client_key,
                true);
  EXPECT_EQ(wrong_ca.exit_code, 2) << wrong_ca.output;
  const Result half =
      RunSecure("cells paper" + tls + " --tls-cert " + certificates.client_cert, true);
  EXPECT_EQ(half.exit_code, 2) << half.output;
  EXPECT_NE(half.output.find("--tls-cert needs --tls-key"), std::string::npos) << half.output;
}

}  // namespace
