// Issue 13, item 3: a cell without acceleration or jerk limits is an explicit warning in
// GetCell, the CLI and every report (text, JSON, HTML), once per cell naming every joint and
// the values used; validation.require_limits refuses such a cell. The `cellpath` binary
// against a real cellpathd on loopback serving cells written for the test.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include "tests/common/cellpathd_process.h"
#include "tests/common/cli_run.h"

namespace {

namespace fs = std::filesystem;
using Result = cellpath::testing::CliResult;

const std::string kSource = CELLPATH_SOURCE_DIR;

// A cell with the paper cell's robot, tool and Table 1 toolpath and no robot.joints block
// (`extra` is appended to cell.yaml).
std::string CellText(const std::string& name, const std::string& extra) {
  return "name: " + name + "\nrobot:\n  urdf: " + kSource +
         "/cells/paper/robot/kr6_r900.urdf\n  packages: {cellpath_meshes: " + kSource +
         "/meshes}\n  base_link: base_link\n  flange_link: tool0\n"
         "tool:\n  name: spindle\n  tcp: {xyz_mm: [0, 0, 200], rpy_deg: [180, 0, 0]}\n"
         "  parts:\n"
         "    - {name: holder, mesh: package://cellpath_meshes/tools/spindle_holder.stl, "
         "role: holder}\n"
         "workpiece: {name: stock, box: {size_mm: [120, 80, 40]}, placement: {xyz_mm: [577, 26, "
         "675]}}\n"
         "toolpaths:\n  - {name: table1, file: " +
         kSource + "/cells/paper/toolpaths/table1.csv}\n" + extra;
}

// A cells root with "silent" (no joint limits), "strict" (the same with
// validation.require_limits) and "given" (every limit, none estimated), and a cellpathd
// serving it, for every test of this file.
class WarningCells {
 public:
  WarningCells() {
    root_ = fs::temp_directory_path() / ("cellpath_cli_warning_cells_" + std::to_string(getpid()));
    fs::remove_all(root_);
    std::string limits = "  joints:\n";
    for (int i = 1; i <= 6; ++i) {
      limits += "    joint_a" + std::to_string(i) +
                ": {acceleration_deg_per_s2: 3000, jerk_deg_per_s3: 150000}\n";
    }
    std::string given = CellText("given", "");
    given.insert(given.find("tool:\n"), limits);
    for (const auto& [name, text] :
         {std::pair<std::string, std::string>{"silent", CellText("silent", "")},
          {"strict", CellText("strict", "validation: {require_limits: true}\n")},
          {"given", given}}) {
      fs::create_directories(root_ / name);
      std::ofstream(root_ / name / "cell.yaml") << text;
    }
    server_ = std::make_unique<cellpath::testing::CellpathdProcess>(CELLPATHD, root_.string());
  }
  ~WarningCells() {
    server_.reset();
    fs::remove_all(root_);
  }
  std::string address() const { return server_->address(); }
  fs::path root() const { return root_; }

 private:
  fs::path root_;
  std::unique_ptr<cellpath::testing::CellpathdProcess> server_;
};

// Started with the tests, stopped (the server killed, the folder removed) when they end.
class WarningCellsEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { cells_ = std::make_unique<WarningCells>(); }
  void TearDown() override { cells_.reset(); }
  static const WarningCells& cells() { return *cells_; }

 private:
  static inline std::unique_ptr<WarningCells> cells_;
};
const auto* const kWarningCellsEnvironment =
    ::testing::AddGlobalTestEnvironment(new WarningCellsEnvironment);

const WarningCells& Cells() { return WarningCellsEnvironment::cells(); }

