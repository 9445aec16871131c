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
/// - `CIRCLE/x,y,z,i,j,k,r[,t,f,d,e][,TIMES,n]` (NX: centre, axis, radius, total tolerance,
///   in/out ratio, tool diameter, corner radius; the last four are not used): the next GOTO is
///   the end of an arc from the current position about the centre, turning clockwise about
///   (i, j, k) as NX writes it, counterclockwise as PTC Creo does
///   (ToolpathReadOptions::apt_circle_sense). Unset, NX's sense holds where the file shows NX
///   wrote it (its listing header or a TOOL PATH record before the CIRCLE); elsewhere a
///   CIRCLE is an error naming both senses, as reading it the wrong way turns a quarter arc
///   into three quarters. An end off the plane makes a helix: the in-plane radius and the height
///   along the axis change linearly with the angle turned. Without TIMES the arc turns from the
///   start's angle to the end's, a full circle when they are the same; `TIMES,n` (a whole
///   number in [0, kMaxAptClTurns]) adds n full turns before that arc: exactly n turns
///   when the end is at the start's angle (n of at least 1; TIMES,0 reads as no TIMES), so
///   the pitch is the end's height over n + phi/2pi turns. An end within 5 um along the
///   circle (at most 0.01 rad) of the start's angle is at it (the last digit a file writes):
///   a rounded full circle is not read as a sliver, nor n turns as n + 1; a real arc that
///   short is not written as a CIRCLE. The arc is replaced by moves within
///   ToolpathReadOptions::arc_tolerance (at most 90 degrees each), its points carrying the
///   CIRCLE's line; the tool axis turns (Slerp) from the start's to the end GOTO's over the
///   whole sweep. Start and end must lie within 0.01 mm + 1 % of r of the circle. A CIRCLE
///   not followed by a GOTO is an error.
/// - `CYCLE/DRILL,DEPTH,a,MMPM|IPM,f,CLEAR,c[,RAPTO,d]` (PTC Creo's "couplet" form; the words
///   in any order) up to `CYCLE/OFF`: each GOTO is a hole's top P with tool axis O (the
///   GOTO's or the one in force), expanded as G81 with G99: up along O to the clearance level
///   c above P when the tool is below it, over at that level to above P, down to P + c·O, a
///   further rapid by d toward P (RAPTO), down at the feed f (mm or inch per minute) to
///   P − a·O, rapid back to P + c·O. The points of the hole are exact stops
///   (StopKind::kExactStop) and keep the GOTO's line. Another cycle type (DEEP, BRKCHP, TAP,
///   BORE, …), the positional form (`CYCLE/DRILL,5,MMPM,100,3`, whose fields CAM systems
///   order differently), RETURN, per-revolution feeds, any other word, and CIRCLE or FROM
///   inside the cycle are errors naming the line and the word.
/// - Tools: `TOOL PATH/operation,TOOL,name` (NX: the start of an operation and its tool's
///   name), `TLDATA/type,diameter,…` and `CUTTER/diameter` (the diameter, for the note),
///   `LOADTL/n[,…]` and `LOAD/TOOL,n[,…]` (load tool n), `SELECT/TOOL,n`, `SELCTL/n` and
///   `TOOLNO/n` (name tool n; in a group that also loads one, the load's number wins: NX writes
///   SELECT/TOOL to preselect the next tool). The tool records between two motion records name
///   one tool; when it is not the one in the spindle (its number or name differs, or neither
///   can be compared, or its diameter differs) it is a tool change: the waypoint where the
///   tool is when the next move begins (the last one made; the first one for the program's
///   first tool) gets StopKind::kToolChange, and a note "Tool change at line L (records): tool
///   n 'name', diameter d mm; …" (one per change, the first 64; the later ones share one
///   note). The same tool again (a new operation with the tool in the spindle) changes
///   nothing.
/// - Stops, where the tool is when the record comes (the last waypoint made; before the first
///   GOTO, the first waypoint): `STOP` and `OPSTOP` (an optional stop, read as one)
///   StopKind::kProgramStop; `DELAY/t[,SEC]` (seconds) and `DELAY/REV,n` (spindle
///   revolutions at the last `SPINDL/RPM` speed; an error without one) StopKind::kDwell,
///   Waypoint::dwell += t, t within [0, kMaxAptClDwell] s; `END` (the post-processor's end of
///   a program section: the machine stops, spindle and coolant off) StopKind::kProgramStop, and
///   the records after it are read: a CL file may hold several sections. Several stops at one
///   waypoint: the strongest kind (tool change > program stop > dwell > exact stop), the
///   dwells added.
/// - `FINI` ends the CL data: a record after it is an error naming FINI's line (only NX's
///   listing note, comments and blank lines may follow), as the G-code reader treats blocks
///   after M2/M30.
/// - MSYS changes: with ToolpathReadOptions::apt_apply_msys off (the default), an MSYS that
///   differs from the one before it (or, after poses made without one, from the part's frame)
///   is an error naming the line: the poses after it would be in another frame than those
///   before. The same MSYS repeated (NX writes one per operation) is read. With
///   apt_apply_msys on, every MSYS maps the poses after it to the part's frame, so operations
///   with different MSYS records land in one frame.
/// - NX's listing header, which NX's Information window writes before the CLSF: a first line
///   `Information listing created by : user` (any case; lines of `=`, `-`, `*` or `_` before
///   it belong to it), then `Key : value` lines (`Date`, `Current work part`, `Node name`, …)
///   and separator lines up to the first other line: skipped with one note. Only at the start
///   of the file; elsewhere such a line is an unknown record.
/// - Skipped, each word with one note ("PAINT at lines 5, 6, 7 and 112 more (115 records):
///   display settings …; skipped, it does not move the tool"), at the waypoint after its first
///   record: PAINT, SPINDL, COOLNT, PPRINT, PARTNO, MACHIN, MULTAX, END-OF-PATH (NX: the end
///   of one operation's path), SEQNO, CLRSRF, `CUTCOM/OFF`, `INSERT` whose text is empty or
///   one `(comment)`, NX's listing note `Tool Path Listing has N lines.`, and, as warnings,
///   AUXFUN (a vendor's M function) and OPSKIP (block skip: every move is read). The records
///   read (TOOL PATH, TLDATA, LOAD/TOOL, SELECT/TOOL, MSYS, STOP, DELAY, END, CYCLE/DRILL, …)
///   have one such note too, saying what was read.
/// - Anything else is an error naming the line and the record, with a reason for CUTCOM (but
///   OFF), INSERT with NC text (it may move or stop the machine), PREFUN, GODLTA, GOHOME,
///   RETRCT, ROTABL, ROTHED, ORIGIN, TRANS, INDEX/COPY (repeats), CALSUB/DEFSUB/ENDSUB
///   (subroutines), and the CYCLE forms above.
///
/// Notes (Toolpath::notes) are sorted by waypoint and bounded: one per record word, one per
/// tool change (at most 64 and one more), one for the header.
///
/// Verified against documentation: NX CLSF Manager (CIRCLE fields and sense), PTC Creo "CL
/// Output for Circular Interpolation" (GOTO start, CIRCLE, GOTO end; right-hand sense; a
/// helix as a CIRCLE whose end differs in height), PTC Creo "CL Output for Holemaking Cycles"
/// (CYCLE/DRILL,DEPTH,a,IPM,b,CLEAR,c,RAPTO,d,RETURN,e) and "Supported CL Data Commands"
/// (DELAY/t in seconds, COOLNT, CUTCOM, CALSUB/DEFSUB), SURFCAM's FEDRAT (IPM/MMPM are units
/// per minute, IPR/MMPR per revolution), ICAM's MSYS. Not found in documentation, and read as
/// said above: where NX puts TIMES in a CIRCLE record (after its numbers) and that n counts
/// the full turns before the arc; NX's SELECT/TOOL as a preselection; the header's layout.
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
static_assert(ToolpathReadOptions{}.max_waypoints == kMaxAptClWaypoints);
/// Longest DELAY accepted [s].
inline constexpr double kMaxAptClDwell = 3600;
/// Most full turns a CIRCLE's TIMES may ask for.
inline constexpr double kMaxAptClTurns = 1000;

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
