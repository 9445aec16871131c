#include "core/toolpath/apt_cl.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "core/common/input_ranges.h"
#include "core/toolpath/apt_cl_records.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core {
namespace {

using internal::Quote;
using internal::Trim;

// Records that do not move the tool, skipped with one note per word (its count and first
// lines) saying what it is. END, STOP, OPSTOP, DELAY, the tool records, MSYS and FINI are
// read (Execute).
struct Skipped {
  absl::string_view major;
  const char* meaning;
  bool warning;
};

constexpr std::array<Skipped, 12> kSkippedRecords = {{
    {"PAINT", "display settings of the CAM system", false},
    {"SPINDL", "spindle speed and sense (the motion does not depend on them)", false},
    {"COOLNT", "coolant on or off", false},
    {"PPRINT", "text for the operator's display", false},
    {"PARTNO", "the part's name", false},
    {"MACHIN", "the post-processor's machine", false},
    {"MULTAX", "multi-axis output on or off (each GOTO's tool axis is read either way)", false},
    {"END-OF-PATH", "the end of one operation's path", false},
    {"SEQNO", "block numbering of the NC program", false},
    {"CLRSRF", "the CAM system's clearance plane (the moves to it are GOTOs, read as such)", false},
    {"AUXFUN", "an auxiliary (M) function for the machine, not read here", true},
    {"OPSKIP", "optional block skip: every move is read as programmed, none skipped", true},
}};

struct Refusal {
  absl::string_view major;
  const char* reason;
};

constexpr std::array<Refusal, 15> kRefusedRecords = {{
    {"CUTCOM", "cutter compensation changes the path; write centerline data"},
    {"GODLTA", "incremental moves are not supported"},
    {"GOHOME", "moves to the machine home are not supported"},
    {"RETRCT", "retract moves are not supported"},
    {"INSERT",
     "the NC text it passes to the machine is not read here and may move or stop the machine"},
    {"PREFUN", "a preparatory (G) function may change the motion; it is not read here"},
    {"ROTABL", "rotary table moves are not supported"},
    {"ROTHED", "rotary head moves are not supported"},
    {"ORIGIN", "origin shifts are not supported"},
    {"TRANS", "coordinate transformations are not supported"},
    {"INDEX", "repeated sections (INDEX/COPY) are not expanded"},
    {"COPY", "repeated sections (INDEX/COPY) are not expanded"},
    {"CALSUB", "subroutines are not expanded"},
    {"DEFSUB", "subroutines are not expanded"},
    {"ENDSUB", "subroutines are not expanded"},
}};

class AptParser {
 public:
  AptParser(const std::string& source, const ToolpathReadOptions& options)
      : options_(options),
        max_waypoints_(std::min(options.max_waypoints, kMaxAptClWaypoints)),
        poller_(options.interrupt, 256) {
    toolpath_.source = source;
    toolpath_.frame = "workpiece";
  }

