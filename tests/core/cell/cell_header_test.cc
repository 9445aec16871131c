// ReadCellHeader reads the part of cell.yaml a listing needs (name, description, the robot's
// URDF) without parsing the rest, and must give what a parse of the whole file gives: for
// the repository's cells, for block scalars, flow style, anchors and keys in any order, with
// errors naming the line of the file.

#include "core/cell/cell_header.h"

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;
const std::string kCells = std::string(CELLPATH_SOURCE_DIR) + "/cells";

class Folder {
 public:
  Folder() {
    std::mt19937 random(12);
    path_ = fs::temp_directory_path() /
            ("cellpath_header_test_" + std::to_string(random()) + std::to_string(::getpid()));
    fs::create_directories(path_ / "robot");
    fs::copy_file(kCells + "/paper/robot/kr6_r900.urdf", path_ / "robot" / "kr6_r900.urdf");
  }
  ~Folder() {
    std::error_code error;
    fs::remove_all(path_, error);
  }
  std::string Write(const std::string& yaml) const {
    std::ofstream(path_ / "cell.yaml") << yaml;
    return path_.string();
  }

 private:
  fs::path path_;
};

TEST(CellHeaderTest, TheRepositoryCellsReadAsAWholeParseReadsThem) {
  for (const char* id : {"paper", "deburring", "violations"}) {
    const std::string directory = kCells + "/" + id;
    const absl::StatusOr<CellHeader> header = ReadCellHeader(directory);
    ASSERT_TRUE(header.ok()) << id << ": " << header.status();
    const YAML::Node whole = YAML::LoadFile(directory + "/cell.yaml");
    EXPECT_EQ(header->name, whole["name"].as<std::string>()) << id;
    EXPECT_EQ(header->description, whole["description"].as<std::string>()) << id;
    EXPECT_FALSE(header->robot_name.empty()) << id;
  }
  EXPECT_NE(ReadCellHeader(kCells + "/paper")->robot_name,
            ReadCellHeader(kCells + "/deburring")->robot_name);
  EXPECT_EQ(ReadCellHeader(kCells + "/paper")->robot_name,
            ReadCellHeader(kCells + "/violations")->robot_name);
}

TEST(CellHeaderTest, BlockScalarsFlowStyleAnchorsAndKeyOrderReadAsAWhole) {
  Folder folder;
  const std::string paper_robot = ReadCellHeader(kCells + "/paper")->robot_name;
  struct Case {
    const char* yaml;
    const char* name;
    const char* description;
    bool robot;
  };
  for (const Case& c : {
           // Keys after long blocks, a literal block scalar with a deeper line and a comment,
           // urdf after the joints, packages as a nested map.
           Case{"# comment\ntool:\n  name: t\n  parts:\n  - {name: a}\n  - {name: b}\nrobot:\n"
                "  joints:\n    j1: {acceleration_deg_per_s2: 1}\n  # urdf below\n"
                "  urdf: package://m/robot/kr6_r900.urdf\n  packages:\n    m: .\n"
                "description: |\n  line one\n    deeper\n\n  # not a comment\nname: late\n",
                "late", "line one\n  deeper\n\n# not a comment\n", true},
           // Flow style: parsed whole.
           Case{"{name: flow, description: d, robot: {urdf: robot/kr6_r900.urdf}}\n", "flow", "d",
                true},
           // robot given in flow style on its line.
           Case{"name: n\nrobot: {urdf: robot/kr6_r900.urdf, base_link: b}\n", "n", "", true},
           // An anchor: parsed whole, the alias resolved.
           Case{"defaults: &d robot/kr6_r900.urdf\nname: anchored\nrobot:\n  urdf: *d\n",
                "anchored", "", true},
           // A block sequence at its key's indent, then the name.
           Case{"toolpaths:\n- a\n- b\nname: seq\n", "seq", "", false},
           // No robot at all, a quoted name.
           Case{"name: \"quoted: yes\"\ndescription: >-\n  folded\n  text\n", "quoted: yes",
                "folded text", false},
       }) {
    const absl::StatusOr<CellHeader> header = ReadCellHeader(folder.Write(c.yaml));
    ASSERT_TRUE(header.ok()) << c.yaml << "\n" << header.status();
    EXPECT_EQ(header->name, c.name) << c.yaml;
    EXPECT_EQ(header->description, c.description) << c.yaml;
    EXPECT_EQ(header->robot_name, c.robot ? paper_robot : "") << c.yaml;
  }
}

TEST(CellHeaderTest, ErrorsNameTheLineOfTheFile) {
  Folder folder;
  absl::StatusOr<CellHeader> header =
      ReadCellHeader(folder.Write("# one\n# two\ntool:\n  name: t\n\nname: [a, b]\n"));
  EXPECT_EQ(header.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(header.status().message().find("cell.yaml:6: name must be a string"), std::string::npos)
      << header.status();
  header = ReadCellHeader(
      folder.Write("tool:\n  name: t\nrobot:\n  base_link: b\n  urdf: [unclosed\nname: x\n"));
  EXPECT_EQ(header.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(header.status().message().find("cell.yaml:"), std::string::npos) << header.status();
  EXPECT_EQ(header.status().message().find("cell.yaml:1:"), std::string::npos)
      << header.status();  // a line of the file, not of the part that was parsed
}

}  // namespace
}  // namespace cellpath::core
