#include "core/toolpath/apt_cl.h"

#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "core/common/input_ranges.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core {
namespace {

using internal::Quote;
using internal::Trim;

// Records read from the text: continuation lines joined, comments cut.
struct Record {
  int line = 0;      // first line of the record
  std::string text;  // without comment and continuation marks
};

// Records that do not move the tool. END closes a program section (the records after it
// are read); FINI, the end of the CL data, is handled in Execute.
constexpr std::array<absl::string_view, 19> kSkippedRecords = {
    "TOOL PATH", "TLDATA", "PAINT",  "SPINDL", "COOLNT",     "LOADTL", "LOAD",
    "SELCTL",    "CUTTER", "TOOLNO", "MACHIN", "PARTNO",     "PPRINT", "OPSTOP",
    "STOP",      "DELAY",  "MULTAX", "END",    "END-OF-PATH"};

struct Refusal {
  absl::string_view major;
  const char* reason;
};

constexpr std::array<Refusal, 6> kRefusedRecords = {{
    {"CYCLE", "canned cycles are not supported"},
    {"CUTCOM", "cutter compensation changes the path; write centerline data"},
    {"GODLTA", "incremental moves are not supported"},
    {"GOHOME", "moves to the machine home are not supported"},
    {"RETRCT", "retract moves are not supported"},
    {"INSERT", "inserted NC text is not supported"},
}};

// NX's note after the last record, e.g. "Tool Path Listing has 388 lines."
bool IsNxListingNote(absl::string_view text) {
  constexpr absl::string_view kPrefix = "Tool Path Listing has ";
  constexpr absl::string_view kSuffix = " lines.";
  if (!absl::StartsWith(text, kPrefix) || !absl::EndsWith(text, kSuffix)) return false;
  const absl::string_view count =
      text.substr(kPrefix.size(), text.size() - kPrefix.size() - kSuffix.size());
  if (count.empty()) return false;
  for (char c : count) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

class AptParser {
 public:
  AptParser(const std::string& source, const ToolpathReadOptions& options)
      : options_(options), poller_(options.interrupt, 256) {
    toolpath_.source = source;
    toolpath_.frame = "workpiece";
  }

  absl::StatusOr<Toolpath> Parse(absl::string_view text) {
    if (absl::Status s = internal::ValidateReadOptions(options_); !s.ok()) return s;
    if (absl::Status s = internal::CheckTextSize(text, toolpath_.source, kMaxAptClBytes); !s.ok()) {
      return s;
    }
    std::vector<Record> records;
    if (absl::Status s = SplitRecords(text, &records); !s.ok()) return s;
    if (absl::Status s = InitialUnit(records); !s.ok()) return s;
    for (const Record& record : records) {
      line_ = record.line;
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      if (absl::Status s = Execute(record.text); !s.ok()) return s;
    }
    if (circle_) {
      return absl::InvalidArgumentError(
          absl::StrCat(toolpath_.source, ":", circle_->line,
                       ": CIRCLE is not followed by a GOTO to its end point"));
    }
    if (toolpath_.waypoints.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ": has no GOTO moves"));
    }
    return std::move(toolpath_);
  }

 private:
  struct Circle {
    int line = 0;
    Vector3 center;
    Vector3 normal;  // the arc turns right-handedly about it
    double radius = 0;
  };