  absl::StatusOr<Toolpath> Parse(absl::string_view text) {
    if (absl::Status s = internal::ValidateReadOptions(options_); !s.ok()) return s;
    if (absl::Status s = internal::CheckTextSize(text, toolpath_.source, kMaxAptClBytes); !s.ok()) {
      return s;
    }
    std::vector<internal::AptRecord> records;
    internal::AptListingHeader header;
    if (absl::Status s =
            internal::SplitAptRecords(text, toolpath_.source, &poller_, &records, &header);
        !s.ok()) {
      return s;
    }
    if (header.first_line != 0) {
      nx_line_ = header.first_line;
      AddNote(0, header.first_line, false,
              absl::StrCat("NX's listing header at lines ", header.first_line, "-",
                           header.last_line, " (Information listing created by ",
                           Quote(header.creator), ") skipped: it is not CL data"));
    }
    if (absl::Status s = InitialUnit(records); !s.ok()) return s;
    for (const internal::AptRecord& record : records) {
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
    CommitToolChange();
    FinishNotes();
    return std::move(toolpath_);
  }

 private:
  struct Circle {
    int line = 0;
    Vector3 center;
    Vector3 normal;  // the arc turns right-handedly about it
    double radius = 0;
    int turns = 0;  // full turns before the arc to the end (TIMES)
  };

  absl::Status Error(absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line_, ": ", message));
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
  absl::Status InitialUnit(const std::vector<internal::AptRecord>& records) {
    std::optional<LengthUnit> found;
    int found_line = 0;
    std::string major;
    std::vector<absl::string_view> fields;
    for (const internal::AptRecord& record : records) {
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
    if (internal::IsNxListingNote(text)) {
      Skip("Tool Path Listing", "NX's count of the listing's lines", false);
      return absl::OkStatus();
    }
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
    const bool after_goto = after_goto_;
    after_goto_ = false;
    if (major == "GOTO" || major == "FROM") {
      after_goto_ = major == "GOTO";
      return Goto(major, text, fields);
    }
    if (text.find('/') == absl::string_view::npos &&
        (absl::ascii_isdigit(static_cast<unsigned char>(major[0])) || major[0] == '-' ||
         major[0] == '+' || major[0] == '.')) {
      // PTC Creo writes the points after a GOTO as records of numbers alone ("GOTO / x, y, z"
      // then "x, y, z" lines): each one more GOTO point.
      if (!after_goto) {
        return Error(
            absl::StrCat("a record of numbers alone (a GOTO's next point) follows no "
                         "GOTO: ",
                         Quote(text)));
      }
      fields.clear();
      for (absl::string_view field : absl::StrSplit(text, ',')) fields.push_back(Trim(field));
      after_goto_ = true;
      return Goto("GOTO", text, fields);
    }
    if (major == "FEDRAT") return Fedrat(text, fields);
    if (major == "RAPID") {
      if (!fields.empty()) return Error(absl::StrCat("RAPID takes no arguments: ", Quote(text)));
      rapid_ = true;
      return absl::OkStatus();
    }
    if (major == "UNITS") return Units(text, fields);
    if (major == "MSYS") return Msys(text, fields);
    if (major == "CIRCLE") return CircleRecord(text, fields);
    if (major == "CYCLE") return Cycle(text, fields);
    if (major == "TOOL PATH" && nx_line_ == 0) nx_line_ = line_;  // NX writes it, by that name
    if (major == "TOOL PATH" || major == "TLDATA" || major == "CUTTER" || major == "LOADTL" ||
        major == "LOAD" || major == "SELECT" || major == "SELCTL" || major == "TOOLNO") {
      return ToolRecord(major, text, fields);
    }
    if (major == "STOP" || major == "OPSTOP") {
      if (!fields.empty()) {
        return Error(absl::StrCat(major, " takes no arguments: ", Quote(text)));
      }
      Stop(major, StopKind::kProgramStop, 0,
           major == "STOP" ? "program stop (the controller waits for the operator)"
                           : "optional stop, read as a program stop (the tool comes to rest)");
      return absl::OkStatus();
    }
    if (major == "DELAY") return Delay(text, fields);
    if (major == "END") {
      // The end of a program section: the machine stops (spindle and coolant off); the records
      // after it are the next section.
      Stop(major, StopKind::kProgramStop, 0,
           "end of a program section: the tool comes to rest; the records after it are read");
      return absl::OkStatus();
    }
    if (major == "SPINDL") {
      SpindleRecord(fields);  // kept for DELAY/REV; the record is skipped otherwise
    }
    for (const Skipped& skipped : kSkippedRecords) {
      if (major == skipped.major) {
        Skip(skipped.major, skipped.meaning, skipped.warning);
        return absl::OkStatus();
      }
    }
    if (major == "CUTCOM" && fields.size() == 1 && absl::AsciiStrToUpper(fields[0]) == "OFF") {
      Skip("CUTCOM/OFF", "cutter compensation off (the GOTOs are the tool's centre)", false);
      return absl::OkStatus();
    }
    if (major == "INSERT" && IsCommentOnly(text.substr(text.find('/') + 1))) {
      Skip("INSERT", "a comment for the NC program", false);
      return absl::OkStatus();
    }
    for (const Refusal& refusal : kRefusedRecords) {
      if (major == refusal.major) {
        return Error(absl::StrCat("unsupported record ", Quote(major), " (", refusal.reason,
                                  "): ", Quote(text)));
      }
    }
    return Error(absl::StrCat("unknown record ", Quote(major), ": ", Quote(text)));
  }

  // INSERT text that is empty or one parenthesized comment (passes nothing the machine runs).
  static bool IsCommentOnly(absl::string_view text) {
    text = Trim(text);
    if (text.empty()) return true;
    return text.front() == '(' && text.back() == ')' &&
           text.find_first_of("()", 1) == text.size() - 1;
  }

  // ---- Notes -------------------------------------------------------------------------------

  void AddNote(int waypoint, int line, bool warning, std::string message) {
    toolpath_.notes.push_back(ToolpathNote{waypoint, line, warning, std::move(message)});
  }

  // One note per record word: its count and first lines (Toolpath::notes stays bounded).
  struct Tally {
    int count = 0;
    std::vector<int> lines;  // the first kTallyLines
    int waypoint = 0;        // of the first one
    bool warning = false;
    std::string meaning;
    double dwell = 0;  // DELAY: the dwells' sum [s]
  };
  static constexpr std::size_t kTallyLines = 3;

  Tally& Count(absl::string_view word, absl::string_view meaning, bool warning, int waypoint) {
    auto [it, inserted] = tallies_.try_emplace(std::string(word));
    Tally& tally = it->second;
    if (inserted) {
      tally.waypoint = waypoint;
      tally.warning = warning;
      tally.meaning = std::string(meaning);
      tally_order_.push_back(it->first);
    }
    ++tally.count;
    if (tally.lines.size() < kTallyLines) tally.lines.push_back(line_);
    return tally;
  }

  // A record that does not move the tool: counted, noted once at the next waypoint.
  void Skip(absl::string_view word, absl::string_view meaning, bool warning) {
    Count(word, meaning, warning, static_cast<int>(toolpath_.waypoints.size()));
  }

  void FinishNotes() {
    const int last = static_cast<int>(toolpath_.waypoints.size()) - 1;
    for (const std::string& word : tally_order_) {
      const Tally& tally = tallies_.at(word);
      std::string lines = absl::StrJoin(tally.lines, ", ");
      if (tally.count > static_cast<int>(tally.lines.size())) {
        absl::StrAppend(&lines, " and ", tally.count - static_cast<int>(tally.lines.size()),
                        " more");
      }
      std::string message =
          absl::StrCat(word, " at line", tally.count > 1 ? "s " : " ", lines, " (", tally.count,
                       tally.count > 1 ? " records)" : " record)", ": ", tally.meaning);
      if (word == "DELAY") absl::StrAppend(&message, "; ", tally.dwell, " s at rest in all");
      const bool read = tallies_read_.count(word) > 0;
      absl::StrAppend(&message, read ? "" : "; skipped, it does not move the tool");
      AddNote(std::min(tally.waypoint, last), tally.lines.front(), tally.warning,
              std::move(message));
    }
    std::stable_sort(
        toolpath_.notes.begin(), toolpath_.notes.end(),
        [](const ToolpathNote& a, const ToolpathNote& b) { return a.waypoint < b.waypoint; });
  }

  // ---- Stops and dwells ----------------------------------------------------------------------

  // The tool comes to rest where it is (the last waypoint made; before the first GOTO: at the
  // first waypoint, the program's start) and stays `dwell` seconds.
  void MarkStop(StopKind kind, double dwell) {
    if (toolpath_.waypoints.empty()) {
      start_stop_ = std::max(start_stop_, kind);
      start_dwell_ += dwell;
      return;
    }
    Waypoint& waypoint = toolpath_.waypoints.back();
    waypoint.stop = std::max(waypoint.stop, kind);
    waypoint.dwell += dwell;
  }

  int StopWaypoint() const {
    return toolpath_.waypoints.empty() ? 0 : static_cast<int>(toolpath_.waypoints.size()) - 1;
  }

  void Stop(absl::string_view word, StopKind kind, double dwell, absl::string_view meaning) {
    Tally& tally = Count(word, meaning, false, StopWaypoint());
    tally.dwell += dwell;
    tallies_read_.insert(std::string(word));
    MarkStop(kind, dwell);
  }

  // DELAY/t (seconds), DELAY/t,SEC, DELAY/REV,n or DELAY/n,REV (spindle revolutions at the
  // last SPINDL/RPM speed).
  absl::Status Delay(absl::string_view text, const std::vector<absl::string_view>& fields) {
    std::optional<double> value;
    bool revolutions = false;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string word = absl::AsciiStrToUpper(fields[i]);
      if (word == "REV") {
        revolutions = true;
      } else if (word == "SEC") {
      } else {
        if (value) return Error(absl::StrCat("DELAY has two numbers: ", Quote(text)));
        double number = 0;
        if (absl::Status s = Number("DELAY", i, fields[i], &number); !s.ok()) return s;
        value = number;
      }
    }
    if (!value) return Error(absl::StrCat("DELAY needs a time in seconds: ", Quote(text)));
    double seconds = *value;
    if (revolutions) {
      if (!spindle_rpm_ || !(*spindle_rpm_ > 0)) {
        return Error(absl::StrCat(
            "DELAY in spindle revolutions needs the spindle speed, and no SPINDL/RPM record "
            "before it gives one: ",
            Quote(text)));
      }
      seconds = *value * internal::kSecondsPerMinute / *spindle_rpm_;
    }
    if (!(seconds >= 0 && seconds <= kMaxAptClDwell)) {
      return Error(absl::StrCat("DELAY must be within [0, ", kMaxAptClDwell, "] s, got ", seconds,
                                " s: ", Quote(text)));
    }
    Stop("DELAY", StopKind::kDwell, seconds, "dwell (the tool stays at rest)");
    return absl::OkStatus();
  }

