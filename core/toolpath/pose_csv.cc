#include "core/toolpath/pose_csv.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/toolpath/toolpath_reader_internal.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {
namespace {

constexpr double kMmToM = 1e-3;
constexpr double kDegToRad = std::numbers::pi / 180.0;

enum Column { kX = 0, kY, kZ, kAlpha, kBeta, kGamma, kFeed, kColumnCount };

constexpr std::array<absl::string_view, kColumnCount> kColumnNames = {
    "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg", "feed_mm_per_s"};

// The accepted range of each column (core/common/input_ranges.h) and its unit.
struct ColumnRange {
  InputRange range;
  InputUnit unit;
};
constexpr std::array<ColumnRange, kColumnCount> kColumnRanges = {{
    {kCoordinateRange, kUnitMm},
    {kCoordinateRange, kUnitMm},
    {kCoordinateRange, kUnitMm},
    {kAngleRange, kUnitDeg},
    {kAngleRange, kUnitDeg},
    {kAngleRange, kUnitDeg},
    {kFeedRange, kUnitMmPerS},
}};

constexpr std::array<absl::string_view, 5> kDirectiveKeys = {
    "feed_mm_per_s", "tolerance_mm", "angular_tolerance_deg", "frame", "as_programmed"};

using internal::Quote;
using internal::Trim;

enum class NumberError { kNone, kNotANumber, kOutOfRange };

// Parses a whole field as a decimal or scientific number (a leading '+' allowed). NaN and
// infinities parse (the caller rejects them with a clearer message).
NumberError ParseNumber(absl::string_view field, double* value) {
  if (field.size() > 1 && field[0] == '+' && field[1] != '-' && field[1] != '+') {
    field.remove_prefix(1);
  }
  if (field.empty()) return NumberError::kNotANumber;
  const char* first = field.data();
  const char* last = field.data() + field.size();
  const auto [end, error] = std::from_chars(first, last, *value, std::chars_format::general);
  if (error == std::errc::result_out_of_range && end == last) return NumberError::kOutOfRange;
  if (error != std::errc() || end != last) return NumberError::kNotANumber;
  return NumberError::kNone;
}

bool IsIdentifierStart(char c) { return absl::ascii_isalpha(static_cast<unsigned char>(c)); }

bool IsIdentifierChar(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_';
}

class Parser {
 public:
  Parser(const std::string& source, const Interrupt* interrupt) : poller_(interrupt, 256) {
    toolpath_.source = source;
  }