Result RunCli(const std::string& arguments) {
  return cellpath::testing::RunCommand(std::string(CELLPATH_CLI) + " " + arguments + " --server " +
                                       Cells().address());
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

size_t Count(const std::string& text, const std::string& part) {
  size_t n = 0;
  for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

constexpr char kJoints[] =
    "no acceleration_deg_per_s2 for joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6 "
    "and no jerk_deg_per_s3 for joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6";
constexpr char kValues[] = "573 deg/s^2 (10 rad/s^2) and 5730 deg/s^3 (100 rad/s^3)";

TEST(CliCellWarningsTest, CellsShowsTheWarningInTextAndJson) {
  const Result text = RunCli("cells silent");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(
      text.output.find("warning: default joint limits: robot.joints gives " + std::string(kJoints)),
      std::string::npos)
      << text.output;
  EXPECT_NE(text.output.find(kValues), std::string::npos) << text.output;
  EXPECT_EQ(Count(text.output, "warning:"), 1u) << text.output;
  EXPECT_NE(text.output.find("box 120 x 80 x 40 mm"), std::string::npos) << text.output;
  const Result json = RunCli("cells silent --json");
  ASSERT_EQ(json.exit_code, 0) << json.output;
  EXPECT_NE(json.output.find("\"warnings\": [\n   \"default joint limits: robot.joints gives " +
                             std::string(kJoints)),
            std::string::npos)
      << json.output;
  EXPECT_NE(json.output.find("\"shape\": \"FIXTURE_SHAPE_BOX\""), std::string::npos) << json.output;
  // Every limit given: no warning, none in the JSON.
  const Result given = RunCli("cells given --json");
  ASSERT_EQ(given.exit_code, 0) << given.output;
  EXPECT_NE(given.output.find("\"warnings\": []"), std::string::npos) << given.output;
  const Result given_text = RunCli("cells given");
  ASSERT_EQ(given_text.exit_code, 0) << given_text.output;
  EXPECT_EQ(given_text.output.find("warning"), std::string::npos) << given_text.output;
}

TEST(CliCellWarningsTest, RequireLimitsRefusesTheCellNamingJointsAndKeys) {
  const Result r = RunCli("cells strict");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("validation.require_limits is set, but robot.joints gives " +
                          std::string(kJoints)),
            std::string::npos)
      << r.output;
  const Result plan = RunCli("plan --cell strict --cell-toolpath table1");
  EXPECT_EQ(plan.exit_code, 2) << plan.output;
  EXPECT_NE(plan.output.find("validation.require_limits"), std::string::npos) << plan.output;
}

// Once per report, whatever the number of samples: plan and validate text, JSON and HTML.
TEST(CliCellWarningsTest, EveryReportSaysItOnce) {
  const fs::path temp = fs::temp_directory_path();
  const std::string pid = std::to_string(getpid());
  const fs::path json = temp / ("cellpath_warning_plan_" + pid + ".json");
  const fs::path html = temp / ("cellpath_warning_plan_" + pid + ".html");
  const fs::path csv = temp / ("cellpath_warning_plan_" + pid + ".csv");
  const Result plan = RunCli("plan --cell silent --cell-toolpath table1 --json " + json.string() +
                             " --plot " + html.string() + " --out " + csv.string());
  ASSERT_EQ(plan.exit_code, 0) << plan.output;
  EXPECT_EQ(Count(plan.output, "warning: cell: default joint limits: robot.joints gives " +
                                   std::string(kJoints)),
            1u)
      << plan.output;
  const std::string plan_json = ReadFile(json);
  EXPECT_EQ(Count(plan_json, kJoints), 1u) << plan_json;
  EXPECT_NE(plan_json.find("\"warning\": true"), std::string::npos) << plan_json;
  const std::string page = ReadFile(html);
  EXPECT_EQ(Count(page, "<p class=\"warning\">warning: cell: default joint limits"), 1u);
  EXPECT_NE(page.find(kJoints), std::string::npos);

  const Result validate = RunCli("validate --cell silent --cell-toolpath table1 --json");
  ASSERT_LE(validate.exit_code, 1) << validate.output;
  EXPECT_EQ(Count(validate.output, kJoints), 1u) << validate.output;
  const Result validate_text = RunCli("validate --cell silent --cell-toolpath table1");
  ASSERT_LE(validate_text.exit_code, 1) << validate_text.output;
  EXPECT_EQ(Count(validate_text.output, "warning: cell: default joint limits"), 1u)
      << validate_text.output;

  // A trajectory validated without a plan: the response carries the cell's warnings.
  const Result trajectory = RunCli("validate --cell silent --trajectory " + csv.string());
  ASSERT_LE(trajectory.exit_code, 1) << trajectory.output;
  EXPECT_EQ(Count(trajectory.output, "warning: cell: default joint limits: robot.joints gives " +
                                         std::string(kJoints)),
            1u)
      << trajectory.output;
  const Result trajectory_json =
      RunCli("validate --cell silent --trajectory " + csv.string() + " --json");
  ASSERT_LE(trajectory_json.exit_code, 1) << trajectory_json.output;
  EXPECT_NE(trajectory_json.output.find("\"cell_warnings\": [\n    \"default joint limits"),
            std::string::npos)
      << trajectory_json.output;

  // The cell with every limit given says nothing of the kind.
  const Result given = RunCli("validate --cell given --cell-toolpath table1 --json");
  ASSERT_LE(given.exit_code, 1) << given.output;
  EXPECT_EQ(given.output.find("joint limits"), std::string::npos) << given.output;
  const Result given_trajectory = RunCli("validate --cell given --trajectory " + csv.string());
  EXPECT_EQ(given_trajectory.output.find("warning: cell"), std::string::npos)
      << given_trajectory.output;
  fs::remove(json);
  fs::remove(html);
  fs::remove(csv);
}

}  // namespace
