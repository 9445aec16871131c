#pragma once
// Helpers shared by the G-code and APT CL readers (not part of the public API).

#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/geometry/pose.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core::internal {

inline constexpr double kMmToM = 1e-3;
inline constexpr double kInchToM = 25.4e-3;
inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
inline constexpr double kSecondsPerMinute = 60.0;
/// What an interrupted reader was doing, for Interrupt::Check.
inline constexpr char kReading[] = "reading of the toolpath";

/// Metres per unit.
double MetresPer(LengthUnit unit);

/// "mm" or "inch".
absl::string_view LengthUnitName(LengthUnit unit);

/// A value as it may be quoted in a message: printable (C escapes), at most 32 bytes.
std::string Quote(absl::string_view value);

/// `s` without leading and trailing blanks and tabs.
absl::string_view Trim(absl::string_view s);

/// The lines of a text: LF or CRLF ends, a UTF-8 byte order mark at the start skipped.
class LineSplitter {
 public:
  explicit LineSplitter(absl::string_view text);
  /// The next line without its end; false at the end of the text.
  bool Next(absl::string_view* line);
  /// 1-based number of the line Next returned last.
  int line_number() const { return line_number_; }

 private:
  absl::string_view text_;
  std::size_t position_ = 0;
  int line_number_ = 0;
};

/// ResourceExhaustedError naming `source` when text.size() > max_bytes.
absl::Status CheckTextSize(absl::string_view text, const std::string& source,
                           std::size_t max_bytes);

/// The line limits every reader applies; `line` without its line end.
absl::Status CheckLine(const std::string& source, int line_number, absl::string_view line,
                       std::size_t max_lines, std::size_t max_line_bytes);

/// InvalidArgumentError naming the field for options out of range.
absl::Status ValidateReadOptions(const ToolpathReadOptions& options);

/// Parallel transport of a tool orientation: `R_previous` turned by the smallest rotation
/// that takes its tool axis R_previous·e_z onto the unit vector `axis`, about the normal of
/// the two axes, so that R_previousᵀ·R turns by exactly the angle between the axes and adds
/// no spin of its own. For an exact reversal (within kToolAxisReversalAngle) the turn is a
/// half turn about R_previous's x axis. The result is orthonormal with R·e_z = `axis` to
/// rounding. Precondition: R_previous a rotation, `axis` of unit length.
Matrix3 TransportToolAxis(const Matrix3& R_previous, const Vector3& axis);

/// The rotation that turns e_z onto the unit vector `axis` by the smallest angle (no spin
/// about the axis): TransportToolAxis(I, axis), so a half turn about x for axis = −e_z.
Matrix3 RotationFromToolAxis(const Vector3& axis);

/// Angle in (0, 2π] that turns the direction of u0 onto the direction of u1 right-handedly
/// about the unit vector n (u0, u1 ⟂ n, nonzero). Equal directions give 2π (a full circle).
double ArcSweep(const Vector3& u0, const Vector3& u1, const Vector3& n);

/// An arc (or helix) from `start` to `end` about `center`, turning right-handedly about the
/// unit vector `normal` by `sweep` (0, 2π]. The in-plane radius and the offset along the
/// normal both change linearly from start to end.
struct Arc {
  Vector3 start, end, center, normal;
  double sweep = 0;
};

/// One point inside an arc and its progress in (0, 1).
struct ArcPoint {
  Vector3 p;
  double fraction = 0;
};

/// In-plane distance of a point from the arc's centre (its radius there).
double ArcRadiusAt(const Arc& arc, const Vector3& p);

/// The points strictly between start and end that keep every chord within `tolerance` of
/// the arc (segments of at most 90°). Returns false, with no points, when more than
/// `max_points` would be needed.
bool InterpolateArc(const Arc& arc, double tolerance, std::size_t max_points,
                    std::vector<ArcPoint>* points);

}  // namespace cellpath::core::internal
