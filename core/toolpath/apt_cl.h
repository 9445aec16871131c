#pragma once
/// Reader of APT CL data (cutter location data) as CAM systems write it, e.g. the CLSF of
/// Siemens NX:
/// ```
/// TOOL PATH/NORM_PART,TOOL,BALL_MILL_1.00
/// TLDATA/MILL,1.0000,0.5000,3.0000,0.0000,0.0000
/// MSYS/3.0000,3.0000,0.0000,1.0000000,0.0000000,0.0000000,0.0000000,1.0000000,0.0000000
/// $$ centerline data
/// RAPID
/// GOTO/-4.2721,-3.0148,3.0000,-0.3778015,-0.0069217,0.9258607
/// FEDRAT/IPM,10.0000
/// GOTO/-3.5411,-3.0016,1.2387
/// CIRCLE/-0.0559,157.4997,25.8000,0.0000000,0.0000000,-1.0000000,2.5000,0.0600,0.5000,...
/// GOTO/-0.0559,154.9997,25.8000
/// END-OF-PATH
/// ```
///
/// Records
/// -------
/// A record is `MAJOR/arguments` or a bare `MAJOR` (case-insensitive, blanks around `/` and
/// `,` allowed). `$$` starts a comment (a whole line or the end of a record); a `$` that ends
/// a line (after its comment is cut) continues the record on the next line. Blank lines are
/// skipped; LF and CRLF ends and a UTF-8 byte order mark are accepted. Numbers are finite
/// and not denormal; GOTO points, CIRCLE centres, the MSYS origin and every pose made are
/// within ±100 m, CIRCLE radii in [1 µm, 200 m] and FEDRAT in the feed range (0.06 to 6e6
/// mm/min; core/common/input_ranges.h), else an error naming the line and the field.
///
/// - `GOTO/x,y,z[,i,j,k]` (and `FROM/`, the start pose, read the same way): a waypoint at
///   tip x, y, z with tool axis (i, j, k) (cutter tip → spindle). Without i, j, k the axis
///   carries over; before the first one it is +z. The axis is normalized when its length is
///   within kToolAxisNormTolerance of 1, else an error (zero too). Other field counts are
///   an error (e.g. `GOTO/1.0,2.0`). CL data gives no spin about the tool axis; the reader
///   makes it vary continuously along the path (Waypoint::gamma stays unset):
///   - the first waypoint's Waypoint::R is the smallest rotation that turns e_z onto its
///     axis (a half turn about x for −z);
///   - every next one is the previous R turned by the smallest rotation that takes the
///     previous tool axis onto the new one (parallel transport along the path of the axis:
///     R_i = Rot(n, φ)·R_{i−1}, n = O_{i−1} × O_i normalized, φ the angle between them), so
///     R_{i−1}ᵀ·R_i turns by exactly φ and adds no spin, wherever the axis passes (near −z
///     too). An axis that reverses exactly (within kToolAxisReversalAngle) turns half a turn
///     about the previous R's x axis. CIRCLE points, RAPID moves and FROM take part like
///     GOTOs.
///   So the spin depends on the path the axis took, not on the axis alone: an axis that
///   circles a cone and returns comes back turned by the solid angle it enclosed (a loop on
///   a 45° cone: 2π(1 − cos 45°) ≈ 105°).
/// - `FEDRAT/IPM,f`, `FEDRAT/MMPM,f`, `FEDRAT/f[,IPM|MMPM]`: the feed of the following
///   non-rapid moves, in in/min, mm/min, or (a plain number) the current length unit per
///   minute; > 0. Per-revolution feeds (IPR, MMPR) are an error.
/// - `RAPID`: the next move (GOTO, or a CIRCLE's points) is a rapid: Waypoint::rapid, with
///   ToolpathReadOptions::rapid_feed; the moves after it are at the FEDRAT feed again.
/// - `UNITS/INCHES|INCH|MM`: the length unit of the records after it. Before a UNITS record
///   (NX writes none) the unit is that of the FEDRAT unit words before it — NX writes FEDRAT
///   in the part's unit, IPM for inch parts, MMPM for metric ones — and, when there are none,
///   ToolpathReadOptions::default_length_unit. FEDRAT/IPM and FEDRAT/MMPM both before the
///   first UNITS record is an error (the unit is ambiguous).
/// - `MSYS/x,y,z,a,b,c,d,e,f`: the machine coordinate system (MCS) in the part's absolute
///   frame: origin x, y, z, x axis (a, b, c), y axis (d, e, f), unit and orthogonal within
///   kToolAxisNormTolerance. CL coordinates are in the MCS (ICAM's MSYS documentation: the
///   machine coordinate frame for subsequent CL data, relative to the part), and posted
///   programs keep them (NX's posted X Y Z equal the GOTO values), so the result stays in
///   the MCS unless ToolpathReadOptions::apt_apply_msys maps later poses to the absolute
///   frame (p_abs = origin + R·p, axis_abs = R·axis).
/// - `CIRCLE/x,y,z,i,j,k,r[,t,f,d,e]` (NX: centre, axis, radius, total tolerance, in/out
///   ratio, tool diameter, corner radius; the last four are not used): the next GOTO is the
///   end of an arc from the current position about the centre, turning clockwise about
///   (i, j, k) as NX writes it (ToolpathReadOptions::apt_circle_sense; PTC Creo turns the
///   other way). An end equal to the start is a full circle; an end off the plane makes a
///   helix. The arc is replaced by moves within ToolpathReadOptions::arc_tolerance, its
///   points carrying the CIRCLE's line; the tool axis turns (Slerp) from the start's to the
///   end GOTO's. Start and end must lie within 0.01 mm + 1 % of r of the circle. `TIMES`
///   (helix turns) is an error; a CIRCLE not followed by a GOTO is an error.
/// - Skipped knowingly (they do not move the tool): TOOL PATH, TLDATA, PAINT, SPINDL, COOLNT,
///   LOADTL, LOAD, SELCTL, CUTTER, TOOLNO, MACHIN, PARTNO, PPRINT, OPSTOP, STOP, DELAY,
///   MULTAX, END-OF-PATH (NX: the end of one operation's path), END, and NX's listing note
///   `Tool Path Listing has N lines.`. END is the post-processor's end of a program section
///   (stop, spindle and coolant off); like STOP it ends nothing here, and the records after
///   it are read: a CL file may hold several sections, each closed by END.
/// - `FINI` ends the CL data: a record after it is an error naming FINI's line (only NX's
///   listing note, comments and blank lines may follow), as the G-code reader treats blocks
///   after M2/M30.
/// - Anything else is an error naming the line and the record, with a reason for CYCLE
///   (canned cycles), CUTCOM (cutter compensation), GODLTA, GOHOME, RETRCT and INSERT.
///
/// Verified against documentation: NX CLSF Manager (CIRCLE fields and sense), PTC Creo "CL
/// Output for Circular Interpolation" (GOTO start, CIRCLE, GOTO end; right-hand sense),
/// SURFCAM's FEDRAT (IPM/MMPM are units per minute, IPR/MMPR per revolution), ICAM's MSYS.
///
/// The result is in SI units in the "workpiece" frame (the MCS); every waypoint keeps its
/// 1-based source line (a continued record: its first line).