  // SPINDL/RPM,n[,CLW|CCLW,...], SPINDL/n,RPM, SPINDL/OFF: the speed DELAY/REV uses.
  void SpindleRecord(const std::vector<absl::string_view>& fields) {
    bool rpm = false;
    std::optional<double> number;
    for (absl::string_view field : fields) {
      const std::string word = absl::AsciiStrToUpper(field);
      if (word == "OFF") {
        spindle_rpm_ = 0.0;
        return;
      }
      if (word == "RPM") rpm = true;
      if (word == "SFM" || word == "SMM") {
        spindle_rpm_.reset();  // surface speed: the revolutions depend on the diameter
        return;
      }
      double value = 0;
      if (!number && absl::SimpleAtod(field, &value) && std::isfinite(value)) number = value;
    }
    if (rpm && number) spindle_rpm_ = *number;
  }

  // ---- Tools ---------------------------------------------------------------------------------

  struct Tool {
    std::optional<long> number;
    std::string name;
    std::optional<double> diameter;  // in `diameter_unit`
    LengthUnit diameter_unit = LengthUnit::kMm;
  };

  // TOOL PATH/operation,TOOL,name; TLDATA/type,diameter,...; CUTTER/diameter; LOADTL/n;
  // LOAD/TOOL,n; SELECT/TOOL,n; SELCTL/n; TOOLNO/n: the tool the next moves cut with. The
  // records between two motion records name one tool; a tool other than the one in the spindle
  // is a tool change where the tool is when the next move begins (apt_cl.h).
  absl::Status ToolRecord(const std::string& major, absl::string_view text,
                          const std::vector<absl::string_view>& fields) {
    if (tool_line_ == 0) {
      next_tool_ = Tool{};
      tool_line_ = line_;
      tool_words_.clear();
      tool_number_loaded_ = false;
    }
    const std::string word = major == "LOAD"     ? "LOAD/TOOL"
                             : major == "SELECT" ? "SELECT/TOOL"
                                                 : major;
    if (std::find(tool_words_.begin(), tool_words_.end(), word) == tool_words_.end()) {
      tool_words_.push_back(word);
    }
    tallies_read_.insert(major);
    if (major == "TOOL PATH") {
      // NX: TOOL PATH/operation,TOOL,tool name[,...].
      for (std::size_t i = 0; i + 1 < fields.size(); ++i) {
        if (absl::AsciiStrToUpper(fields[i]) == "TOOL") {
          next_tool_.name = std::string(fields[i + 1]);
          break;
        }
      }
      Count(major, "the start of an operation; its tool is read", false,
            static_cast<int>(toolpath_.waypoints.size()));
      return absl::OkStatus();
    }
    if (major == "TLDATA" || major == "CUTTER") {
      // TLDATA/MILL,diameter,corner radius,length,...; CUTTER/diameter[,...].
      for (absl::string_view field : fields) {
        double value = 0;
        if (!absl::SimpleAtod(field, &value)) {
          if (major == "TLDATA") continue;  // the tool type word
          break;
        }
        if (value > 0 && value * Scale() <= kPrimitiveSizeRange.max) {
          next_tool_.diameter = value;
          next_tool_.diameter_unit = unit_;
        }
        break;
      }
      Count(major, "the tool's dimensions; its diameter is read for the tool change notes", false,
            static_cast<int>(toolpath_.waypoints.size()));
      return absl::OkStatus();
    }
    // A tool number: LOADTL/n, LOAD/TOOL,n, SELECT/TOOL,n, SELCTL/n, TOOLNO/n.
    std::size_t at = 0;
    if (major == "LOAD" || major == "SELECT") {
      if (fields.empty() || absl::AsciiStrToUpper(fields[0]) != "TOOL") {
        return Error(absl::StrCat("unsupported record ", Quote(major), " (only ", major,
                                  "/TOOL,n is read): ", Quote(text)));
      }
      at = 1;
    }
    double value = 0;
    if (fields.size() <= at || !absl::SimpleAtod(fields[at], &value) || !(value >= 0) ||
        value > 1e9 || value != std::floor(value)) {
      return Error(absl::StrCat(major, " needs a whole tool number: ", Quote(text)));
    }
    // LOADTL and LOAD/TOOL load the tool; SELECT/TOOL, SELCTL and TOOLNO name it, and only when
    // no load in the same group names another (NX writes SELECT/TOOL to preselect the next one).
    const bool loads = major == "LOADTL" || major == "LOAD";
    if (loads || !tool_number_loaded_) next_tool_.number = static_cast<long>(value);
    if (loads) tool_number_loaded_ = true;
    Count(word, "the tool number; read as a tool change when it names another tool", false,
          static_cast<int>(toolpath_.waypoints.size()));
    tallies_read_.insert(word);
    return absl::OkStatus();
  }

