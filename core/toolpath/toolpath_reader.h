#pragma once
/// One entry point for every toolpath format cellpath reads: the paper's pose CSV, G-code
/// and APT CL data. The server and the command line call these; the per-format readers
/// (pose_csv.h, gcode.h, apt_cl.h) document each syntax.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/common/interrupt.h"
#include "core/toolpath/toolpath.h"

namespace cellpath::core {

enum class ToolpathFormat {
  kPoseCsv,  ///< x, y, z [mm], α, β, γ [deg], optional feed (pose_csv.h)
  kGcode,    ///< G0/G1 with X Y Z and A B C as α β γ, or a declared machine's rotary axes
  kAptCl,    ///< APT CL data: GOTO/x,y,z[,i,j,k], FEDRAT, RAPID, CIRCLE, …
};

/// Name of the format as the API and messages spell it: "pose_csv", "gcode", "apt_cl".
absl::string_view ToolpathFormatName(ToolpathFormat format);

/// Format from a file name's extension: .csv → pose CSV; .nc .ngc .gc .gcode .tap .cnc .mpf →
/// G-code;
/// .cl .cls .clsf .apt → APT CL data. Other names (e.g. NX's .txt): InvalidArgumentError
/// naming the file and the extensions known, so the caller says which format it is.
absl::StatusOr<ToolpathFormat> ToolpathFormatFromPath(std::string_view path);

/// A length unit of a toolpath file.
enum class LengthUnit {
  kMm,  ///< 1 mm = 0.001 m (G21, UNITS/MM, FEDRAT/MMPM)
  kIn,  ///< 1 in = 0.0254 m (G20, UNITS/INCHES, FEDRAT/IPM)
};

/// Which way the tool turns about the axis vector (i, j, k) of an APT CIRCLE record. CAM
/// systems differ here, and the wrong sense turns a quarter arc into three quarters.
enum class AptCircleSense {
  /// Clockwise about (i, j, k), i.e. right-handed about −(i, j, k): Siemens NX CLSF ("i,j,k is
  /// the circle or helix axis vector ... assuming a clockwise direction", NX CLSF Manager
  /// documentation). The default; the NX fixtures' 35 arcs are all ≤ 90° this way.
  kClockwise,
  /// Counterclockwise, right-handed about (i, j, k): PTC Creo CL data ("the plane vector
  /// determines the plane and direction using the right hand rule", 0,0,1 = CCW in XY).
  kCounterclockwise,
};

/// What carries a rotary axis of a machine tool.
enum class RotaryAxisCarrier {
  kTable,  ///< the axis turns the workpiece (a rotary table or trunnion)
  kHead,   ///< the axis turns the spindle (a swivel head)
};

/// One rotary axis of a machine tool, as its posted G-code names it.
struct RotaryAxis {
  char letter = 'C';  ///< the address in the program: 'A', 'B' or 'C'
  RotaryAxisCarrier carrier = RotaryAxisCarrier::kTable;
  /// Direction of the axis with every rotary axis at 0°, in the workpiece frame (whose axes
  /// are the machine's X Y Z then); nonzero, normalized on use. A positive angle turns the
  /// tool relative to the workpiece right-handedly about it, as ISO 841 defines the positive
  /// sense (a table therefore turns the workpiece the other way; NX post kinematics call this
  /// rotation "standard"). Negate it for an axis whose sense is reversed.
  Vector3 direction = Vector3::UnitZ();
};

/// The rotary axes of the machine a G-code program was posted for: how its A/B/C words turn
/// into tool orientations. The spindle (tool axis, cutter tip → spindle) is the machine's +Z
/// with every rotary axis at 0° (a vertical spindle).
///
/// The tool orientation in the workpiece frame is R = R_WM·R_MH with
///   R_MW = Rot(t1, −θ1)·Rot(t2, −θ2)·…  (table axes t1, t2, … in `rotary_axes` order),
///   R_WM = R_MWᵀ,
///   R_MH = Rot(h1, θ1)·Rot(h2, θ2)·…    (head axes h1, h2, … in `rotary_axes` order).
///
/// Example: Haas UMC-750 (trunnion B about +Y carrying the platter C about +Z, both tables;
/// NX's HAAS_UMC750_5AXIS_MILL_IN post declares the same: 4th axis B table, vector 0,1,0;
/// 5th axis C table, vector 0,0,1; rotation "standard") — then R·e_z = Rz(C)·Ry(B)·e_z:
/// `{{'B', kTable, Vector3::UnitY()}, {'C', kTable, Vector3::UnitZ()}}`.
struct MachineKinematics {
  /// One to three axes with distinct letters, in the order of the kinematic chain from the
  /// machine frame outward per carrier: the table axis on the machine bed before the table
  /// axis it carries (UMC-750: B, then C); the head axis on the machine before the one it
  /// carries.
  std::vector<RotaryAxis> rotary_axes;
};

/// Largest distance of an APT tool axis (i, j, k) or MSYS axis from unit length that is
/// normalized silently; a vector further off is an error (CAM output rounds to 4–7 digits).
inline constexpr double kToolAxisNormTolerance = 1e-3;

/// Two successive APT tool axes closer to opposite than this [rad] count as an exact reversal
/// (apt_cl.h): their cross product no longer gives a reliable axis to turn about.
inline constexpr double kToolAxisReversalAngle = 1e-9;

/// Settings a reader needs beyond the file itself.
struct ToolpathReadOptions {
  /// Largest chord error allowed where an arc (APT CIRCLE, G2/G3) is replaced by moves [m],
  /// in kArcToleranceRange (core/common/input_ranges.h).
  double arc_tolerance = 0.01e-3;
  /// Feed given to rapid moves (G0, APT RAPID) [m/s], in kFeedRange. Unset: a rapid's waypoint has
  /// no feed (the toolpath's or the cell's default feed applies, not a machine tool's rapid speed);
  /// Waypoint::rapid marks it either way.
  std::optional<double> rapid_feed;
  /// Unit of lengths when the file does not say (G-code before any G20/G21; APT CL data with
  /// no UNITS record and no FEDRAT unit word, see apt_cl.h).
  LengthUnit default_length_unit = LengthUnit::kMm;
  /// The machine a G-code program was posted for: its A B C words are the machine's rotary
  /// axes. Unset: see abc_angles.
  std::optional<MachineKinematics> machine;
  /// G-code: A B C words are the paper's tool angles α β γ in degrees (as the program's
  /// directive `(cellpath: abc=angles)` says). With neither this nor `machine` (nor the
  /// directive), a program with an A/B/C word is refused (gcode.h); both set: an error.
  bool abc_angles = false;
  /// Sense of APT CIRCLE axes. Unset: NX's (clockwise) when the file shows NX wrote it (its
  /// listing header or a TOOL PATH record before the CIRCLE); otherwise a CIRCLE is refused,
  /// as CAM systems differ here (apt_cl.h).
  std::optional<AptCircleSense> apt_circle_sense;
  /// APT CL data: map poses from the MCS (the CL file's coordinates, which posted programs
  /// keep) into the part's absolute frame by the MSYS record. Off by default: the workpiece
  /// frame is the MCS, as the posted G-code sees it.
  bool apt_apply_msys = false;
  /// The request's deadline and cancellation (may be null; must outlive the call), checked
  /// every 256 lines and records: DeadlineExceededError / CancelledError once it fires.
  const Interrupt* interrupt = nullptr;
  /// Work limits of the G-code and APT CL readers, ResourceExhaustedError above them: the most
  /// waypoints a file may make (arc points, loops and canned cycles included) and the most
  /// blocks a G-code program may execute (loops and calls counted each time). The defaults are
  /// the readers' own limits (kMaxGcodeWaypoints, kMaxAptClWaypoints, kMaxGcodeBlocks) and
  /// larger values count as those; a caller lowers them to bound what one small file may cost
  /// (the fuzz targets do: a 30-byte loop may otherwise make 4 million waypoints).
  std::size_t max_waypoints = 4'000'000;
  std::uint64_t max_gcode_blocks = 20'000'000;
};

/// Parses toolpath text of the given format; `source` names it in messages
/// (`source:line: ...`) and becomes Toolpath::source.
/// @returns InvalidArgumentError naming source, line and field for malformed content or
///          naming the option for invalid options, ResourceExhaustedError above the reader's
///          size limits.
absl::StatusOr<Toolpath> ParseToolpath(std::string_view text, ToolpathFormat format,
                                       const std::string& source,
                                       const ToolpathReadOptions& options = {});

/// Reads a toolpath file of the given format (messages name the file by its file name).
/// @returns NotFoundError if the file does not exist, otherwise as ParseToolpath.
absl::StatusOr<Toolpath> ReadToolpath(const std::string& path, ToolpathFormat format,
                                      const ToolpathReadOptions& options = {});

}  // namespace cellpath::core