#include <cstddef>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/toolpath/toolpath.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core {

/// Largest APT CL text accepted [bytes] (64 MiB).
inline constexpr std::size_t kMaxAptClBytes = std::size_t{64} << 20;
/// Largest number of lines accepted (comments and blank lines included).
inline constexpr std::size_t kMaxAptClLines = 4'000'000;
/// Longest line accepted [bytes].
inline constexpr std::size_t kMaxAptClLineBytes = 4096;
/// Longest record accepted, continuation lines joined [bytes].
inline constexpr std::size_t kMaxAptClRecordBytes = 16384;
/// Largest number of waypoints a file may make (CIRCLE points included).
inline constexpr std::size_t kMaxAptClWaypoints = 4'000'000;

/// Parses APT CL text (format above); `source` names it in messages and becomes
/// Toolpath::source.
/// @returns InvalidArgumentError naming source, line and record, e.g.
///          `part.cls:7: GOTO needs 3 numbers (x,y,z) or 6 (x,y,z,i,j,k), got 2:
///          'GOTO/1.0,2.0'`, for a malformed, unknown or unsupported record, a non-finite
///          number, a tool axis off unit length, invalid options, or a text with no GOTO;
///          ResourceExhaustedError above kMaxAptClBytes, kMaxAptClLines or
///          kMaxAptClWaypoints.
absl::StatusOr<Toolpath> ParseAptCl(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options = {});

/// Reads an APT CL file (format above). Messages name the file by its file name.
/// @returns NotFoundError if the file does not exist, otherwise as ParseAptCl.
absl::StatusOr<Toolpath> ReadAptCl(const std::string& path,
                                   const ToolpathReadOptions& options = {});

}  // namespace cellpath::core