  static std::string Describe(const Tool& tool) {
    std::string text = "tool";
    if (tool.number) absl::StrAppend(&text, " ", *tool.number);
    if (!tool.name.empty()) absl::StrAppend(&text, " ", Quote(tool.name));
    if (tool.diameter) {
      absl::StrAppend(&text, ", diameter ", *tool.diameter, " ",
                      internal::LengthUnitName(tool.diameter_unit));
    }
    return text;
  }

  // At a motion record (and at the end): a tool named since the last motion that is not the
  // one in the spindle is a tool change, a stop where the tool is, with a note naming it.
  void CommitToolChange() {
    if (tool_line_ == 0) return;
    const int line = tool_line_;
    tool_line_ = 0;
    if (!next_tool_.number && next_tool_.name.empty() && !next_tool_.diameter) return;
    bool differs = !has_tool_;
    if (has_tool_) {
      // Another tool when a number or name both give differs, or when none can be compared
      // (one named by number, the other by name only): then the change is assumed, and noted.
      const bool numbers = next_tool_.number && tool_.number;
      const bool names = !next_tool_.name.empty() && !tool_.name.empty();
      if (!numbers && !names) differs = true;
      if (numbers && *next_tool_.number != *tool_.number) differs = true;
      if (names && next_tool_.name != tool_.name) differs = true;
      if (next_tool_.diameter && tool_.diameter &&
          std::abs(*next_tool_.diameter * internal::MetresPer(next_tool_.diameter_unit) -
                   *tool_.diameter * internal::MetresPer(tool_.diameter_unit)) > 1e-9) {
        differs = true;
      }
    }
    if (!differs) {
      // The same tool again (a new operation with the tool in the spindle): what the records
      // add is kept, nothing stops.
      if (!tool_.number) tool_.number = next_tool_.number;
      if (tool_.name.empty()) tool_.name = next_tool_.name;
      if (!tool_.diameter) {
        tool_.diameter = next_tool_.diameter;
        tool_.diameter_unit = next_tool_.diameter_unit;
      }
      return;
    }
    tool_ = next_tool_;
    has_tool_ = true;
    MarkStop(StopKind::kToolChange, 0);
    ++tool_changes_;
    if (tool_changes_ <= kMaxToolChangeNotes) {
      AddNote(StopWaypoint(), line, false,
              absl::StrCat("Tool change at line ", line, " (", absl::StrJoin(tool_words_, ", "),
                           "): ", Describe(tool_), "; the tool comes to rest for it"));
    } else if (tool_changes_ == kMaxToolChangeNotes + 1) {
      AddNote(StopWaypoint(), line, false,
              absl::StrCat("Tool change at line ", line, " (", absl::StrJoin(tool_words_, ", "),
                           "): ", Describe(tool_), "; the tool comes to rest for it, as for the ",
                           "tool changes after it, which have no note of their own"));
    }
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
    CommitToolChange();
    if (cycle_) {
      if (major == "FROM" || circle_) {
        return Error(absl::StrCat(circle_ ? "CIRCLE" : "FROM",
                                  " inside the drilling cycle from line ", cycle_->line,
                                  " (no CYCLE/OFF before it)"));
      }
      return DrillHole(p, axis);
    }
    if (circle_) {
      if (absl::Status s = ArcPoints(p, axis); !s.ok()) return s;
    }
    if (absl::Status s = AddWaypoint(p, axis, line_); !s.ok()) return s;
    rapid_ = false;
    return absl::OkStatus();
  }

