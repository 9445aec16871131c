#pragma once
/// Reader of G-code (ISO 6983 / RS-274, Fanuc-style milling dialect) as CAM systems post it:
/// the tool tip moves G0/G1 (and G2/G3 arcs) with X Y Z, the tool orientation either as the
/// paper's angles (A B C = α β γ) or as a declared machine's rotary axes.
///
/// Blocks and words
/// ----------------
/// - A block is one line of words: a letter and a number without exponent (`X-.918`, `Z3.`,
///   `G01`), with or without blanks between words (`G1X10Y5F600`) and between a letter and
///   its number. Letters are case-insensitive. A letter other than G and M appears at most
///   once per block; two G codes of one modal group in one block are an error.
/// - Comments `( ... )` (closed on the same line) and `;` to the end of the line are skipped.
///   `N` sequence numbers are skipped. A block starting with `/` (block delete) is read as a
///   controller with the block-delete switch off runs it. A block starting with `O` is the
///   program number or name (e.g. NX's `Omnf01_vx_0`): the rest of its line is skipped.
/// - `%` lines mark the tape: the first one (before any block) opens the program, the next
///   one ends it, and nothing after it is read (as on a controller; NX appends a listing
///   note there). A block with words after M2/M30 is an error.
/// - Blank lines are skipped; LF and CRLF ends are accepted; a UTF-8 byte order mark is
///   skipped.
/// - Numbers are in their ranges (core/common/input_ranges.h), else an error naming the line
///   and the word: X Y Z I J K R and every position a move reaches (after G91 increments)
///   within ±100 m, A B C and the angles they add up to within ±36000°, F within the feed
///   range (0.06 to 6e6 mm/min).
///
/// Words read
/// ----------
/// - G0 rapid, G1 linear, G2/G3 arcs (modal). G2 turns clockwise, G3 counterclockwise, seen
///   from the positive end of the plane's normal (G17: +Z, G18: +Y, G19: +X), with the centre
///   as I J K (incremental from the start under G91.1, the default; absolute under G90.1) or
///   the radius R (R < 0: the arc longer than a half turn); an end point equal to the start
///   with I J K is a full circle; a move along the normal makes a helix. Arcs are replaced
///   by moves within ToolpathReadOptions::arc_tolerance; rotary/angle words in an arc block
///   are an error; start and end radius must agree within 0.01 mm + 0.1 %.
/// - G90/G91 absolute/incremental (for X Y Z and A B C), G20/G21 inch/mm (lengths and F;
///   before either, ToolpathReadOptions::default_length_unit), F feed in mm/min or in/min
///   (> 0, modal; a rapid does not use it), G17/G18/G19 plane.
/// - Rapids (G0) are marked Waypoint::rapid and get ToolpathReadOptions::rapid_feed.
/// - Accepted knowingly, as they do not move the tool: G17 G18 G19, G40 (cutter
///   compensation off), G43 (tool length compensation: X Y Z are the tool tip, as read
///   anyway) and G49, G80 (canned cycle off), G94 (feed per minute), G54–G59 work offsets
///   (one per program: switching to another is an error, the poses would be in two
///   frames), G98/G99 (canned-cycle return), G255 (Haas: cancel dynamic work offset), G4
///   dwell (P or X is the time), M0 M1 M2 M3 M4 M5 M6 M7 M8 M9 M10 M11 M12 M13 M30
///   (stops, spindle, tool change, coolant, rotary brakes, end), S, T, H, N, O, `%`, `/`.
/// - Machine positions: G28/G30 (home via an intermediate point) and G53 (machine
///   coordinates) do not make waypoints. The linear axes they name are at an unknown place
///   in the workpiece afterwards; G28 sends the rotary axes it names to 0°, G30 and G53 make
///   them unknown. A move made while X, Y or Z is unknown (before all three have been
///   programmed, or after a home move) is a positioning move from a machine position and
///   makes no waypoint; the first waypoint is the first move at which X, Y and Z are known.
///   A waypoint that needs an unknown rotary axis is an error.
/// - Anything else is an error naming the line and the word: G41/G42 (cutter compensation),
///   canned cycles (G73–G89), G93/G95 feed modes, G43.5 (tool axis as I J K), G68/G68.2
///   rotations, G52/G92 offsets, G254 (dynamic work offset), subprograms (M98/M99), D E L Q
///   U V W words, I J K R outside arcs, P outside G4.
///
/// A B C: tool angles or machine axes
/// ----------------------------------
/// - Without ToolpathReadOptions::machine, A B C are the paper's α β γ in degrees:
///   R = Rx(α)·Ry(β)·Rz(γ), tool axis R·e_z (RotationFromPaperAngles), each 0 until given,
///   Waypoint::gamma = γ. But a program posted for a machine speaks of the machine's rotary
///   axes (e.g. the B/C of a trunnion table), and reading those as α β γ gives wrong tool
///   axes. So a program that shows it was posted for a machine — a tool centre point control
///   code (G234 Haas, G43.4 Fanuc) or a G28/G30/G53 block with an A/B/C word — and has an
///   A/B/C word anywhere (before or after that sign) is refused, naming the first A/B/C word
///   and its line. A plain program with A B C and no such sign reads them as α β γ.
/// - With ToolpathReadOptions::machine, the declared letters are rotary axis positions in
///   degrees (MachineKinematics gives R; Waypoint::gamma stays unset). That R is a full
///   orientation, spin included: the one the machine gives the tool relative to the part (a
///   C table turning under a vertical spindle spins the tool about its axis in part
///   coordinates), continuous as the axes move, so unlike APT CL data (apt_cl.h) no spin is
///   chosen here: α β γ or a machine, no G-code pose is axis-only. X Y Z are tool tip
///   positions in the workpiece only under tool centre point control (G234 or G43.4, on
///   until G43/G49, which share its modal group); without it they are machine positions,
///   which equal workpiece positions only with every rotary axis at 0° (mod 360°), so a
///   waypoint with a rotary axis turned and no TCPC active is an error. An A/B/C letter the
///   machine does not declare is an error.
///
/// Verified: the NX post of the fixtures' Haas UMC-750 (HAAS_UMC750_5AXIS_MILL_IN.pui,
/// userFour/MECH491-postprocessor) declares machine type 5_axis_dual_table, B a table axis
/// about (0,1,0), C a table axis about (0,0,1), both "standard" rotation, spindle (0,0,1).
/// Haas documents G234 TCPC as modal group 08 — the tool length group of G43/G49
/// (RS274NGC group 8) — keeping the program's linear coordinate system fixed to the table.
/// Reading the posted PostProcessed_Variable_Axis.txt with those axes gives the tool axes of
/// its CL file APT_Variable_Axis.txt within 0.00052° on all 348 moves, the tips within the
/// files' 0.0001 in rounding (tests/core/toolpath/gcode_test.cc).
///
/// The result is in SI units in the "workpiece" frame (the program's work coordinates);
/// every waypoint keeps its 1-based source line (arc points: the arc's block).

