#pragma once
/// Reader of G-code as CAM systems post it, LinuxCNC/RS274NGC and Fanuc-style: an
/// interpreter (gcode_lexer → gcode_expression → gcode_program → gcode_interpreter) that runs
/// the program's parameters, expressions, O-word control flow, subroutines and canned cycles
/// and turns its modal machine state into waypoints. Whatever it does not read right is
/// refused naming the file, line and word; whatever it reads as doing nothing gets a note.
///
/// Blocks and words
/// ----------------
/// - A block is one line: words (a letter and a value; letters case-insensitive, blanks
///   allowed), `#` assignments, comments `( … )` and `;` to the end of the line, an N number
///   (skipped), a leading `/` (block delete, read with the switch off). A value is a number
///   without exponent, `[expression]`, a parameter `#12` `##1` `#<name>` `#[expr]` or a
///   function `SIN[30]`, each with an optional sign. `%` lines mark the tape as before; a
///   UTF-8 BOM and CRLF are accepted. Numbers are in their ranges (input_ranges.h).
/// - Parameters: #1–#4999 and named ones (`#<name>` local to the call, `#<_name>` global).
///   Reading one before the program sets it is an error (the machine's value is not known
///   here; Fanuc keeps #500–#999 across power-off), except #1–#30 inside a call (arguments
///   not passed read 0, as LinuxCNC and Fanuc). #5000 and up are the machine's state: #5220
///   (coordinate system), #5400 (tool), #5420–#5425 (position in the active system, program
///   units) are read from the interpreter's state; every other one is refused naming it;
///   none may be set (G10 sets offsets). Assignments take effect after the block's values
///   are read (RS274NGC). Fanuc macro B `#100=#101+1` (operators without brackets) is read;
///   its IF/GOTO/WHILE/DO/END are refused.
/// - Expressions: + - * / MOD ** AND OR XOR EQ NE GT GE LT LE (RS274NGC precedence),
///   ABS ACOS ASIN ATAN[y]/[x] COS EXP FIX FUP LN ROUND SIN SQRT TAN EXISTS[#<name>], angles
///   in degrees; division by zero, SQRT/LN/ACOS/ASIN out of domain are errors.
/// - O-words: sub/endsub, call [args] (#1–#30), return [value] / endsub [value] (#<_value>),
///   do/while, while/endwhile, if/elseif/else/endif, repeat [n]/endrepeat, break/continue;
///   the structure is checked before the program runs (an unclosed or mismatched O-word is an
///   error naming its line). Fanuc subprograms: O-number … M99, called by M98 P L (after
///   M30); M99 in the main program is an error. At most kMaxGcodeBlocks blocks run
///   (ResourceExhausted naming the loop's line) and kMaxGcodeCallDepth nested calls; the
///   request's interrupt is polled every 256 blocks. A message inside a call names it.
///
/// Motion and modes
/// ----------------
/// - G0/G1/G2/G3 as before (arcs by I J K or R, G17/G18/G19, G90.1/G91.1, helices); G90/G91;
///   G20/G21; F in mm/min or in/min (G94). G93 inverse time: every feed move needs its own F
///   (the move takes 1/F min): its feed is its length over that time, its angular feed its
///   rotation over that time (a pure rotation has no linear feed); after G93, G94 needs a new
///   F before the next feed move. G95 (per revolution) is refused.
/// - Canned cycles G73 G81 G82 G83 G85 G86 G89 (XY plane, LinuxCNC's semantics: preliminary
///   rapid to R, rapid XY, R plane, the cycle's moves, retract to R (G99) or the higher of R
///   and the Z before the block (G98); G91: R from the current Z, Z from R, X Y per repeat
///   L); R Z Q P sticky; each point an exact stop, the bottom of G82/G86/G89 a dwell P [s];
///   G73 retracts and G83 re-enters 0.254 mm above the last peck. G80 (its own group, as on
///   Fanuc) or a motion word cancels. P in G73/G83 (LinuxCNC: clearance, Fanuc: dwell), G84/
///   G74 tapping (spindle-synchronized), G87/G88 and G76 are refused.
/// - Stops (Waypoint::stop, on the waypoint where the tool is): G4 P [s] (or Fanuc's X [s])
///   a dwell (a P ≥ 100 written without a decimal point gets a warning: Fanuc reads it in
///   ms); M0 M1 M60 program stops; M6 a tool change with a note naming the T word and the
///   block's comment; G61/G61.1 exact stop on every programmed point while active, G9 for
///   its block. G64 P: the program's cornering tolerance (Toolpath::tolerance; several P:
///   the smallest, with a warning); G64 Q is noted as not read.
/// - Work offsets: the poses are in the frame of the first work offset in effect at the
///   first move ("workpiece"). G10 L2 (machine origins: the offset between two systems is
///   known when both are set) and G10 L20 (from the current position) set the others;
///   switching to a system whose offset is not known is an error naming it; G10 on the
///   reference system after the first move is an error. G92 (from the current position, so
///   it must be known), G92.1, G92.2, G92.3, G52 (the offset itself) are applied.
/// - The first moves before X, Y and Z are all known make waypoints with
///   Waypoint::axes_from_start set for the unknown axes (the planner fills them from the
///   cell's start pose, with a note); a G91 move of such an axis is an error. G28/G30/G53 keep
///   their meaning: no waypoint, the axes named are unknown afterwards, and moves until they are
///   known again are positioning moves without a waypoint.
/// - Tool centre point: G43.4 / G234 / M429 on; G43 / G49 / M428 off (M428/M429: LinuxCNC
///   switchkins kinstype 0/1 of its 5-axis sim configurations, identity first; a note says
///   so); G43.5 and M430 are refused. Other M codes (spindle, coolant, user M100–M199,
///   vendor codes) do not move the tool: one note per code with its count and first line
///   (a warning for user and unknown codes). Unknown G codes and letters are refused.
///
/// A B C: tool angles or machine axes
/// ----------------------------------
/// - A program with an A/B/C word must say what they are: ToolpathReadOptions::machine
///   (--rotary-axes) makes them the machine's rotary axes; ToolpathReadOptions::abc_angles
///   (--abc-angles) or the directive comment `(cellpath: abc=angles)` anywhere before the
///   first such word makes them the paper's α β γ in degrees (R = Rx(α)·Ry(β)·Rz(γ),
///   Waypoint::gamma = γ). Neither: refused at the first A/B/C word, naming both ways out;
///   both: an error. An unknown `(cellpath: …)` directive is an error.
/// - With a machine, as before: MachineKinematics gives R; X Y Z are tool tip positions only
///   under tool centre point control, so a turned rotary axis without it is an error; an
///   undeclared letter is an error. When most waypoints have the tool axis pointing into the
///   part (z < 0 in the workpiece frame), a warning names the declaration to check.
///
/// Verified: the NX post of the fixtures' Haas UMC-750 (HAAS_UMC750_5AXIS_MILL_IN.pui)
/// declares B a table axis about (0,1,0) and C a table axis about (0,0,1); reading the posted
/// PostProcessed_Variable_Axis.txt with those axes gives the tool axes of its CL file
/// APT_Variable_Axis.txt within 0.00052° on all 348 moves (tests/core/toolpath/gcode_test.cc).
///
/// The result is in SI units in the "workpiece" frame; every waypoint keeps its 1-based source
/// line (arc points and cycle moves: their block's; inside a call: the sub's line).

