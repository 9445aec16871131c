#pragma once
/// A robot cell loaded from `<directory>/cell.yaml`: the robot (URDF) and its placement, the
/// joint limits the URDF lacks, the tool (TCP and part meshes), the planner defaults and the
/// cell's toolpaths. Loaded once, read-only afterwards. Units are converted here, once:
/// mm → m, deg → rad; everything in a Cell is SI.
///
/// cell.yaml (units in the key names; `?` marks optional keys):
/// ```
/// name: paper
/// description?: text
/// robot:
///   urdf: robot/kr6_r900.urdf          # relative to the cell folder, absolute, or package://
///   packages?: {cellpath_meshes: ../../meshes}   # package name → folder (relative or absolute)
///   base_link?: base_link              # default: the URDF root
///   flange_link?: tool0                # default: the leaf after the 6th revolute joint
///   placement?: {xyz_mm?: [0, 0, 0], rpy_deg?: [0, 0, 0]}   # X_WB, default identity
///   joints?:                           # per URDF joint name, each key optional
///     joint_a1: {acceleration_deg_per_s2: 1400, jerk_deg_per_s3: 14000}
/// tool?:                               # absent: no tool (Tool::name empty, X_FT identity)
///   name: spindle
///   tcp: {xyz_mm?: [0, 0, 200], rpy_deg?: [180, 0, 0]}      # X_FT on the flange
///   parts?: [{name: holder, mesh: package://cellpath_meshes/tools/h.stl, role: holder}]
/// motion?: {feed_mm_per_s?, tolerance_mm?, angular_tolerance_deg?, angular_feed_deg_per_s?,
///           path_acceleration_mm_per_s2?, path_jerk_mm_per_s3?,
///           angular_acceleration_deg_per_s2?, angular_jerk_deg_per_s3?, period_s?}   # all > 0
/// toolpaths?: [{name: table3, file: toolpaths/table3.csv, description?: text}]
/// ```
/// rpy_deg is URDF roll-pitch-yaw, R = Rz(yaw)·Ry(pitch)·Rx(roll). Tool part meshes are in
/// the flange frame, in metres. Unset motion keys keep the MotionOptions defaults, unset
/// joint keys the RobotModelOptions defaults.

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/pose.h"
#include "core/motion/motion_options.h"
#include "core/robot/robot_model.h"

namespace cellpath::core {

/// What a tool part may touch: the cutter may touch the workpiece, the holder may not.
enum class ToolPartRole { kHolder, kCutter };

struct ToolPart {
  std::string name;
  std::string mesh;  ///< absolute path of the mesh file (metres, flange frame)
  ToolPartRole role = ToolPartRole::kHolder;
};

struct Tool {
  std::string name;                        ///< empty: the cell has no tool
  Isometry3 X_FT = Isometry3::Identity();  ///< TCP in the flange frame; z_T = tool axis
  std::vector<ToolPart> parts;
};

struct CellToolpath {
  std::string name;
  std::string file;  ///< absolute path
  std::string description;
};

struct Cell {
  std::string name;
  std::string directory;  ///< absolute path of the cell folder
  std::string description;
  std::string urdf;                        ///< absolute path of the robot's URDF file
  RobotModel robot;                        ///< dynamic limits of the cell applied
  Isometry3 X_WB = Isometry3::Identity();  ///< robot base in the world
  Tool tool;
  MotionOptions motion;  ///< the cell's planner defaults
  std::vector<CellToolpath> toolpaths;
  std::map<std::string, std::string> packages;  ///< package name → absolute folder
};

/// Largest cell.yaml accepted [bytes].
inline constexpr std::size_t kMaxCellFileBytes = std::size_t{1} << 20;

/// Loads `<directory>/cell.yaml` and the robot URDF it names, and checks that every file it
/// names exists. Messages name the file, the line and the key, e.g.
/// `cell.yaml:12: motion.feed_mm_per_s must be > 0, got 0`.
/// @returns NotFoundError for a missing folder, cell.yaml, URDF, package folder, mesh or
///          toolpath file; InvalidArgumentError for bad YAML, unknown or missing keys, wrong
///          types, non-finite or non-positive values, joint names not in the URDF, duplicate
///          names, and the robot loader's errors (with their own code) for a bad URDF;
///          ResourceExhaustedError above kMaxCellFileBytes.
absl::StatusOr<Cell> LoadCell(const std::string& directory);

/// Resolves a URI as cell files use them: `package://<name>/<path>` through Cell::packages,
/// `file:///abs/path`, an absolute path, or a path relative to Cell::directory. The file need
/// not exist.
/// @returns the absolute, normalized path; InvalidArgumentError for an empty URI, a malformed
///          package URI or another scheme; NotFoundError for an unknown package.
absl::StatusOr<std::string> ResolveUri(const Cell& cell, const std::string& uri);

}  // namespace cellpath::core
