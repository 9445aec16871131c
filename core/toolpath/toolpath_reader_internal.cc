#include "core/toolpath/toolpath_reader_internal.h"

#include <cmath>
#include <numbers>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "core/common/input_ranges.h"

namespace cellpath::core::internal {

double MetresPer(LengthUnit unit) { return unit == LengthUnit::kIn ? kInchToM : kMmToM; }

absl::string_view LengthUnitName(LengthUnit unit) {
  return unit == LengthUnit::kIn ? "inch" : "mm";
}

std::string Quote(absl::string_view value) {
  constexpr std::size_t kMaxQuoted = 32;
  std::string quoted = absl::CHexEscape(value.substr(0, kMaxQuoted));
  if (value.size() > kMaxQuoted) quoted += "...";
  return absl::StrCat("'", quoted, "'");
}

absl::string_view Trim(absl::string_view s) {
  const std::size_t begin = s.find_first_not_of(" \t");
  if (begin == absl::string_view::npos) return {};
  const std::size_t end = s.find_last_not_of(" \t");
  return s.substr(begin, end - begin + 1);
}

LineSplitter::LineSplitter(absl::string_view text) : text_(text) {
  constexpr absl::string_view kBom = "\xEF\xBB\xBF";
  if (text_.substr(0, kBom.size()) == kBom) position_ = kBom.size();
}

bool LineSplitter::Next(absl::string_view* line) {
  if (position_ >= text_.size()) return false;
  std::size_t end = text_.find('\n', position_);
  if (end == absl::string_view::npos) end = text_.size();
  *line = text_.substr(position_, end - position_);
  if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
  position_ = end + 1;
  ++line_number_;
  return true;
}

absl::Status CheckTextSize(absl::string_view text, const std::string& source,
                           std::size_t max_bytes) {
  if (text.size() <= max_bytes) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(
      source, ": is ", text.size(), " bytes, more than the limit of ", max_bytes, " bytes"));
}

absl::Status CheckLine(const std::string& source, int line_number, absl::string_view line,
                       std::size_t max_lines, std::size_t max_line_bytes) {
  if (static_cast<std::size_t>(line_number) > max_lines) {
    return absl::ResourceExhaustedError(
        absl::StrCat(source, ":", line_number, ": more than the limit of ", max_lines, " lines"));
  }
  if (line.size() > max_line_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ":", line_number, ": line is ", line.size(),
                     " bytes long, more than the limit of ", max_line_bytes));
  }
  return absl::OkStatus();
}

absl::Status ValidateReadOptions(const ToolpathReadOptions& options) {
  if (absl::Status s = CheckInputRange(options.arc_tolerance, kArcToleranceRange, kUnitM,
                                       "ToolpathReadOptions.arc_tolerance");
      !s.ok()) {
    return s;
  }
  if (options.rapid_feed) {
    if (absl::Status s = CheckInputRange(*options.rapid_feed, kFeedRange, kUnitMPerS,
                                         "ToolpathReadOptions.rapid_feed");
        !s.ok()) {
      return s;
    }
  }
  if (options.machine) {
    const std::vector<RotaryAxis>& axes = options.machine->rotary_axes;
    if (axes.empty() || axes.size() > 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          "ToolpathReadOptions.machine.rotary_axes must hold 1 to 3 axes, got ", axes.size()));
    }
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const RotaryAxis& axis = axes[i];
      const std::string field = absl::StrCat("ToolpathReadOptions.machine.rotary_axes[", i, "]");
      if (axis.letter != 'A' && axis.letter != 'B' && axis.letter != 'C') {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".letter must be 'A', 'B' or 'C', got ", Quote(std::string(1, axis.letter))));
      }
      for (std::size_t j = 0; j < i; ++j) {
        if (axes[j].letter == axis.letter) {
          return absl::InvalidArgumentError(
              absl::StrCat(field, ".letter '", std::string(1, axis.letter),
                           "' is already the letter of rotary_axes[", j, "]"));
        }
      }
      if (!axis.direction.allFinite() || axis.direction.norm() < 1e-9) {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".direction must be a finite nonzero vector, got (", axis.direction.x(), ", ",
            axis.direction.y(), ", ", axis.direction.z(), ")"));
      }
    }
  }
  return absl::OkStatus();
}

