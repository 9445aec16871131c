// libFuzzer target: cell.yaml → Cell, LoadCell (core/cell/cell.h). LoadCell reads a folder, so
// each input is written as the cell.yaml of a temporary cell folder. That folder offers what
// the cells of cells/ name (their URDFs, toolpaths and OctoMap, ../../meshes and ../paper,
// through symbolic links), so their cell.yaml files are seeds that load. A loaded cell must be
// all SI and in range: a valid robot model (CheckRobotModel), rigid placements, absolute file
// paths, positive motion settings and sizes, non-negative thresholds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/cell/cell.h"
#include "fuzz/fuzz_check.h"

namespace {

namespace fs = std::filesystem;
using cellpath::fuzz::IsRigid;
using cellpath::fuzz::Positive;

bool NonNegative(double value) { return value >= 0 && std::isfinite(value); }
bool Absolute(const std::string& path) { return fs::path(path).is_absolute(); }

// <tmp>/cells/fuzz, with <tmp>/meshes and <tmp>/cells/{paper,deburring,violations} linked to
// the source tree and fuzz/{robot,toolpaths,environment} holding links to their files.
fs::path MakeCellFolder() {
  const fs::path source = CELLPATH_SOURCE_DIR;
  std::string pattern = (fs::temp_directory_path() / "cellpath_fuzz_cell_XXXXXX").string();
  FUZZ_CHECK(::mkdtemp(pattern.data()) != nullptr);
  const fs::path root = pattern;
  fs::create_directories(root / "cells" / "fuzz");
  fs::create_directory_symlink(source / "meshes", root / "meshes");
  for (const fs::directory_entry& cell : fs::directory_iterator(source / "cells")) {
    if (!cell.is_directory()) continue;
    fs::create_directory_symlink(cell.path(), root / "cells" / cell.path().filename());
    for (const char* sub : {"robot", "toolpaths", "environment"}) {
      if (!fs::is_directory(cell.path() / sub)) continue;
      fs::create_directories(root / "cells" / "fuzz" / sub);
      for (const fs::directory_entry& file : fs::directory_iterator(cell.path() / sub)) {
        std::error_code ignored;  // a name two cells share links to the first
        fs::create_symlink(file.path(), root / "cells" / "fuzz" / sub / file.path().filename(),
                           ignored);
      }
    }
  }
  static const fs::path remove_at_exit = root;
  std::atexit([] { fs::remove_all(remove_at_exit); });
  return root / "cells" / "fuzz";
}

void CheckCell(const cellpath::core::Cell& cell, const fs::path& folder) {
  using cellpath::core::FixtureShape;
  FUZZ_CHECK(cell.directory == folder.string());
  FUZZ_CHECK(Absolute(cell.urdf));
  cellpath::fuzz::CheckRobotModel(cell.robot);
  FUZZ_CHECK(IsRigid(cell.X_WB) && IsRigid(cell.tool.X_FT));
  for (const cellpath::core::ToolPart& part : cell.tool.parts) {
    FUZZ_CHECK(Absolute(part.mesh) && Positive(part.length_unit) && IsRigid(part.X_FP));
  }
  if (!cell.workpiece.name.empty()) {
    const cellpath::core::Workpiece& w = cell.workpiece;
    FUZZ_CHECK(IsRigid(w.X_WP) && Positive(w.length_unit));
    FUZZ_CHECK(w.shape != FixtureShape::kMesh || Absolute(w.mesh));
    FUZZ_CHECK(w.shape != FixtureShape::kBox ||
               (Positive(w.size.x()) && Positive(w.size.y()) && Positive(w.size.z())));
    FUZZ_CHECK(w.shape != FixtureShape::kCylinder || (Positive(w.radius) && Positive(w.length)));
    FUZZ_CHECK(w.shape != FixtureShape::kSphere || Positive(w.radius));
  }
  for (const cellpath::core::Fixture& fixture : cell.fixtures) {
    FUZZ_CHECK(IsRigid(fixture.X_WF));
    switch (fixture.shape) {
      case FixtureShape::kMesh:
        FUZZ_CHECK(Absolute(fixture.mesh) && Positive(fixture.length_unit));
        break;
      case FixtureShape::kBox:
        FUZZ_CHECK(Positive(fixture.size.x()) && Positive(fixture.size.y()) &&
                   Positive(fixture.size.z()));
        break;
      case FixtureShape::kCylinder:
        FUZZ_CHECK(Positive(fixture.radius) && Positive(fixture.length));
        break;
      case FixtureShape::kSphere:
        FUZZ_CHECK(Positive(fixture.radius));
        break;
    }
  }
  FUZZ_CHECK(cell.environment.octomap.empty() || Absolute(cell.environment.octomap));
  FUZZ_CHECK(IsRigid(cell.environment.X_WO));
  const cellpath::core::ValidationSettings& v = cell.validation;
  for (double value : {v.wrist_singularity, v.shoulder_singularity, v.elbow_singularity,
                       v.min_singular_value, v.position_margin, v.clearance}) {
    FUZZ_CHECK(NonNegative(value));
  }
  for (double margin : v.joint_position_margins) FUZZ_CHECK(NonNegative(margin));
  const cellpath::core::MotionOptions& m = cell.motion;
  for (double value :
       {m.feed, m.tolerance, m.angular_tolerance, m.angular_feed, m.path_acceleration, m.path_jerk,
        m.angular_acceleration, m.angular_jerk, m.period}) {
    FUZZ_CHECK(Positive(value));
  }
  for (const cellpath::core::CellToolpath& toolpath : cell.toolpaths) {
    FUZZ_CHECK(!toolpath.name.empty() && Absolute(toolpath.file));
  }
  for (const auto& [name, folder_path] : cell.packages) FUZZ_CHECK(Absolute(folder_path));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path folder = MakeCellFolder();
  {
    std::ofstream out(folder / "cell.yaml", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    FUZZ_CHECK(out.good());
  }
  absl::StatusOr<cellpath::core::Cell> cell = cellpath::core::LoadCell(folder.string());
  cellpath::fuzz::CheckOutcome(cell.status());
  if (!cell.ok()) return 0;
  CheckCell(*cell, folder);
  return 0;
}