#include <cstddef>
#include <cstdint>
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
/// Largest number of waypoints a program may make (arc points and canned cycles included).
inline constexpr std::size_t kMaxGcodeWaypoints = 4'000'000;
/// Largest number of blocks a program may execute (loops and calls counted each time): a
/// `while [1]` ends in ResourceExhaustedError naming the loop's line.
inline constexpr std::uint64_t kMaxGcodeBlocks = 20'000'000;
static_assert(ToolpathReadOptions{}.max_waypoints == kMaxGcodeWaypoints &&
              ToolpathReadOptions{}.max_gcode_blocks == kMaxGcodeBlocks);
/// Deepest nesting of calls (o… call, M98).
inline constexpr std::size_t kMaxGcodeCallDepth = 64;

/// Parses G-code text (format above); `source` names it in messages and becomes
/// Toolpath::source.
/// @returns InvalidArgumentError naming source, line and word, e.g.
///          `part.nc:12: unsupported word: 'G41' (cutter radius compensation ...)`, for a
///          malformed or unsupported block, A/B/C words without a declaration, invalid
///          options, or a program with no move; ResourceExhaustedError above kMaxGcodeBytes,
///          kMaxGcodeLines, kMaxGcodeWaypoints, kMaxGcodeBlocks or kMaxGcodeCallDepth;
///          DeadlineExceeded / Cancelled from ToolpathReadOptions::interrupt.
absl::StatusOr<Toolpath> ParseGcode(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options = {});

/// Reads a G-code file (format above). Messages name the file by its file name.
/// @returns NotFoundError if the file does not exist, otherwise as ParseGcode.
absl::StatusOr<Toolpath> ReadGcode(const std::string& path,
                                   const ToolpathReadOptions& options = {});

}  // namespace cellpath::core