namespace {

// Rodrigues' formula for the smallest rotation of the unit vector `from` onto the unit
// vector `to`, I + [v]× + [v]×²/(1 + c) with v = from × to, c = from·to; accurate for c > 0
// (angles below 90°), where 1 + c ≥ 1.
Matrix3 SmallRotation(const Vector3& from, const Vector3& to) {
  const Vector3 v = from.cross(to);
  const double c = from.dot(to);
  Matrix3 K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return Matrix3::Identity() + K + K * K / (1.0 + c);
}

}  // namespace

Matrix3 TransportToolAxis(const Matrix3& R_previous, const Vector3& axis) {
  const Vector3 from = R_previous.col(2);
  const double c = from.dot(axis);
  Matrix3 turn;
  if (c > 0) {
    turn = SmallRotation(from, axis);
  } else {
    // 90° or more: the turning axis from the cross product, exactly perpendicular to `from`
    // (or R_previous's x axis for a reversal), the angle by atan2; then the rounding that
    // is left is turned away by a rotation of a few ulps, so that R·e_z lands on `axis`.
    const Vector3 v = from.cross(axis);
    const double s = v.norm();
    const bool reversal = std::atan2(s, -c) < kToolAxisReversalAngle;
    Vector3 n = reversal ? Vector3(R_previous.col(0)) : Vector3(v / s);
    n = (n - from * from.dot(n)).normalized();
    const Matrix3 coarse = AxisAngle(n, reversal ? std::numbers::pi : std::atan2(s, c));
    turn = SmallRotation(coarse * from, axis) * coarse;
  }
  // Re-orthonormalize on the given axis, so that long paths keep a rotation whose z axis is
  // `axis` (the x axis keeps its direction off z).
  Matrix3 R = turn * R_previous;
  const Vector3 z = axis;
  const Vector3 x = (R.col(0) - z * z.dot(R.col(0))).normalized();
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Matrix3 RotationFromToolAxis(const Vector3& axis) {
  return TransportToolAxis(Matrix3::Identity(), axis);
}

double ArcSweep(const Vector3& u0, const Vector3& u1, const Vector3& n) {
  double angle = std::atan2(n.dot(u0.cross(u1)), u0.dot(u1));  // (−π, π]
  if (angle <= 0) angle += 2 * std::numbers::pi;               // (0, 2π]
  return angle;
}

namespace {

// The component of v perpendicular to the unit vector n.
Vector3 InPlane(const Vector3& v, const Vector3& n) { return v - n * n.dot(v); }

}  // namespace

double ArcRadiusAt(const Arc& arc, const Vector3& p) {
  return InPlane(p - arc.center, arc.normal).norm();
}

bool InterpolateArc(const Arc& arc, double tolerance, std::size_t max_points,
                    std::vector<ArcPoint>* points) {
  points->clear();
  const Vector3 u0 = InPlane(arc.start - arc.center, arc.normal);
  const Vector3 u1 = InPlane(arc.end - arc.center, arc.normal);
  const double r0 = u0.norm();
  const double r1 = u1.norm();
  const double h0 = arc.normal.dot(arc.start - arc.center);
  const double h1 = arc.normal.dot(arc.end - arc.center);
  const double radius = std::max(r0, r1);
  // A chord of angle Δ on radius r deviates r·(1 − cos(Δ/2)) from the arc.
  double step = std::numbers::pi / 2;
  if (tolerance < radius) step = std::min(step, 2.0 * std::acos(1.0 - tolerance / radius));
  const double segments = std::ceil(arc.sweep / step - 1e-9);
  if (!(segments >= 1)) return true;  // nothing between start and end
  if (segments - 1 > static_cast<double>(max_points)) return false;
  const int count = static_cast<int>(segments);
  const Vector3 e0 = u0 / r0;
  points->reserve(static_cast<std::size_t>(count - 1));
  for (int i = 1; i < count; ++i) {
    const double t = static_cast<double>(i) / count;
    const Vector3 direction = AxisAngle(arc.normal, arc.sweep * t) * e0;
    ArcPoint point;
    point.p = arc.center + direction * (r0 + (r1 - r0) * t) + arc.normal * (h0 + (h1 - h0) * t);
    point.fraction = t;
    points->push_back(point);
  }
  return true;
}

}  // namespace cellpath::core::internal