#include <cstddef>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/toolpath/toolpath.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core {

/// Largest G-code text accepted [bytes] (64 MiB).
inline constexpr std::size_t kMaxGcodeBytes = std::size_t{64} << 20;
/// Largest number of lines accepted (comments and blank lines included).
inline constexpr std::size_t kMaxGcodeLines = 4'000'000;
/// Longest line accepted [bytes].
inline constexpr std::size_t kMaxGcodeLineBytes = 4096;
/// Largest number of waypoints a program may make (arc points included).
inline constexpr std::size_t kMaxGcodeWaypoints = 4'000'000;

/// Parses G-code text (format above); `source` names it in messages and becomes
/// Toolpath::source.
/// @returns InvalidArgumentError naming source, line and word, e.g.
///          `part.nc:12: unsupported word: 'G41' (cutter radius compensation ...)`, for a
///          malformed or unsupported block, a machine program read without a declared
///          machine, invalid options, or a program with no move whose X, Y and Z are known;
///          ResourceExhaustedError above kMaxGcodeBytes, kMaxGcodeLines or
///          kMaxGcodeWaypoints.
absl::StatusOr<Toolpath> ParseGcode(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options = {});

/// Reads a G-code file (format above). Messages name the file by its file name.
/// @returns NotFoundError if the file does not exist, otherwise as ParseGcode.
absl::StatusOr<Toolpath> ReadGcode(const std::string& path,
                                   const ToolpathReadOptions& options = {});

}  // namespace cellpath::core
