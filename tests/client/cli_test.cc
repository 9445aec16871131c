// End-to-end tests of the `cellpath` binary: real process, real cell, real files.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace {

struct Result {
  int exit_code = -1;
  std::string output;
};

Result RunCli(const std::string& arguments) {
  const std::string command = std::string(CELLPATH_CLI) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  Result r;
  if (pipe == nullptr) return r;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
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
      {"plan --cell /nonexistent --toolpath " + malformed, "nonexistent"},
      {"plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed -5",
       "--feed must be > 0"},
      {"plan --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --period x",
       "--period must be a number"},
      {"plan --cell " + kCell, "--toolpath is required"},
      {"frobnicate", "unknown command"},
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
  EXPECT_NE(text.str().find("\"min_clearance_mm\""), std::string::npos);
}

TEST(CliTest, ValidateTooFastIsAViolation) {
  const Result r =
      RunCli("validate --cell " + kCell + " --toolpath " + kToolpaths + "table3.csv --feed 3000");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("verdict           FAIL"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos);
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
  auto before = [](const std::string& s) { return s.substr(0, s.find("straight sections")); };
  auto joints = [](const std::string& s) {
    const size_t from = s.find("joint  peak");
    return s.substr(from, s.find("note:") - from);
  };
  EXPECT_EQ(before(base.output), before(work.output));
  EXPECT_EQ(joints(base.output), joints(work.output));
}

}  // namespace
