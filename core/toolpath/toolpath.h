#pragma once
/// The toolpath handed to the planner: tool poses with feeds, each keeping the source line
/// it came from. SI units (m, rad, m/s), whatever the file spoke.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/pose.h"

namespace cellpath::core {

/// Why the tool comes to rest at a waypoint. Every kind is an exact stop: the corner there is
/// not blended, the tool arrives at rest, waits Waypoint::dwell and starts again from rest.
enum class StopKind : uint8_t {
  kNone,         ///< the path goes on (the corner is blended within the tolerance)
  kExactStop,    ///< exact-stop mode or block (G61, G61.1, G9) or a canned cycle's point
  kDwell,        ///< a dwell (G4, APT DELAY): at rest for Waypoint::dwell
  kProgramStop,  ///< M0 / M1 / M60, APT STOP / OPSTOP: the controller waits for the operator
  kToolChange,   ///< M6, APT LOADTL: the tool is changed here (a ToolpathNote names it)
};

/// Stable lower-case name ("exact_stop", "dwell", ...).
const char* StopKindName(StopKind kind);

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
  /// The tool comes to rest here (see StopKind) and stays dwell seconds (≥ 0, finite) before
  /// the next move. A repeated pose that is dropped passes its stop and dwell on to the
  /// waypoint it repeats (dwells add up).
  StopKind stop = StopKind::kNone;
  double dwell = 0;  ///< [s]
  /// Coordinates of p that the program leaves where the machine is (G-code before X, Y and Z
  /// have all been programmed): bit 0 x, bit 1 y, bit 2 z. The reader sets them only on the
  /// waypoints before all three are known (p holds 0 there); the planner fills them from the
  /// cell's start pose (the tip at PlanContext::q_home, in the toolpath frame) and says so in
  /// a note (core/motion/waypoint_cleaning.h).
  uint8_t axes_from_start = 0;
  int source_line = 0;  ///< 1-based line in the source file (0: not from a file)
};

/// Something a reader found in the program that the user must know, placed at a waypoint: a
/// tool change naming the tool, a dwell or stop, a code read as doing nothing (a vendor
/// M-code), a record skipped, a start position taken from the cell. Violations are not
/// notes: a construct that cannot be read right is an error.
struct ToolpathNote {
  /// Index into Toolpath::waypoints of the waypoint it is at (the next one made after its
  /// block; the last one for a note after the last move); notes are sorted by it.
  int waypoint = 0;
  int source_line = 0;   ///< 1-based line of the block (0: not from a line)
  bool warning = false;  ///< a warning (a code ignored, a guess made) rather than information
  /// One English sentence, naming the line and the word (e.g. "M428 at line 3 ...").
  std::string message;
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
  /// The tool orientations come from a declared machine's rotary axes (G-code read with
  /// ToolpathReadOptions::machine, `--rotary-axes`): a plan that finds most of the program
  /// out of reach says the declaration is worth checking.
  bool machine_axes = false;
  /// What the reader found worth telling (sorted by ToolpathNote::waypoint). Readers keep it
  /// bounded: a code seen many times is one note with its count and first lines.
  std::vector<ToolpathNote> notes;
};

}  // namespace cellpath::core