  absl::Status AddWaypoint(const Vector3& p, const Vector3& axis, int line) {
    if (toolpath_.waypoints.size() >= max_waypoints_) {
      return absl::ResourceExhaustedError(absl::StrCat(
          toolpath_.source, ":", line, ": more than the limit of ", max_waypoints_, " waypoints"));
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
    if (toolpath_.waypoints.empty()) {
      // Stops and dwells before the first move happen where the program starts.
      waypoint.stop = start_stop_;
      waypoint.dwell = start_dwell_;
    }
    toolpath_.waypoints.push_back(waypoint);
    position_ = p;
    axis_ = axis;
    axis_given_ = true;
    return absl::OkStatus();
  }

  // The points of the pending CIRCLE up to (not including) its end `end`: `turns` full turns
  // (TIMES) plus the arc from the start to the end, as a helix when the end is off the plane.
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
    // The angle from the start to the end, right-handed about the normal, in [0, 2π); an end
    // within 5 µm along the circle (at most 0.01 rad) of the start's angle is at it, as a file
    // rounds it: a full circle without TIMES, n full turns with TIMES,n.
    constexpr double kTwoPi = 2 * std::numbers::pi;
    double angle = std::atan2(circle.normal.dot(u0.cross(u1)), u0.dot(u1));
    if (angle < 0) angle += kTwoPi;
    const double same = std::min(5e-6 / circle.radius, 0.01);
    if (angle < same || angle > kTwoPi - same) angle = 0;
    const double sweep = kTwoPi * circle.turns + (angle == 0 && circle.turns == 0 ? kTwoPi : angle);
    // A sweep beyond a turn goes in pieces of at most a turn, their ends on the helix.
    const Vector3 e0 = u0 / r0;
    const double h0 = circle.normal.dot(position_ - circle.center);
    const double h1 = circle.normal.dot(end - circle.center);
    auto helix_at = [&](double theta) {
      const double t = theta / sweep;
      return Vector3(circle.center + AxisAngle(circle.normal, theta) * e0 * (r0 + (r1 - r0) * t) +
                     circle.normal * (h0 + (h1 - h0) * t));
    };
    const Vector3 start_axis = axis_;
    if (start_axis.dot(end_axis) < -1.0 + 1e-9) {
      return Error(absl::StrCat("the tool axis reverses along the CIRCLE on line ", circle.line,
                                " (no unique way to turn it)"));
    }
    // Too many points for the waypoint limit: refused before any is made (a TIMES helix is
    // one record).
    const double radius = std::max(r0, r1);
    double step = std::numbers::pi / 2;
    if (options_.arc_tolerance < radius) {
      step = std::min(step, 2.0 * std::acos(1.0 - options_.arc_tolerance / radius));
    }
    if (sweep / step > static_cast<double>(max_waypoints_ - toolpath_.waypoints.size())) {
      return absl::ResourceExhaustedError(absl::StrCat(
          toolpath_.source, ":", circle.line, ": the CIRCLE needs more than the limit of ",
          max_waypoints_, " waypoints at arc_tolerance ", options_.arc_tolerance, " m"));
    }
    std::vector<internal::ArcPoint> points;
    double theta = 0;
    Vector3 piece_start = position_;
    while (theta < sweep) {
      const double piece = std::min(kTwoPi, sweep - theta);
      const bool last = theta + piece >= sweep;
      const Vector3 piece_end = last ? end : helix_at(theta + piece);
      const internal::Arc part{piece_start, piece_end, circle.center, circle.normal, piece};
      const std::size_t room = max_waypoints_ - toolpath_.waypoints.size();
      if (!internal::InterpolateArc(part, options_.arc_tolerance, room, &points)) {
        return absl::ResourceExhaustedError(absl::StrCat(
            toolpath_.source, ":", circle.line, ": the CIRCLE needs more than the limit of ",
            max_waypoints_, " waypoints at arc_tolerance ", options_.arc_tolerance, " m"));
      }
      for (const internal::ArcPoint& point : points) {
        const double fraction = (theta + point.fraction * piece) / sweep;
        const Vector3 axis = Slerp(start_axis, end_axis, fraction).normalized();
        if (absl::Status s = AddWaypoint(point.p, axis, circle.line); !s.ok()) return s;
      }
      theta += piece;
      if (last) break;
      const Vector3 axis = Slerp(start_axis, end_axis, theta / sweep).normalized();
      if (absl::Status s = AddWaypoint(piece_end, axis, circle.line); !s.ok()) return s;
      piece_start = piece_end;
    }
    return absl::OkStatus();
  }

