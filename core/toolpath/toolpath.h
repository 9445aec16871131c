#pragma once
/// The toolpath handed to the planner: tool poses with feeds, each keeping the source line
/// it came from. SI units (m, rad, m/s), whatever the file spoke.

#include <optional>
#include <string>
#include <vector>

#include "core/geometry/pose.h"

namespace cellpath::core {

/// One commanded tool pose: the tip position and the TCP orientation, whose z axis is the
/// tool axis O (cutter tip → spindle). Frame: as Toolpath::frame says.
struct Waypoint {
  Vector3 p = Vector3::Zero();      ///< tip position [m]
  Matrix3 R = Matrix3::Identity();  ///< TCP orientation; R·e_z = tool axis O
  /// Spin about the tool axis as the paper's γ [rad] when the source gave one (pose vectors);
  /// used to keep a spin of more than half a turn as the user wrote it.
  std::optional<double> gamma;
  /// Feed of the move that arrives at this waypoint [m/s]; unset: the toolpath or cell
  /// default. Ignored on the first waypoint.
  std::optional<double> feed;
  /// Angular feed of that move [rad/s] (the tool's rotation speed cap, used where the
  /// rotation sets the duration); unset: MotionOptions::angular_feed.
  std::optional<double> angular_feed;
  /// The move arriving here is a rapid (G-code G0, APT RAPID): a positioning move whose speed
  /// the CAM file leaves to the machine. Its feed is ToolpathReadOptions::rapid_feed (unset:
  /// the toolpath or cell default).
  bool rapid = false;
  int source_line = 0;  ///< 1-based line in the source file (0: not from a file)
};

struct Toolpath {
  std::string source;  ///< file name (or a label) for messages
  /// Frame of the poses: "base" (robot base) or "workpiece". G-code and APT CL data are in
  /// "workpiece": CAM systems write them in part coordinates (the program's work offset / MCS).
  std::string frame = "base";
  std::vector<Waypoint> waypoints;
  /// File-level settings (directives in the file); unset: the cell's or the options'.
  std::optional<double> feed;               ///< [m/s]
  std::optional<double> tolerance;          ///< cornering tolerance [m]
  std::optional<double> angular_tolerance;  ///< cornering tolerance of the tool axis [rad]
  /// The paper's plan as programmed, without the feed schedule (MotionOptions::as_programmed;
  /// a request's option overrides it).
  std::optional<bool> as_programmed;
};

}  // namespace cellpath::core
