#pragma once
// The toolpaths of the feed schedule's acceptance table and tests: the paper's tables at
// their feeds and at 200 and 400 mm/s, a 0.25 mm-chord arc and a 0.1 mm-chord helix whose
// tool axis turns, a reversal, a re-orientation in place, the deburring cell's programs, the
// 10,000-move dense zig-zag and real NX CL files from ../shared/fixtures (when present).

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "bench/dense_path.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::bench {

inline constexpr double kCaseDeg = std::numbers::pi / 180.0;

/// A loaded cell with its solver.
struct CaseCell {
  std::unique_ptr<core::Cell> cell;
  std::unique_ptr<core::IkSolver> ik;
  core::PlanContext context;  ///< X_BP: the cell's workpiece frame in the base frame
};

/// Loads `directory` (nullptr-cell on failure). `half_limits`: a copy of the cell with half
/// its joints' acceleration and jerk limits (the cell.yaml rewritten into a temporary
/// folder next to the original's files).
inline std::unique_ptr<CaseCell> LoadCaseCell(const std::string& directory, bool half_limits) {
  std::string dir = directory;
  if (half_limits) {
    namespace fs = std::filesystem;
    const fs::path tmp =
        fs::temp_directory_path() / ("cellpath_half_" + fs::path(dir).filename().string());
    fs::create_directories(tmp);
    std::ifstream in(dir + "/cell.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    // `key: number` → half the number (no std::regex: GCC 12 warns inside it at -O1).
    const auto halve = [&](const std::string& key) {
      std::string out;
      size_t at = 0;
      for (size_t found; (found = yaml.find(key + ":", at)) != std::string::npos;) {
        size_t begin = found + key.size() + 1;
        while (begin < yaml.size() && yaml[begin] == ' ') ++begin;
        size_t end = begin;
        while (end < yaml.size() &&
               (std::isdigit(static_cast<unsigned char>(yaml[end])) != 0 || yaml[end] == '.')) {
          ++end;
        }
        out += yaml.substr(at, found - at);
        out += key + ": " + std::to_string(0.5 * std::stod(yaml.substr(begin, end - begin)));
        at = end;
      }
      yaml = out + yaml.substr(at);
    };
    // Replaces every `from` by `to`.
    const auto replace = [&](const std::string& from, const std::string& to) {
      std::string out;
      size_t at = 0;
      for (size_t found; (found = yaml.find(from, at)) != std::string::npos;
           at = found + from.size()) {
        out += yaml.substr(at, found - at) + to;
      }
      yaml = out + yaml.substr(at);
    };
    halve("acceleration_deg_per_s2");
    halve("jerk_deg_per_s3");
    // Relative paths resolve against the original folder.
    replace("urdf: ", "urdf: " + dir + "/");
    replace(": ../", ": " + dir + "/../");
    replace("file: toolpaths/", "file: " + dir + "/toolpaths/");
    std::ofstream(tmp / "cell.yaml") << yaml;
    dir = tmp.string();
  }
  absl::StatusOr<core::Cell> cell = core::LoadCell(dir);
  if (!cell.ok()) {
    std::fprintf(stderr, "%s: %s\n", dir.c_str(), std::string(cell.status().message()).c_str());
    return nullptr;
  }
  auto c = std::make_unique<CaseCell>();
  c->cell = std::make_unique<core::Cell>(std::move(*cell));
  c->ik = core::MakeIkSolver(c->cell->robot);
  c->context.robot = &c->cell->robot;
  c->context.ik = c->ik.get();
  c->context.X_FT = c->cell->tool.X_FT;
  c->context.X_BP = c->cell->X_WB.inverse() * c->cell->workpiece.X_WP;
  return c;
}

struct MotionCase {
  std::string name;
  const CaseCell* cell = nullptr;
  core::Toolpath toolpath;
  core::MotionOptions options;
  core::Isometry3 X_BP = core::Isometry3::Identity();
};

inline core::Waypoint CaseWaypoint(double x, double y, double z, double a, double b, double g) {
  core::Waypoint w;
  w.p = core::Vector3(x, y, z) * 1e-3;
  w.R = core::RotationFromPaperAngles(a * kCaseDeg, b * kCaseDeg, g * kCaseDeg);
  w.gamma = g * kCaseDeg;
  return w;
}

inline core::MotionOptions CaseOptions(const CaseCell& cell, const core::Toolpath& t) {
  core::MotionOptions o = cell.cell->motion;
  if (t.tolerance) o.tolerance = *t.tolerance;
  if (t.angular_tolerance) o.angular_tolerance = *t.angular_tolerance;
  if (t.feed) o.feed = *t.feed;
  if (t.as_programmed) o.as_programmed = *t.as_programmed;
  return o;
}

/// Every case, on `paper` (cells/paper) and `deburring` (cells/deburring; may be null).
inline std::vector<MotionCase> AcceptanceCases(const std::string& source, const std::string& shared,
                                               const CaseCell& paper, const CaseCell* deburring) {
  std::vector<MotionCase> cases;
  const auto add = [&](std::string name, const CaseCell& cell, core::Toolpath t,
                       std::optional<double> feed_mm_per_s, bool workpiece_frame) {
    MotionCase c;
    c.name = std::move(name);
    c.cell = &cell;
    c.options = CaseOptions(cell, t);
    if (feed_mm_per_s) c.options.feed_override = *feed_mm_per_s * 1e-3;
    c.X_BP = workpiece_frame ? cell.context.X_BP : core::Isometry3::Identity();
    c.toolpath = std::move(t);
    cases.push_back(std::move(c));
  };
  for (const char* table : {"table1", "table2a", "table2b", "table3"}) {
    absl::StatusOr<core::Toolpath> t = core::ReadToolpath(
        source + "/cells/paper/toolpaths/" + table + ".csv", core::ToolpathFormat::kPoseCsv);
    if (!t.ok()) continue;
    add(table, paper, *t, std::nullopt, t->frame == "workpiece");
    add(std::string(table) + " @200", paper, *t, 200.0, t->frame == "workpiece");
    add(std::string(table) + " @400", paper, *t, 400.0, t->frame == "workpiece");
  }
  // A half circle of R 20 mm in 0.25 mm chords, the tool axis fixed.
  {
    core::Toolpath t;
    t.source = "arc";
    const double R = 20, chord = 0.25;
    const int n = static_cast<int>(std::ceil(std::numbers::pi * R / chord));
    for (int i = 0; i <= n; ++i) {
      const double th = std::numbers::pi * i / n;
      t.waypoints.push_back(
          CaseWaypoint(577 + R * std::cos(th), 26 + R * std::sin(th) - 10, 704, 5, -30, 10));
    }
    for (double f : {50.0, 150.0, 300.0}) add(absl::StrCat("arc 0.25mm @", f), paper, t, f, false);
  }
  // A helix of R 15 mm, 1 mm per turn, two turns in 0.1 mm chords; the tool axis wobbles 8°.
  {
    core::Toolpath t;
    t.source = "helix";
    const double R = 15, chord = 0.1;
    const int n = static_cast<int>(std::ceil(2 * 2 * std::numbers::pi * R / chord));
    for (int i = 0; i <= n; ++i) {
      const double th = 2 * 2 * std::numbers::pi * i / n;
      t.waypoints.push_back(CaseWaypoint(577 + R * std::cos(th), 26 + R * std::sin(th),
                                         704 + th / (2 * std::numbers::pi), 5 + 8 * std::sin(th),
                                         -30 + 8 * std::cos(th), 10));
    }
    for (double f : {50.0, 150.0, 300.0}) add(absl::StrCat("helix 0.1mm @", f), paper, t, f, false);
  }
  // A 180° reversal and a re-orientation in place at 80 mm/s.
  {
    core::Toolpath t;
    t.source = "reversal";
    t.waypoints = {CaseWaypoint(560, 26, 704, 5, -30, 10), CaseWaypoint(590, 26, 704, 5, -30, 10),
                   CaseWaypoint(560, 26, 704, 5, -30, 10)};
    add("reversal @80", paper, t, 80.0, false);
    core::Toolpath r;
    r.source = "reorientation";
    r.waypoints = {CaseWaypoint(560, 26, 704, 5, -30, 10), CaseWaypoint(577, 26, 704, 5, -30, 10),
                   CaseWaypoint(577, 26, 704, -10, -10, 40),
                   CaseWaypoint(594, 26, 704, -10, -10, 40)};
    add("reorientation @80", paper, r, 80.0, false);
  }
  if (deburring != nullptr) {
    for (const char* file : {"rim_chamfer.csv", "rim_chamfer.nc", "rim_chamfer.cls"}) {
      const std::string path = source + "/cells/deburring/toolpaths/" + file;
      absl::StatusOr<core::ToolpathFormat> format = core::ToolpathFormatFromPath(path);
      if (!format.ok()) continue;
      absl::StatusOr<core::Toolpath> t = core::ReadToolpath(path, *format);
      if (!t.ok()) {
        std::fprintf(stderr, "%s: %s\n", file, std::string(t.status().message()).c_str());
        continue;
      }
      add(std::string("deburring ") + file, *deburring, *t, std::nullopt, t->frame == "workpiece");
    }
  }
  // The dense zig-zag of the benchmarks.
  for (auto [chord, feed] : {std::pair{1.0, 100.0}, std::pair{2.0, 50.0}}) {
    core::Toolpath t;
    t.source = "dense";
    for (int i = 0; i <= 10000; ++i) {
      const DensePose p = DensePathPose(i, 10000, chord);
      core::Waypoint w = CaseWaypoint(p.x_mm, p.y_mm, p.z_mm, p.alpha_deg, p.beta_deg, p.gamma_deg);
      w.source_line = i + 1;
      t.waypoints.push_back(w);
    }
    t.feed = feed * 1e-3;
    t.tolerance = 0.05e-3;
    add(absl::StrCat("zigzag 10k ", chord, "mm @", feed), paper, t, std::nullopt, false);
  }
  // Real CAM output: NX CL data (inches, 5-axis), in the paper cell's workpiece frame.
  const std::string nx = shared + "/fixtures/toolpaths/nx_clsf/";
  for (const char* file : {"APT_Variable_Axis.txt", "APT_Zig_Zag_Smoothed.txt"}) {
    if (!std::filesystem::exists(nx + file)) continue;
    absl::StatusOr<core::Toolpath> t = core::ReadToolpath(nx + file, core::ToolpathFormat::kAptCl);
    if (!t.ok()) {
      std::fprintf(stderr, "%s: %s\n", file, std::string(t.status().message()).c_str());
      continue;
    }
    add(std::string("NX ") + file, paper, *t, std::nullopt, t->frame == "workpiece");
  }
  return cases;
}

}  // namespace cellpath::bench