  absl::Status CircleRecord(absl::string_view text, const std::vector<absl::string_view>& fields) {
    // CIRCLE/x,y,z,i,j,k,r[,t,f,d,e][,TIMES,n]: n full turns before the arc to the end GOTO.
    std::vector<absl::string_view> numbers = fields;
    int turns = 0;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (absl::AsciiStrToUpper(fields[i]) != "TIMES") continue;
      if (i < 7 || i + 2 != fields.size()) {
        return Error(absl::StrCat(
            "CIRCLE's TIMES must follow its 7 to 11 numbers and be followed by the number of "
            "turns: ",
            Quote(text)));
      }
      double n = 0;
      if (absl::Status s = Number("CIRCLE TIMES", i + 1, fields[i + 1], &n); !s.ok()) return s;
      if (!(n >= 0 && n <= kMaxAptClTurns && n == std::floor(n))) {
        return Error(absl::StrCat("CIRCLE TIMES must be a whole number of turns in [0, ",
                                  kMaxAptClTurns, "], got ", Quote(fields[i + 1])));
      }
      turns = static_cast<int>(n);
      numbers.resize(i);
      break;
    }
    if (numbers.size() < 7 || numbers.size() > 11) {
      return Error(absl::StrCat("CIRCLE needs 7 to 11 numbers (x,y,z,i,j,k,r[,t,f,d,e]), got ",
                                numbers.size(), ": ", Quote(text)));
    }
    if (circle_) {
      return Error(absl::StrCat("CIRCLE follows the CIRCLE on line ", circle_->line,
                                " before its end point GOTO"));
    }
    if (cycle_) {
      return Error(absl::StrCat("CIRCLE inside the drilling cycle from line ", cycle_->line,
                                " (no CYCLE/OFF before it)"));
    }
    if (toolpath_.waypoints.empty()) return Error("CIRCLE before the first GOTO (no start point)");
    Values v{};
    if (absl::Status s = Numbers("CIRCLE", numbers, &v); !s.ok()) return s;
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
    std::optional<AptCircleSense> sense = options_.apt_circle_sense;
    if (!sense && nx_line_ != 0) sense = AptCircleSense::kClockwise;
    if (!sense) {
      return Error(absl::StrCat(
          "CIRCLE: CAM systems turn about a CIRCLE's axis (i, j, k) in opposite senses (NX "
          "clockwise, PTC Creo counterclockwise), and nothing before this record shows which "
          "system wrote the file (NX: its listing header or a TOOL PATH record): say which "
          "with --apt-circle-sense cw|ccw (PlanOptions.apt_circle_sense): ",
          Quote(text)));
    }
    circle.normal = *sense == AptCircleSense::kClockwise ? Vector3(-axis) : axis;
    circle.radius = v[6] * Scale();
    circle.turns = turns;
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
    Matrix3 R;
    R.col(0) = x_axis;
    R.col(1) = y_axis;
    R.col(2) = x_axis.cross(y_axis);
    const Vector3 origin = Vector3(v[0], v[1], v[2]) * Scale();
    // Kept in the MCS (apt_apply_msys off), the poses of two operations with different MSYS
    // records would be in two frames: refused. The frame before any MSYS is the part's (an
    // identity MSYS).
    const bool same = (R - msys_R_).cwiseAbs().maxCoeff() <= kToolAxisNormTolerance &&
                      (origin - msys_origin_).norm() <= 1e-6;
    if (circle_ && !same) {
      return Error(absl::StrCat("MSYS between the CIRCLE on line ", circle_->line,
                                " and its end point GOTO (the arc's centre and end would be in "
                                "two frames): ",
                                Quote(text)));
    }
    const bool poses_before = !toolpath_.waypoints.empty() || circle_.has_value();
    if (!options_.apt_apply_msys && !same && (msys_line_ != 0 || poses_before)) {
      return Error(absl::StrCat(
          "MSYS changes the machine coordinate system ",
          msys_line_ != 0 ? absl::StrCat("of the MSYS on line ", msys_line_)
                          : std::string("of the poses before it (the part's frame)"),
          ": the poses after it would be in another frame than those before, and CL poses are "
          "kept in the MCS as posted programs keep them; write one file per MCS: ",
          Quote(text)));
    }
    tallies_read_.insert("MSYS");
    Count("MSYS",
          options_.apt_apply_msys
              ? "the machine coordinate system; the poses after it are mapped from it to the "
                "part's frame"
              : "the machine coordinate system; the poses stay in it (the workpiece frame is the "
                "MCS, as the posted program sees it)",
          false, static_cast<int>(toolpath_.waypoints.size()));
    msys_line_ = line_;
    // Later poses map through the new MSYS; the origin is in the file's current unit.
    msys_R_ = R;
    msys_origin_ = origin;
    return absl::OkStatus();
  }