  absl::StatusOr<Toolpath> Parse(absl::string_view text) {
    if (text.size() > kMaxPoseCsvBytes) {
      return absl::ResourceExhaustedError(absl::StrCat(toolpath_.source, ": is ", text.size(),
                                                       " bytes, more than the limit of ",
                                                       kMaxPoseCsvBytes, " bytes"));
    }
    constexpr absl::string_view kBom = "\xEF\xBB\xBF";
    if (text.substr(0, kBom.size()) == kBom) text.remove_prefix(kBom.size());

    std::size_t position = 0;
    while (position < text.size()) {
      std::size_t end = text.find('\n', position);
      if (end == absl::string_view::npos) end = text.size();
      absl::string_view line = text.substr(position, end - position);
      position = end + 1;
      ++line_;
      if (static_cast<std::size_t>(line_) > kMaxPoseCsvLines) {
        return absl::ResourceExhaustedError(absl::StrCat(
            toolpath_.source, ": has more than the limit of ", kMaxPoseCsvLines, " lines"));
      }
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line.size() > kMaxPoseCsvLineBytes) {
        return Error(absl::StrCat("line is ", line.size(), " bytes long, more than the limit of ",
                                  kMaxPoseCsvLineBytes));
      }
      if (absl::Status status = ParseLine(line); !status.ok()) return status;
    }
    if (toolpath_.waypoints.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ": has no poses"));
    }
    return std::move(toolpath_);
  }

 private:
  absl::Status Error(absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line_, ": ", message));
  }

  absl::Status ParseLine(absl::string_view line) {
    const absl::string_view trimmed = Trim(line);
    if (trimmed.empty()) return absl::OkStatus();
    if (trimmed.front() == '#') return ParseComment(trimmed.substr(1));
    std::vector<absl::string_view> fields = absl::StrSplit(trimmed, ',');
    for (absl::string_view& field : fields) field = Trim(field);
    if (IsHeaderRow(fields)) return ParseHeader(fields);
    return ParseRow(fields);
  }

  absl::Status ParseComment(absl::string_view comment) {
    comment = Trim(comment);
    // A directive is `key: value` with key a single word; anything else is free text.
    if (comment.empty() || !IsIdentifierStart(comment.front())) return absl::OkStatus();
    std::size_t key_end = 0;
    while (key_end < comment.size() && IsIdentifierChar(comment[key_end])) ++key_end;
    const absl::string_view key = comment.substr(0, key_end);
    absl::string_view rest = Trim(comment.substr(key_end));
    if (rest.empty() || rest.front() != ':') return absl::OkStatus();
    const absl::string_view value = Trim(rest.substr(1));

    std::size_t index = 0;
    while (index < kDirectiveKeys.size() && kDirectiveKeys[index] != key) ++index;
    if (index == kDirectiveKeys.size()) {
      return Error(absl::StrCat("unknown directive ", Quote(key),
                                " (known: ", absl::StrJoin(kDirectiveKeys, ", "), ")"));
    }
    if (directive_lines_[index] != 0) {
      return Error(absl::StrCat("directive '", key, "' given twice (first on line ",
                                directive_lines_[index], ")"));
    }
    directive_lines_[index] = line_;

    if (key == "frame") {
      if (value != "base" && value != "workpiece") {
        return Error(absl::StrCat("frame must be 'base' or 'workpiece', got ", Quote(value)));
      }
      toolpath_.frame = std::string(value);
      return absl::OkStatus();
    }
    if (key == "as_programmed") {
      if (value != "true" && value != "false") {
        return Error(absl::StrCat("as_programmed must be 'true' or 'false', got ", Quote(value)));
      }
      toolpath_.as_programmed = value == "true";
      return absl::OkStatus();
    }
    const ColumnRange range = key == "feed_mm_per_s" ? ColumnRange{kFeedRange, kUnitMmPerS}
                              : key == "tolerance_mm"
                                  ? ColumnRange{kToleranceRange, kUnitMm}
                                  : ColumnRange{kAngularToleranceRange, kUnitDeg};
    double number = 0;
    if (absl::Status status = ParseInRange(key, value, range, &number); !status.ok()) {
      return status;
    }
    if (key == "feed_mm_per_s") {
      toolpath_.feed = number * kMmToM;
    } else if (key == "tolerance_mm") {
      toolpath_.tolerance = number * kMmToM;
    } else {
      toolpath_.angular_tolerance = number * kDegToRad;
    }
    return absl::OkStatus();
  }

  // A header row: every field a word starting with a letter that is not a number ("nan").
  static bool IsHeaderRow(const std::vector<absl::string_view>& fields) {
    for (absl::string_view field : fields) {
      double unused = 0;
      if (field.empty() || !IsIdentifierStart(field.front()) ||
          ParseNumber(field, &unused) != NumberError::kNotANumber) {
        return false;
      }
    }
    return true;
  }

  absl::Status ParseHeader(const std::vector<absl::string_view>& fields) {
    if (header_line_ != 0) {
      return Error(absl::StrCat("a second header row (the header is on line ", header_line_, ")"));
    }
    if (!toolpath_.waypoints.empty()) {
      return Error(absl::StrCat("the header row must come before the first pose (line ",
                                toolpath_.waypoints.front().source_line, ")"));
    }
    std::array<int, kColumnCount> seen_at{};  // 1-based column of each name, 0: absent
    columns_.clear();
    for (std::size_t i = 0; i < fields.size(); ++i) {
      std::size_t column = 0;
      while (column < kColumnCount && kColumnNames[column] != fields[i]) ++column;
      if (column == kColumnCount) {
        return Error(absl::StrCat("unknown column ", Quote(fields[i]),
                                  " (known: ", absl::StrJoin(kColumnNames, ", "), ")"));
      }
      if (seen_at[column] != 0) {
        return Error(absl::StrCat("column '", kColumnNames[column], "' appears twice (columns ",
                                  seen_at[column], " and ", i + 1, ")"));
      }
      seen_at[column] = static_cast<int>(i + 1);
      columns_.push_back(static_cast<Column>(column));
    }
    for (int column = kX; column <= kGamma; ++column) {
      if (seen_at[column] == 0) {
        return Error(absl::StrCat("the header lacks column '", kColumnNames[column], "'"));
      }
    }
    header_line_ = line_;
    return absl::OkStatus();
  }

  absl::Status ParseRow(const std::vector<absl::string_view>& fields) {
    if (header_line_ != 0) {
      if (fields.size() != columns_.size()) {
        return Error(absl::StrCat("expected ", columns_.size(),
                                  " columns as in the header on line ", header_line_, ", got ",
                                  fields.size()));
      }
    } else if (fields.size() != 6 && fields.size() != 7) {
      return Error(absl::StrCat("expected 6 or 7 columns, got ", fields.size()));
    }

    std::array<double, kColumnCount> values{};
    std::optional<double> feed;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const Column column = header_line_ != 0 ? columns_[i] : static_cast<Column>(i);
      const absl::string_view name = kColumnNames[column];
      const absl::string_view field = fields[i];
      if (column == kFeed) {
        if (field.empty()) continue;  // no feed given on this row
        double value = 0;
        if (absl::Status status = ParseInRange(name, field, kColumnRanges[column], &value);
            !status.ok()) {
          return status;
        }
        feed = value * kMmToM;
        continue;
      }
      if (field.empty()) return Error(absl::StrCat("field '", name, "' is empty"));
      if (absl::Status status = ParseInRange(name, field, kColumnRanges[column], &values[column]);
          !status.ok()) {
        return status;
      }
    }

    PoseVector r;
    r.x = values[kX] * kMmToM;
    r.y = values[kY] * kMmToM;
    r.z = values[kZ] * kMmToM;
    r.alpha = values[kAlpha] * kDegToRad;
    r.beta = values[kBeta] * kDegToRad;
    r.gamma = values[kGamma] * kDegToRad;
    const Isometry3 X = PoseFromVector(r);
    Waypoint waypoint;
    waypoint.p = X.translation();
    waypoint.R = X.linear();
    waypoint.gamma = r.gamma;
    waypoint.feed = feed;
    waypoint.source_line = line_;
    toolpath_.waypoints.push_back(waypoint);
    return absl::OkStatus();
  }

  absl::Status ParseFinite(absl::string_view name, absl::string_view field, double* value) const {
    switch (ParseNumber(field, value)) {
      case NumberError::kNotANumber:
        return Error(absl::StrCat("field '", name, "' is not a number: ", Quote(field)));
      case NumberError::kOutOfRange:
        return Error(absl::StrCat("field '", name, "' is out of range: ", Quote(field)));
      case NumberError::kNone:
        break;
    }
    if (!std::isfinite(*value)) {
      return Error(absl::StrCat("field '", name, "' must be finite, got ", Quote(field)));
    }
    return absl::OkStatus();
  }

  // A finite number within `range` (its unit: the column's or directive's).
  absl::Status ParseInRange(absl::string_view name, absl::string_view field,
                            const ColumnRange& range, double* value) const {
    if (absl::Status status = ParseFinite(name, field, value); !status.ok()) return status;
    const std::string violation = RangeViolation(*value, range.range, range.unit);
    if (!violation.empty()) return Error(absl::StrCat(name, " ", violation));
    return absl::OkStatus();
  }

  InterruptPoller poller_;
  Toolpath toolpath_;
  int line_ = 0;
  int header_line_ = 0;
  std::vector<Column> columns_;
  std::array<int, kDirectiveKeys.size()> directive_lines_{};
};

}  // namespace

absl::StatusOr<Toolpath> ParsePoseCsv(std::string_view text, const std::string& source,
                                      const Interrupt* interrupt) {
  // Debian's abseil has its own string_view type (not std::string_view).
  return Parser(source, interrupt).Parse(absl::string_view(text.data(), text.size()));
}

absl::StatusOr<Toolpath> ReadPoseCsv(const std::string& path) {
  return ReadToolpath(path, ToolpathFormat::kPoseCsv);
}

}  // namespace cellpath::core