  absl::Status Error(absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line_, ": ", message));
  }

  absl::Status SplitRecords(absl::string_view text, std::vector<Record>* records) {
    internal::LineSplitter lines(text);
    absl::string_view line;
    Record pending;
    bool continued = false;
    while (lines.Next(&line)) {
      line_ = lines.line_number();
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      if (absl::Status s = internal::CheckLine(toolpath_.source, line_, line, kMaxAptClLines,
                                               kMaxAptClLineBytes);
          !s.ok()) {
        return s;
      }
      if (const std::size_t comment = line.find("$$"); comment != absl::string_view::npos) {
        line = line.substr(0, comment);
      }
      line = Trim(line);
      if (line.empty()) continue;
      const bool continues = line.back() == '$';
      if (continues) line = Trim(line.substr(0, line.size() - 1));
      if (!continued) {
        pending.line = line_;
        pending.text.clear();
      }
      if (pending.text.size() + line.size() > kMaxAptClRecordBytes) {
        return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", pending.line,
                                                       ": record is longer than the limit of ",
                                                       kMaxAptClRecordBytes, " bytes"));
      }
      pending.text.append(line.data(), line.size());
      continued = continues;
      if (!continued) records->push_back(std::move(pending));
    }
    if (continued) {
      return absl::InvalidArgumentError(
          absl::StrCat(toolpath_.source, ":", pending.line,
                       ": record continues ('$' at the end of a line) but the file ends"));
    }
    return absl::OkStatus();
  }

  // Splits "MAJOR/args" into the upper-case major word and the trimmed fields.
  static void SplitRecord(absl::string_view text, std::string* major,
                          std::vector<absl::string_view>* fields) {
    const std::size_t slash = text.find('/');
    *major = absl::AsciiStrToUpper(Trim(text.substr(0, slash)));
    fields->clear();
    if (slash == absl::string_view::npos) return;
    for (absl::string_view field : absl::StrSplit(text.substr(slash + 1), ',')) {
      fields->push_back(Trim(field));
    }
  }

  // The length unit before the first UNITS record (apt_cl.h).
  absl::Status InitialUnit(const std::vector<Record>& records) {
    std::optional<LengthUnit> found;
    int found_line = 0;
    std::string major;
    std::vector<absl::string_view> fields;
    for (const Record& record : records) {
      SplitRecord(record.text, &major, &fields);
      if (major == "UNITS") break;
      if (major != "FEDRAT") continue;
      for (absl::string_view field : fields) {
        const std::string word = absl::AsciiStrToUpper(field);
        std::optional<LengthUnit> unit;
        if (word == "IPM" || word == "IPR") unit = LengthUnit::kIn;
        if (word == "MMPM" || word == "MMPR") unit = LengthUnit::kMm;
        if (!unit) continue;
        if (found && *found != *unit) {
          line_ = record.line;
          return Error(absl::StrCat("FEDRAT ", Quote(field),
                                    " disagrees with the FEDRAT unit on line ", found_line,
                                    " and no UNITS record says the length unit; add UNITS/MM or "
                                    "UNITS/INCHES"));
        }
        if (!found) {
          found = unit;
          found_line = record.line;
        }
      }
    }
    unit_ = found.value_or(options_.default_length_unit);
    return absl::OkStatus();
  }

  absl::Status Number(absl::string_view record, std::size_t index, absl::string_view field,
                      double* value) const {
    absl::string_view text = field;
    if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') {
      text.remove_prefix(1);
    }
    const char* first = text.data();
    const char* last = text.data() + text.size();
    const auto [end, error] =
        text.empty() ? std::from_chars_result{first, std::errc::invalid_argument}
                     : std::from_chars(first, last, *value, std::chars_format::general);
    if (error == std::errc::result_out_of_range && end == last) {
      return Error(absl::StrCat(record, " field ", index + 1, " is out of range: ", Quote(field)));
    }
    if (error != std::errc() || end != last) {
      return Error(absl::StrCat(record, " field ", index + 1, " is not a number: ", Quote(field)));
    }
    if (!std::isfinite(*value)) {
      return Error(
          absl::StrCat(record, " field ", index + 1, " must be finite, got ", Quote(field)));
    }
    if (std::fpclassify(*value) == FP_SUBNORMAL) {
      return Error(absl::StrCat(record, " field ", index + 1,
                                " must not be a denormal number, got ", Quote(field)));
    }
    return absl::OkStatus();
  }

  // The unit of lengths in the records now.
  InputUnit LengthUnitNow() const {
    return InputUnit{Scale(), internal::LengthUnitName(unit_).data()};
  }

  // InvalidArgumentError "<record> <what> <violation>" when `value` (in the file's current
  // length unit) is outside `range`.
  absl::Status CheckLength(absl::string_view record, absl::string_view what, double value,
                           const InputRange& range) const {
    const std::string v = RangeViolation(value, range, LengthUnitNow());
    if (v.empty()) return absl::OkStatus();
    return Error(absl::StrCat(record, " ", what, " ", v));
  }

  // The numbers of a record with at most kMaxFields fields (the callers check the count).
  static constexpr std::size_t kMaxFields = 11;
  using Values = std::array<double, kMaxFields>;
  absl::Status Numbers(absl::string_view record, const std::vector<absl::string_view>& fields,
                       Values* values) const {
    for (std::size_t i = 0; i < fields.size() && i < kMaxFields; ++i) {
      if (absl::Status s = Number(record, i, fields[i], &(*values)[i]); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

  // x, y, z of a point (values[first..first + 2]), each within the coordinate range.
  absl::Status CheckPoint(absl::string_view record, const Values& v, std::size_t first) const {
    for (std::size_t k = 0; k < 3; ++k) {
      const char name[2] = {"xyz"[k], '\0'};
      if (absl::Status s = CheckLength(record, name, v[first + k], kCoordinateRange); !s.ok()) {
        return s;
      }
    }
    return absl::OkStatus();
  }

  // A unit vector from (i, j, k) as a file gives it: normalized when close to unit length.
  absl::Status UnitVector(absl::string_view what, const Vector3& v, Vector3* unit) const {
    const double norm = v.norm();
    if (!(std::abs(norm - 1.0) <= kToolAxisNormTolerance)) {
      return Error(absl::StrCat(what, " (", v.x(), ", ", v.y(), ", ", v.z(), ") has length ", norm,
                                ", not 1 within ", kToolAxisNormTolerance));
    }
    *unit = v / norm;
    return absl::OkStatus();
  }

  double Scale() const { return internal::MetresPer(unit_); }

  Vector3 ToOutputPoint(const Vector3& p) const {
    return options_.apt_apply_msys ? Vector3(msys_origin_ + msys_R_ * p) : p;
  }
  Vector3 ToOutputVector(const Vector3& v) const {
    return options_.apt_apply_msys ? Vector3(msys_R_ * v) : v;
  }

  absl::Status Execute(absl::string_view text) {
    if (IsNxListingNote(text)) return absl::OkStatus();
    std::string major;
    std::vector<absl::string_view> fields;
    SplitRecord(text, &major, &fields);
    if (major.empty()) return Error(absl::StrCat("record has no name: ", Quote(text)));
    if (fini_line_ != 0) {
      return Error(absl::StrCat("record after the end of the CL data (FINI on line ", fini_line_,
                                "): ", Quote(text)));
    }
    if (major == "FINI") {
      fini_line_ = line_;
      return absl::OkStatus();
    }
    if (major == "GOTO" || major == "FROM") return Goto(major, text, fields);
    if (major == "FEDRAT") return Fedrat(text, fields);
    if (major == "RAPID") {
      if (!fields.empty()) return Error(absl::StrCat("RAPID takes no arguments: ", Quote(text)));
      rapid_ = true;
      return absl::OkStatus();
    }
    if (major == "UNITS") return Units(text, fields);
    if (major == "MSYS") return Msys(text, fields);
    if (major == "CIRCLE") return CircleRecord(text, fields);
    for (absl::string_view skipped : kSkippedRecords) {
      if (major == skipped) return absl::OkStatus();
    }
    for (const Refusal& refusal : kRefusedRecords) {
      if (major == refusal.major) {
        return Error(absl::StrCat("unsupported record ", Quote(major), " (", refusal.reason, ")"));
      }
    }
    return Error(absl::StrCat("unknown record ", Quote(major), ": ", Quote(text)));
  }

  absl::Status Goto(const std::string& major, absl::string_view text,
                    const std::vector<absl::string_view>& fields) {
    if (fields.size() != 3 && fields.size() != 6) {
      return Error(absl::StrCat(major, " needs 3 numbers (x,y,z) or 6 (x,y,z,i,j,k), got ",
                                fields.size(), ": ", Quote(text)));
    }
    Values v{};
    if (absl::Status s = Numbers(major, fields, &v); !s.ok()) return s;
    if (absl::Status s = CheckPoint(major, v, 0); !s.ok()) return s;
    const Vector3 p = ToOutputPoint(Vector3(v[0], v[1], v[2]) * Scale());
    Vector3 axis = axis_given_ ? axis_ : ToOutputVector(Vector3::UnitZ());
    if (fields.size() == 6) {
      Vector3 unit = Vector3::UnitZ();
      if (absl::Status s = UnitVector("tool axis", Vector3(v[3], v[4], v[5]), &unit); !s.ok()) {
        return s;
      }
      axis = ToOutputVector(unit);
    }
    if (circle_) {
      if (absl::Status s = ArcPoints(p, axis); !s.ok()) return s;
    }
    if (absl::Status s = AddWaypoint(p, axis, line_); !s.ok()) return s;
    rapid_ = false;
    return absl::OkStatus();
  }

  absl::Status AddWaypoint(const Vector3& p, const Vector3& axis, int line) {
    if (toolpath_.waypoints.size() >= kMaxAptClWaypoints) {
      return absl::ResourceExhaustedError(absl::StrCat(toolpath_.source, ":", line,
                                                       ": more than the limit of ",
                                                       kMaxAptClWaypoints, " waypoints"));
    }
    if (!p.allFinite() || !axis.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(
          toolpath_.source, ":", line, ": the pose is out of range (numbers too large)"));
    }
    for (int k = 0; k < 3; ++k) {
      // The MCS mapped to the absolute frame (apt_apply_msys) may move a point out.
      if (std::string v = RangeViolation(p[k] / Scale(), kCoordinateRange, LengthUnitNow());
          !v.empty()) {
        return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line, ": the pose's ",
                                                       std::string(1, "xyz"[k]), " ", v));
      }
    }
    Waypoint waypoint;
    waypoint.p = p;
    // The spin carries over from the previous waypoint (parallel transport, apt_cl.h).
    waypoint.R = toolpath_.waypoints.empty()
                     ? internal::RotationFromToolAxis(axis)
                     : internal::TransportToolAxis(toolpath_.waypoints.back().R, axis);
    waypoint.rapid = rapid_;
    waypoint.feed = rapid_ ? options_.rapid_feed : feed_;
    waypoint.source_line = line;
    toolpath_.waypoints.push_back(waypoint);
    position_ = p;
    axis_ = axis;
    axis_given_ = true;
    return absl::OkStatus();
  }

  // The points of the pending CIRCLE up to (not including) its end `end`.
  absl::Status ArcPoints(const Vector3& end, const Vector3& end_axis) {
    const Circle circle = *circle_;
    circle_.reset();
    internal::Arc arc{position_, end, circle.center, circle.normal, 0};
    const double r0 = internal::ArcRadiusAt(arc, position_);
    const double r1 = internal::ArcRadiusAt(arc, end);
    if (!(r0 > 1e-9 && r1 > 1e-9 && std::isfinite(r0) && std::isfinite(r1))) {
      return Error(absl::StrCat("the CIRCLE on line ", circle.line,
                                " starts or ends at its centre or out of range"));
    }
    const double allowed = 1e-5 + 0.01 * circle.radius;
    if (std::abs(r0 - circle.radius) > allowed || std::abs(r1 - circle.radius) > allowed) {
      return Error(absl::StrCat("the CIRCLE on line ", circle.line,
                                " does not pass through its start and this end point: radius ",
                                circle.radius / Scale(), ", the start is ", r0 / Scale(),
                                " and the end ", r1 / Scale(), " from the centre [",
                                internal::LengthUnitName(unit_), "]"));
    }
    Vector3 u0 = position_ - circle.center, u1 = end - circle.center;
    u0 -= circle.normal * circle.normal.dot(u0);
    u1 -= circle.normal * circle.normal.dot(u1);
    arc.sweep = internal::ArcSweep(u0, u1, circle.normal);
    std::vector<internal::ArcPoint> points;
    const std::size_t room = kMaxAptClWaypoints - toolpath_.waypoints.size();
    if (!internal::InterpolateArc(arc, options_.arc_tolerance, room, &points)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          toolpath_.source, ":", circle.line, ": the CIRCLE needs more than the limit of ",
          kMaxAptClWaypoints, " waypoints at arc_tolerance ", options_.arc_tolerance, " m"));
    }
    const Vector3 start_axis = axis_;
    if (start_axis.dot(end_axis) < -1.0 + 1e-9) {
      return Error(absl::StrCat("the tool axis reverses along the CIRCLE on line ", circle.line,
                                " (no unique way to turn it)"));
    }
    for (const internal::ArcPoint& point : points) {
      const Vector3 axis = Slerp(start_axis, end_axis, point.fraction).normalized();
      if (absl::Status s = AddWaypoint(point.p, axis, circle.line); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

  absl::Status CircleRecord(absl::string_view text, const std::vector<absl::string_view>& fields) {
    for (absl::string_view field : fields) {
      if (absl::AsciiStrToUpper(field) == "TIMES") {
        return Error("CIRCLE with TIMES (helix turns) is not supported");
      }
    }
    if (fields.size() < 7 || fields.size() > 11) {
      return Error(absl::StrCat("CIRCLE needs 7 to 11 numbers (x,y,z,i,j,k,r[,t,f,d,e]), got ",
                                fields.size(), ": ", Quote(text)));
    }
    if (circle_) {
      return Error(absl::StrCat("CIRCLE follows the CIRCLE on line ", circle_->line,
                                " before its end point GOTO"));
    }
    if (toolpath_.waypoints.empty()) return Error("CIRCLE before the first GOTO (no start point)");
    Values v{};
    if (absl::Status s = Numbers("CIRCLE", fields, &v); !s.ok()) return s;
    Vector3 axis = Vector3::UnitZ();
    if (absl::Status s = UnitVector("CIRCLE axis", Vector3(v[3], v[4], v[5]), &axis); !s.ok()) {
      return s;
    }
    if (!(v[6] > 0))
      return Error(absl::StrCat("CIRCLE radius must be > 0, got ", Quote(fields[6])));
    if (absl::Status s = CheckPoint("CIRCLE centre", v, 0); !s.ok()) return s;
    if (absl::Status s = CheckLength("CIRCLE", "radius", v[6], kPrimitiveSizeRange); !s.ok()) {
      return s;
    }
    Circle circle;
    circle.line = line_;
    circle.center = ToOutputPoint(Vector3(v[0], v[1], v[2]) * Scale());
    axis = ToOutputVector(axis);
    circle.normal = options_.apt_circle_sense == AptCircleSense::kClockwise ? Vector3(-axis) : axis;
    circle.radius = v[6] * Scale();
    circle_ = circle;
    return absl::OkStatus();
  }

  absl::Status Fedrat(absl::string_view text, const std::vector<absl::string_view>& fields) {
    std::optional<double> value;
    std::optional<LengthUnit> unit;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string word = absl::AsciiStrToUpper(fields[i]);
      if (word == "IPM") {
        unit = LengthUnit::kIn;
      } else if (word == "MMPM") {
        unit = LengthUnit::kMm;
      } else if (word == "IPR" || word == "MMPR") {
        return Error(absl::StrCat("feed per revolution is not supported: ", Quote(text)));
      } else if (!word.empty() && absl::ascii_isalpha(static_cast<unsigned char>(word[0])) &&
                 word != "NAN" && word != "INF" && word != "INFINITY") {
        return Error(absl::StrCat("unsupported FEDRAT word ", Quote(fields[i]), ": ", Quote(text)));
      } else {
        if (value) return Error(absl::StrCat("FEDRAT has two numbers: ", Quote(text)));
        double number = 0;
        if (absl::Status s = Number("FEDRAT", i, fields[i], &number); !s.ok()) return s;
        value = number;
      }
    }
    if (!value) return Error(absl::StrCat("FEDRAT has no feed value: ", Quote(text)));
    if (!(*value > 0)) return Error(absl::StrCat("FEDRAT must be > 0: ", Quote(text)));
    const LengthUnit feed_unit = unit.value_or(unit_);
    const std::string unit_name = absl::StrCat(internal::LengthUnitName(feed_unit), "/min");
    const InputUnit per_minute{internal::MetresPer(feed_unit) / internal::kSecondsPerMinute,
                               unit_name.c_str()};
    if (std::string v = RangeViolation(*value, kFeedRange, per_minute); !v.empty()) {
      return Error(absl::StrCat("FEDRAT ", v, ": ", Quote(text)));
    }
    feed_ = *value * internal::MetresPer(feed_unit) / internal::kSecondsPerMinute;
    return absl::OkStatus();
  }

  absl::Status Units(absl::string_view text, const std::vector<absl::string_view>& fields) {
    const std::string word = fields.size() == 1 ? absl::AsciiStrToUpper(fields[0]) : "";
    if (word == "INCHES" || word == "INCH") {
      unit_ = LengthUnit::kIn;
    } else if (word == "MM") {
      unit_ = LengthUnit::kMm;
    } else {
      return Error(absl::StrCat("UNITS must be INCHES or MM: ", Quote(text)));
    }
    return absl::OkStatus();
  }

  absl::Status Msys(absl::string_view text, const std::vector<absl::string_view>& fields) {
    if (fields.size() != 9) {
      return Error(absl::StrCat("MSYS needs 9 numbers (origin, x axis, y axis), got ",
                                fields.size(), ": ", Quote(text)));
    }
    Values v{};
    if (absl::Status s = Numbers("MSYS", fields, &v); !s.ok()) return s;
    if (absl::Status s = CheckPoint("MSYS origin", v, 0); !s.ok()) return s;
    Vector3 x_axis = Vector3::UnitX(), y_axis = Vector3::UnitY();
    if (absl::Status s = UnitVector("MSYS x axis", Vector3(v[3], v[4], v[5]), &x_axis); !s.ok()) {
      return s;
    }
    if (absl::Status s = UnitVector("MSYS y axis", Vector3(v[6], v[7], v[8]), &y_axis); !s.ok()) {
      return s;
    }
    if (std::abs(x_axis.dot(y_axis)) > kToolAxisNormTolerance) {
      return Error(absl::StrCat("MSYS x and y axes are not perpendicular: ", Quote(text)));
    }
    // Re-orthogonalize (Gram–Schmidt) so that R is a rotation.
    y_axis = (y_axis - x_axis * x_axis.dot(y_axis)).normalized();
    // Later poses map through the new MSYS; the origin is in the file's current unit.
    msys_R_.col(0) = x_axis;
    msys_R_.col(1) = y_axis;
    msys_R_.col(2) = x_axis.cross(y_axis);
    msys_origin_ = Vector3(v[0], v[1], v[2]) * Scale();
    return absl::OkStatus();
  }

  const ToolpathReadOptions& options_;
  InterruptPoller poller_;
  Toolpath toolpath_;
  int line_ = 0;
  LengthUnit unit_ = LengthUnit::kMm;
  std::optional<double> feed_;  // [m/s]
  bool rapid_ = false;
  Vector3 position_ = Vector3::Zero();  // of the last waypoint [m], output frame
  Vector3 axis_ = Vector3::UnitZ();     // tool axis of the last waypoint, output frame
  bool axis_given_ = false;             // false before the first waypoint (axis: MCS +z)
  std::optional<Circle> circle_;
  int fini_line_ = 0;  // line of the FINI record, 0 before it
  Matrix3 msys_R_ = Matrix3::Identity();
  Vector3 msys_origin_ = Vector3::Zero();
};

}  // namespace

absl::StatusOr<Toolpath> ParseAptCl(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options) {
  return AptParser(source, options).Parse(absl::string_view(text.data(), text.size()));
}

absl::StatusOr<Toolpath> ReadAptCl(const std::string& path, const ToolpathReadOptions& options) {
  return ReadToolpath(path, ToolpathFormat::kAptCl, options);
}

}  // namespace cellpath::core