  // ---- Drilling cycles -----------------------------------------------------------------------

  // CYCLE/DRILL,DEPTH,a,IPM|MMPM,f,CLEAR,c[,RAPTO,d] (PTC Creo's couplet form): each GOTO up
  // to CYCLE/OFF is a hole, expanded as G81 with G99 (apt_cl.h). Other cycles and forms are
  // refused, naming the word.
  absl::Status Cycle(absl::string_view text, const std::vector<absl::string_view>& fields) {
    if (fields.empty()) return Error(absl::StrCat("CYCLE needs a cycle type: ", Quote(text)));
    const std::string type = absl::AsciiStrToUpper(fields[0]);
    if (type == "OFF") {
      if (fields.size() != 1)
        return Error(absl::StrCat("CYCLE/OFF takes nothing more: ", Quote(text)));
      tallies_read_.insert("CYCLE/OFF");
      Count("CYCLE/OFF", "the end of a drilling cycle", false,
            static_cast<int>(toolpath_.waypoints.size()));
      cycle_.reset();
      return absl::OkStatus();
    }
    if (type != "DRILL") {
      return Error(absl::StrCat("unsupported record 'CYCLE' (the ", Quote(fields[0]),
                                " cycle is not expanded; only CYCLE/DRILL,DEPTH,d,MMPM|IPM,f,"
                                "CLEAR,c[,RAPTO,r] is): ",
                                Quote(text)));
    }
    DrillCycle cycle;
    cycle.line = line_;
    std::optional<double> depth, feed, clear;
    std::optional<LengthUnit> feed_unit;
    for (std::size_t i = 1; i < fields.size(); i += 2) {
      const std::string word = absl::AsciiStrToUpper(fields[i]);
      if (i + 1 >= fields.size()) {
        return Error(absl::StrCat("CYCLE/DRILL word ", Quote(fields[i]),
                                  " has no value after it: ", Quote(text)));
      }
      double value = 0;
      if (word != "DEPTH" && word != "IPM" && word != "MMPM" && word != "CLEAR" &&
          word != "RAPTO") {
        return Error(absl::StrCat(
            "unsupported CYCLE/DRILL word ", Quote(fields[i]),
            " (read: DEPTH, MMPM or IPM, CLEAR, RAPTO, each followed by its value; a cycle "
            "whose motion is not known from them is refused): ",
            Quote(text)));
      }
      if (absl::Status s = Number(absl::StrCat("CYCLE/DRILL ", word), 0, fields[i + 1], &value);
          !s.ok()) {
        return s;
      }
      if (word == "DEPTH") depth = value;
      if (word == "CLEAR") clear = value;
      if (word == "RAPTO") cycle.rapto = value;
      if (word == "IPM" || word == "MMPM") {
        feed = value;
        feed_unit = word == "IPM" ? LengthUnit::kIn : LengthUnit::kMm;
      }
    }
    if (!depth || !feed || !clear) {
      return Error(
          absl::StrCat("CYCLE/DRILL needs DEPTH, a feed (MMPM or IPM) and CLEAR: ", Quote(text)));
    }
    const InputRange kLength{0.0, kPrimitiveSizeRange.max};
    for (auto [what, value] : {std::pair<const char*, double>{"DEPTH", *depth},
                               {"CLEAR", *clear},
                               {"RAPTO", cycle.rapto}}) {
      if (absl::Status s = CheckLength("CYCLE/DRILL", what, value, kLength); !s.ok()) return s;
    }
    if (cycle.rapto > *clear) {
      return Error(
          absl::StrCat("CYCLE/DRILL RAPTO must not exceed CLEAR (it is measured from "
                       "the clearance point toward the hole): ",
                       Quote(text)));
    }
    const std::string unit_name = absl::StrCat(internal::LengthUnitName(*feed_unit), "/min");
    const InputUnit per_minute{internal::MetresPer(*feed_unit) / internal::kSecondsPerMinute,
                               unit_name.c_str()};
    if (std::string v = RangeViolation(*feed, kFeedRange, per_minute); !v.empty()) {
      return Error(absl::StrCat("CYCLE/DRILL feed ", v, ": ", Quote(text)));
    }
    cycle.depth = *depth * Scale();
    cycle.clear = *clear * Scale();
    cycle.rapto *= Scale();
    cycle.feed = *feed * internal::MetresPer(*feed_unit) / internal::kSecondsPerMinute;
    cycle_ = cycle;
    tallies_read_.insert("CYCLE/DRILL");
    Count("CYCLE/DRILL",
          "a drilling cycle, each hole expanded as G81 (up to the clearance, over to the hole, "
          "down at the cycle's feed to the depth, back up to the clearance; exact stops)",
          false, static_cast<int>(toolpath_.waypoints.size()));
    return absl::OkStatus();
  }

