#pragma once
/// Reader of the pose CSV format: the paper's tool pose vectors r = [x, y, z, α, β, γ]
/// (Tables 1–3 of "Kinematic Tool-Path Smoothing for 6-Axis Industrial Machining Robots"),
/// one pose per row, in the units a CAM system or a robot pendant speaks.
///
/// Format
/// ------
/// ```
/// # Table 3 of the paper: multi-segmented tool-path.
/// # feed_mm_per_s: 80
/// # tolerance_mm: 0.5
/// x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg
/// 550.0, 10.0, 700.0, 5, -25, 10
/// 590.0, 10.0, 704.0, 5, -45, 10
/// ```
/// - A row holds x, y, z [mm] of the tool tip and α, β, γ [deg] of the tool orientation,
///   R = Rx(α)·Ry(β)·Rz(γ), tool axis O = R·e_z (cutter tip → spindle; paper Eq. 1), and an
///   optional 7th column feed_mm_per_s [mm/s]: the feed of the move arriving at that row
///   (ignored on the first row). An empty feed field means "no feed given on this row".
/// - Fields are separated by commas; spaces and tabs around a value are ignored. Numbers are
///   decimal or scientific (`5`, `-25.0`, `1e2`, `+3`); NaN, infinities and denormal
///   numbers are rejected, and every number must lie in its range (core/common/
///   input_ranges.h): x, y, z within ±100000 mm, α β γ within ±36000°, feeds in
///   [0.001, 100000] mm/s, tolerance_mm in [0.0001, 1000], angular_tolerance_deg in
///   [5.7e-5, 90].
/// - An optional header row, before the first pose, names the columns: x_mm, y_mm, z_mm,
///   alpha_deg, beta_deg, gamma_deg (all required) and feed_mm_per_s (optional), in any
///   order. A row is a header row when every field starts with a letter (and is not "nan"
///   or "inf"). Without a header a row has 6 or 7 columns in the order above.
/// - Lines whose first non-blank character is `#` are comments. A comment of the form
///   `# key: value`, where key is one word of letters, digits and underscores, is a
///   directive; other comments are free text. Directives (each at most once, anywhere):
///     - `feed_mm_per_s: F`          default feed of the file [mm/s] (kFeedRange)
///     - `tolerance_mm: E`           cornering tolerance of the tip [mm] (kToleranceRange)
///     - `angular_tolerance_deg: A`  cornering tolerance of the tool axis [deg]
///                                   (kAngularToleranceRange)
///     - `frame: base|workpiece`     frame of the poses (default: base)
///     - `as_programmed: true|false` the paper's plan without the feed schedule
///                                   (MotionOptions::as_programmed; a request overrides it)
///   An unknown directive key is an error.
/// - Blank lines are skipped; LF and CRLF line ends are accepted; a UTF-8 byte order mark
///   at the start is skipped.
///
/// The result is in SI units (m, rad, m/s); every waypoint keeps γ [rad] and its 1-based
/// source line.

#include <cstddef>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/common/interrupt.h"
#include "core/toolpath/toolpath.h"

namespace cellpath::core {

/// Largest pose CSV accepted [bytes] (64 MiB).
inline constexpr std::size_t kMaxPoseCsvBytes = std::size_t{64} << 20;
/// Largest number of lines accepted (comments and blank lines included).
inline constexpr std::size_t kMaxPoseCsvLines = 2'000'000;
/// Longest line accepted [bytes].
inline constexpr std::size_t kMaxPoseCsvLineBytes = 4096;

/// Reads a pose CSV file (format above). Messages name the file by its file name.
/// @returns NotFoundError if the file does not exist, InvalidArgumentError if it is not a
///          regular file or its content is invalid, ResourceExhaustedError above
///          kMaxPoseCsvBytes or kMaxPoseCsvLines.
absl::StatusOr<Toolpath> ReadPoseCsv(const std::string& path);

/// Parses pose CSV text (format above); `source` names it in messages and becomes
/// Toolpath::source.
/// @returns InvalidArgumentError naming source, line and field, e.g.
///          `table3.csv:5: field 'beta_deg' is not a number: 'abc'` or
///          `table3.csv:12: x_mm must be within ±100000 mm, got 1e+300`, for a malformed row
///          or directive, a non-finite or denormal value, a value out of its range, a second
///          header row or a text with no poses; ResourceExhaustedError above kMaxPoseCsvBytes or
///          kMaxPoseCsvLines; DeadlineExceededError / CancelledError once `interrupt` (may
///          be null, checked every 256 lines) fires.
absl::StatusOr<Toolpath> ParsePoseCsv(std::string_view text, const std::string& source,
                                      const Interrupt* interrupt = nullptr);

}  // namespace cellpath::core