  // One hole of the drilling cycle at p (the hole's top, in the output frame) along the tool
  // axis O: as G81 with G99 there (the retract level is the clearance point p + c·O).
  absl::Status DrillHole(const Vector3& p, const Vector3& axis) {
    const DrillCycle& cycle = *cycle_;
    rapid_ = false;
    const Vector3 clearance = p + axis * cycle.clear;
    auto add = [&](const Vector3& point, bool rapid, StopKind stop) -> absl::Status {
      if (!toolpath_.waypoints.empty() && (toolpath_.waypoints.back().p - point).norm() < 1e-9) {
        Waypoint& last = toolpath_.waypoints.back();
        last.stop = std::max(last.stop, stop);
        return absl::OkStatus();
      }
      const std::optional<double> feed = feed_;
      rapid_ = rapid;
      if (!rapid) feed_ = cycle.feed;
      absl::Status s = AddWaypoint(point, axis, line_);
      feed_ = feed;
      rapid_ = false;
      if (!s.ok()) return s;
      toolpath_.waypoints.back().stop = std::max(toolpath_.waypoints.back().stop, stop);
      return absl::OkStatus();
    };
    if (!toolpath_.waypoints.empty()) {
      // Preliminary motion: up along the axis to the clearance level if below it, then over at
      // that level to above the hole.
      const Vector3 here = toolpath_.waypoints.back().p;
      const double level = axis.dot(here - p);
      Vector3 over = here;
      if (level < cycle.clear) {
        over = here + axis * (cycle.clear - level);
        if (absl::Status s = add(over, true, StopKind::kNone); !s.ok()) return s;
      }
      const double over_level = axis.dot(over - p);
      if (absl::Status s = add(p + axis * over_level, true, StopKind::kNone); !s.ok()) return s;
    }
    if (absl::Status s = add(clearance, true, StopKind::kExactStop); !s.ok()) return s;
    if (cycle.rapto > 0) {
      const Vector3 rapid_to = p + axis * (cycle.clear - cycle.rapto);
      if (absl::Status s = add(rapid_to, true, StopKind::kExactStop); !s.ok()) return s;
    }
    if (absl::Status s = add(p - axis * cycle.depth, false, StopKind::kExactStop); !s.ok()) {
      return s;
    }
    return add(clearance, true, StopKind::kExactStop);
  }

  const ToolpathReadOptions& options_;
  const std::size_t max_waypoints_;  // options_.max_waypoints, at most kMaxAptClWaypoints
  InterruptPoller poller_;
  Toolpath toolpath_;
  int line_ = 0;
  int nx_line_ = 0;  // the first line that shows NX wrote the file (its header, TOOL PATH)
  LengthUnit unit_ = LengthUnit::kMm;
  std::optional<double> feed_;  // [m/s]
  bool rapid_ = false;
  Vector3 position_ = Vector3::Zero();  // of the last waypoint [m], output frame
  Vector3 axis_ = Vector3::UnitZ();     // tool axis of the last waypoint, output frame
  bool axis_given_ = false;             // false before the first waypoint (axis: MCS +z)
  std::optional<Circle> circle_;
  int fini_line_ = 0;        // line of the FINI record, 0 before it
  bool after_goto_ = false;  // the record before was a GOTO or one of its further points
  Matrix3 msys_R_ = Matrix3::Identity();
  Vector3 msys_origin_ = Vector3::Zero();
  int msys_line_ = 0;  // of the last MSYS record, 0 before one
  // Notes: a tally per record word, in the order first seen; the words whose records are read.
  std::map<std::string, Tally> tallies_;
  std::vector<std::string> tally_order_;
  std::set<std::string> tallies_read_;
  // Stops and dwells before the first waypoint (given to it).
  StopKind start_stop_ = StopKind::kNone;
  double start_dwell_ = 0;
  std::optional<double> spindle_rpm_;  // of the last SPINDL record [rev/min]
  // Tools: the one in the spindle; the one the records since the last motion name.
  Tool tool_;
  bool has_tool_ = false;
  Tool next_tool_;
  int tool_line_ = 0;  // first line of those records, 0: none since the last motion
  std::vector<std::string> tool_words_;
  bool tool_number_loaded_ = false;  // a LOADTL or LOAD/TOOL among them gave the number
  int tool_changes_ = 0;
  static constexpr int kMaxToolChangeNotes = 64;
  // The drilling cycle in force (CYCLE/DRILL up to CYCLE/OFF).
  struct DrillCycle {
    int line = 0;
    double depth = 0, clear = 0, rapto = 0;  // [m]
    double feed = 0;                         // [m/s]
  };
  std::optional<DrillCycle> cycle_;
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
