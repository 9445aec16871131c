#include "core/toolpath/gcode.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <optional>
#include <system_error>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "core/common/input_ranges.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core {
namespace {

using internal::kDegToRad;
using internal::Quote;

// A word of a block: its letter (upper case), its text as written (for messages) and value.
struct Word {
  char letter = 0;
  absl::string_view text;
  double value = 0;
};

enum class Motion { kNone, kRapid, kLinear, kArcClockwise, kArcCounterclockwise };
enum class Plane { kXY, kZX, kYZ };

// Modal groups of the G codes read; two codes of one group in a block are an error.
enum class Group {
  kMotion,
  kPlane,
  kDistance,
  kArcDistance,
  kUnits,
  kFeedMode,
  kCutterCompensation,
  kLengthCompensation,  // G43, G49, G234 and G43.4 (Haas group 08)
  kWorkOffset,
  kCannedCycle,  // G80
  kCannedReturn,
  kNonModal,  // G4, G28, G30, G53
  kDynamicWorkOffset,
};

struct GCode {
  int tenths;  // the code times ten: G43.4 → 434
  Group group;
};

constexpr std::array<GCode, 33> kGCodes = {{
    {0, Group::kMotion},
    {10, Group::kMotion},
    {20, Group::kMotion},
    {30, Group::kMotion},
    {40, Group::kNonModal},
    {170, Group::kPlane},
    {180, Group::kPlane},
    {190, Group::kPlane},
    {200, Group::kUnits},
    {210, Group::kUnits},
    {280, Group::kNonModal},
    {300, Group::kNonModal},
    {400, Group::kCutterCompensation},
    {430, Group::kLengthCompensation},
    {434, Group::kLengthCompensation},
    {490, Group::kLengthCompensation},
    {530, Group::kNonModal},
    {540, Group::kWorkOffset},
    {550, Group::kWorkOffset},
    {560, Group::kWorkOffset},
    {570, Group::kWorkOffset},
    {580, Group::kWorkOffset},
    {590, Group::kWorkOffset},
    {800, Group::kCannedCycle},
    {900, Group::kDistance},
    {910, Group::kDistance},
    {901, Group::kArcDistance},
    {911, Group::kArcDistance},
    {940, Group::kFeedMode},
    {980, Group::kCannedReturn},
    {990, Group::kCannedReturn},
    {2340, Group::kLengthCompensation},
    {2550, Group::kDynamicWorkOffset},
}};

// G codes refused with a reason (others unknown are refused plainly).
struct Refusal {
  int first_tenths, last_tenths;
  const char* reason;
};

constexpr std::array<Refusal, 12> kRefusedGCodes = {{
    {410, 420, "cutter radius compensation changes the path; post with G40"},
    {435, 435, "tool centre point control with I J K tool-axis vectors is not supported"},
    {520, 520, "local coordinate systems are not supported"},
    {680, 680, "coordinate rotation is not supported"},
    {682, 682, "tilted work planes are not supported"},
    {531, 531, "tilted work planes are not supported"},
    {730, 890, "canned cycles are not supported"},
    {920, 920, "coordinate system offsets are not supported"},
    {930, 930, "inverse-time feed is not supported"},
    {950, 950, "feed per revolution is not supported"},
    {2540, 2540, "dynamic work offsets are not supported"},
    {100, 100, "data setting is not supported"},
}};

constexpr std::array<int, 15> kMCodes = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 30};

int RotaryIndex(char letter) { return letter - 'A'; }  // A, B, C → 0, 1, 2
int LinearIndex(char letter) { return letter - 'X'; }  // X, Y, Z → 0, 1, 2

std::string GName(int tenths) {
  return tenths % 10 == 0 ? absl::StrCat("G", tenths / 10)
                          : absl::StrCat("G", tenths / 10, ".", tenths % 10);
}

class GcodeParser {
 public:
  GcodeParser(const std::string& source, const ToolpathReadOptions& options)
      : options_(options), poller_(options.interrupt, 256) {
    toolpath_.source = source;
    toolpath_.frame = "workpiece";
    if (options_.machine) {
      for (const RotaryAxis& axis : options_.machine->rotary_axes) {
        declared_[RotaryIndex(axis.letter)] = true;
        angle_known_[RotaryIndex(axis.letter)] = false;
      }
    }
  }

  absl::StatusOr<Toolpath> Parse(absl::string_view text) {
    if (absl::Status s = internal::ValidateReadOptions(options_); !s.ok()) return s;
    if (absl::Status s = internal::CheckTextSize(text, toolpath_.source, kMaxGcodeBytes); !s.ok()) {
      return s;
    }
    internal::LineSplitter lines(text);
    absl::string_view line;
    while (lines.Next(&line)) {
      line_ = lines.line_number();
      if (absl::Status s = poller_.Poll(internal::kReading); !s.ok()) return s;
      if (absl::Status s = internal::CheckLine(toolpath_.source, line_, line, kMaxGcodeLines,
                                               kMaxGcodeLineBytes);
          !s.ok()) {
        return s;
      }
      bool end_of_tape = false;
      if (absl::Status s = ParseLine(line, &end_of_tape); !s.ok()) return s;
      if (end_of_tape) break;
    }
    if (toolpath_.waypoints.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          toolpath_.source,
          ": has no moves with X, Y and Z known (a move makes a waypoint once X, Y and Z "
          "have all been programmed)"));
    }
    return std::move(toolpath_);
  }

 private:
  absl::Status Error(absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line_, ": ", message));
  }

  absl::Status ErrorAt(int line, absl::string_view message) const {
    return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line, ": ", message));
  }

  absl::Status ParseLine(absl::string_view line, bool* end_of_tape) {
    const absl::string_view trimmed = internal::Trim(line);
    if (trimmed.empty()) return absl::OkStatus();
    if (trimmed.front() == '%') {
      if (!tape_opened_ && !seen_block_) {
        tape_opened_ = true;
      } else {
        *end_of_tape = true;
      }
      return absl::OkStatus();
    }
    std::vector<Word> words;
    if (absl::Status s = Tokenize(trimmed, &words); !s.ok()) return s;
    if (words.empty()) return absl::OkStatus();
    seen_block_ = true;
    if (program_end_line_ != 0) {
      return Error(absl::StrCat("block after the end of the program (M2/M30 on line ",
                                program_end_line_, "): ", Quote(trimmed)));
    }
    return ExecuteBlock(words);
  }

  // Splits a block into words; comments, N numbers and the program number are dropped.
  absl::Status Tokenize(absl::string_view block, std::vector<Word>* words) {
    std::size_t i = 0;
    const auto skip_blanks = [&] {
      while (i < block.size() && (block[i] == ' ' || block[i] == '\t')) ++i;
    };
    skip_blanks();
    if (i < block.size() && block[i] == '/') ++i;  // block delete: read as with the switch off
    bool first = true;
    while (true) {
      skip_blanks();
      if (i >= block.size()) break;
      const char c = block[i];
      if (c == ';') break;
      if (c == '(') {
        const std::size_t close = block.find(')', i);
        if (close == absl::string_view::npos) {
          return Error(absl::StrCat("comment is not closed: ", Quote(block.substr(i))));
        }
        i = close + 1;
        continue;
      }
      if (!absl::ascii_isalpha(static_cast<unsigned char>(c))) {
        return Error(absl::StrCat("unexpected character: ", Quote(block.substr(i, 1)), " in ",
                                  Quote(block.substr(i))));
      }
      const char letter = absl::ascii_toupper(static_cast<unsigned char>(c));
      if (letter == 'O' && first) return absl::OkStatus();  // program number or name
      first = false;
      const std::size_t word_begin = i;
      ++i;
      skip_blanks();
      const std::size_t number_begin = i;
      if (i < block.size() && (block[i] == '+' || block[i] == '-')) ++i;
      std::size_t digits = 0;
      while (i < block.size() && absl::ascii_isdigit(static_cast<unsigned char>(block[i]))) {
        ++i;
        ++digits;
      }
      if (i < block.size() && block[i] == '.') {
        ++i;
        while (i < block.size() && absl::ascii_isdigit(static_cast<unsigned char>(block[i]))) {
          ++i;
          ++digits;
        }
      }
      if (digits == 0) {
        return Error(absl::StrCat("word '", std::string(1, letter),
                                  "' has no number: ", Quote(block.substr(word_begin))));
      }
      Word word;
      word.letter = letter;
      word.text = block.substr(word_begin, i - word_begin);
      absl::string_view number = block.substr(number_begin, i - number_begin);
      if (number.front() == '+') number.remove_prefix(1);
      const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(),
                                                word.value, std::chars_format::fixed);
      if (error != std::errc() || end != number.data() + number.size() ||
          !std::isfinite(word.value)) {
        return Error(absl::StrCat("number out of range: ", Quote(word.text)));
      }
      if (letter == 'N') continue;  // sequence number
      words->push_back(word);
    }
    return absl::OkStatus();
  }

  double LengthScale() const {
    return internal::MetresPer(units_.value_or(options_.default_length_unit));
  }
  const char* LengthUnitName() const {
    return units_.value_or(options_.default_length_unit) == LengthUnit::kIn ? "in" : "mm";
  }

  // The lengths (X Y Z I J K R) and angles (A B C) of a block, each within its range
  // (core/common/input_ranges.h).
  absl::Status CheckAxisWords(const std::array<const Word*, 26>& single) const {
    const InputUnit length{LengthScale(), LengthUnitName()};
    for (char letter : {'X', 'Y', 'Z', 'I', 'J', 'K', 'R', 'A', 'B', 'C'}) {
      const Word* w = single[letter - 'A'];
      if (w == nullptr) continue;
      const bool angle = letter == 'A' || letter == 'B' || letter == 'C';
      const std::string v = angle ? RangeViolation(w->value, kAngleRange, kUnitDeg)
                                  : RangeViolation(w->value, kCoordinateRange, length);
      if (!v.empty()) {
        return Error(absl::StrCat(std::string(1, letter), " ", v, " (", Quote(w->text), ")"));
      }
    }
    return absl::OkStatus();
  }

  // A move's target after incremental words (G91) added up: within the ranges too.
  absl::Status CheckTarget(const Vector3& p, const std::array<bool, 3>& p_known,
                           const std::array<double, 3>& angle) const {
    const InputUnit length{LengthScale(), LengthUnitName()};
    for (int i = 0; i < 3; ++i) {
      if (p_known[i]) {
        if (std::string v = RangeViolation(p[i] / LengthScale(), kCoordinateRange, length);
            !v.empty()) {
          return Error(absl::StrCat("the position's ", std::string(1, "XYZ"[i]), " ", v));
        }
      }
      if (std::string v = RangeViolation(angle[i] / kDegree, kAngleRange, kUnitDeg); !v.empty()) {
        return Error(absl::StrCat("the angle ", std::string(1, "ABC"[i]), " ", v));
      }
    }
    return absl::OkStatus();
  }

  // Records what shows the program was posted for a machine; refuses A/B/C read as angles then.
  absl::Status NoteMachineSignature(absl::string_view what) {
    if (options_.machine || signature_line_ != 0) return absl::OkStatus();
    signature_line_ = line_;
    signature_ = std::string(what);
    return CheckAngleWords();
  }

  absl::Status NoteRotaryWord(const Word& word) {
    if (options_.machine) {
      if (!declared_[RotaryIndex(word.letter)]) {
        std::vector<std::string> letters;
        for (const RotaryAxis& axis : options_.machine->rotary_axes) {
          letters.emplace_back(1, axis.letter);
        }
        return Error(absl::StrCat("word ", Quote(word.text),
                                  " names a rotary axis the declared machine does not have (",
                                  absl::StrJoin(letters, ", "), ")"));
      }
      return absl::OkStatus();
    }
    if (first_rotary_line_ == 0) {
      first_rotary_line_ = line_;
      first_rotary_ = std::string(word.text);
    }
    return CheckAngleWords();
  }

  absl::Status CheckAngleWords() const {
    if (signature_line_ == 0 || first_rotary_line_ == 0) return absl::OkStatus();
    return ErrorAt(first_rotary_line_,
                   absl::StrCat(Quote(first_rotary_),
                                " is a machine rotary axis word, not a tool angle: the program "
                                "is posted for a machine (",
                                signature_, " on line ", signature_line_,
                                "); declare the machine's rotary axes "
                                "(ToolpathReadOptions::machine) to read it"));
  }

  absl::Status ExecuteBlock(const std::vector<Word>& words) {
    std::array<const Word*, 26> single{};
    std::vector<std::pair<int, const Word*>> g_codes;  // tenths, word
    std::array<const Word*, 13> group_word{};
    std::vector<int> m_codes;
    bool has_rotary = false;
    for (const Word& word : words) {
      if (word.letter == 'G') {
        const double tenths_value = word.value * 10.0;
        const double rounded = std::round(tenths_value);
        const GCode* code = nullptr;
        if (std::abs(tenths_value - rounded) < 1e-6 && rounded >= 0 && rounded < 1e6) {
          const int tenths = static_cast<int>(rounded);
          for (const GCode& known : kGCodes) {
            if (known.tenths == tenths) code = &known;
          }
          if (code == nullptr) {
            for (const Refusal& refusal : kRefusedGCodes) {
              if (tenths >= refusal.first_tenths && tenths <= refusal.last_tenths) {
                return Error(absl::StrCat("unsupported word: ", Quote(word.text), " (",
                                          refusal.reason, ")"));
              }
            }
          }
        }
        if (code == nullptr) return Error(absl::StrCat("unsupported word: ", Quote(word.text)));
        const Word*& previous = group_word[static_cast<int>(code->group)];
        if (previous != nullptr) {
          return Error(absl::StrCat("two codes of one modal group in a block: ",
                                    Quote(previous->text), " and ", Quote(word.text)));
        }
        previous = &word;
        g_codes.emplace_back(code->tenths, &word);
        continue;
      }
      if (word.letter == 'M') {
        const double rounded = std::round(word.value);
        bool known = false;
        if (rounded == word.value) {
          for (int m : kMCodes) known = known || m == rounded;
        }
        if (!known) {
          const char* reason = (rounded == 98 || rounded == 99) && rounded == word.value
                                   ? " (subprogram calls are not supported)"
                                   : "";
          return Error(absl::StrCat("unsupported word: ", Quote(word.text), reason));
        }
        m_codes.push_back(static_cast<int>(rounded));
        continue;
      }
      switch (word.letter) {
        case 'X':
        case 'Y':
        case 'Z':
        case 'A':
        case 'B':
        case 'C':
        case 'F':
        case 'S':
        case 'T':
        case 'H':
        case 'P':
        case 'I':
        case 'J':
        case 'K':
        case 'R':
          break;
        default:
          return Error(absl::StrCat("unsupported word: ", Quote(word.text)));
      }
      const Word*& slot = single[word.letter - 'A'];
      if (slot != nullptr) {
        return Error(absl::StrCat("word '", std::string(1, word.letter),
                                  "' appears twice in the block: ", Quote(slot->text), " and ",
                                  Quote(word.text)));
      }
      slot = &word;
      if (word.letter == 'A' || word.letter == 'B' || word.letter == 'C') has_rotary = true;
    }
    const auto word_of = [&](char letter) { return single[letter - 'A']; };

    // Modal settings first, in the order a controller applies them (RS274NGC 3.8).
    int non_modal = -1;
    std::optional<Motion> motion;
    for (const auto& [tenths, word] : g_codes) {
      switch (tenths) {
        case 0:
          motion = Motion::kRapid;
          break;
        case 10:
          motion = Motion::kLinear;
          break;
        case 20:
          motion = Motion::kArcClockwise;
          break;
        case 30:
          motion = Motion::kArcCounterclockwise;
          break;
        case 170:
          plane_ = Plane::kXY;
          break;
        case 180:
          plane_ = Plane::kZX;
          break;
        case 190:
          plane_ = Plane::kYZ;
          break;
        case 200:
          units_ = LengthUnit::kIn;
          break;
        case 210:
          units_ = LengthUnit::kMm;
          break;
        case 430:
        case 490:
          tcpc_ = false;
          break;
        case 434:
        case 2340:
          tcpc_ = true;
          if (absl::Status s =
                  NoteMachineSignature(absl::StrCat(word->text, " tool centre point control"));
              !s.ok()) {
            return s;
          }
          break;
        case 540:
        case 550:
        case 560:
        case 570:
        case 580:
        case 590:
          if (work_offset_line_ == 0) {
            work_offset_ = tenths;
            work_offset_line_ = line_;
          } else if (work_offset_ != tenths) {
            return Error(absl::StrCat("work offset changes from ", GName(work_offset_), " (line ",
                                      work_offset_line_, ") to ", Quote(word->text),
                                      ": the poses would be in two frames"));
          }
          break;
        case 900:
          absolute_ = true;
          break;
        case 910:
          absolute_ = false;
          break;
        case 901:
          arc_center_absolute_ = true;
          break;
        case 911:
          arc_center_absolute_ = false;
          break;
        case 40:
        case 280:
        case 300:
        case 530:
          non_modal = tenths;
          break;
        default:  // G40, G80, G94, G98, G99, G255: nothing to do
          break;
      }
    }
    if (const Word* f = word_of('F')) {
      if (!(f->value > 0)) return Error(absl::StrCat("feed must be > 0: ", Quote(f->text)));
      const std::string unit = absl::StrCat(LengthUnitName(), "/min");
      const InputUnit per_minute{LengthScale() / internal::kSecondsPerMinute, unit.c_str()};
      if (std::string v = RangeViolation(f->value, kFeedRange, per_minute); !v.empty()) {
        return Error(absl::StrCat("feed ", v, " (", Quote(f->text), ")"));
      }
      feed_ = f->value * LengthScale() / internal::kSecondsPerMinute;
    }
    if (const Word* s = word_of('S'); s != nullptr && s->value < 0) {
      return Error(absl::StrCat("spindle speed must be >= 0: ", Quote(s->text)));
    }
    if (const Word* h = word_of('H');
        h != nullptr && (h->value < 0 || h->value != std::floor(h->value))) {
      return Error(
          absl::StrCat("tool length offset number must be a whole number >= 0: ", Quote(h->text)));
    }
    if (motion) motion_ = *motion;
    for (int m : m_codes) {
      if (m == 2 || m == 30) program_end_line_ = line_;
    }

    if (non_modal == 40) return Dwell(single);
    if (absl::Status s = CheckAxisWords(single); !s.ok()) return s;
    if (const Word* p = word_of('P')) {
      return Error(absl::StrCat("word ", Quote(p->text), " is only read with G4 (dwell)"));
    }
    if (has_rotary) {
      for (char letter : {'A', 'B', 'C'}) {
        if (const Word* w = word_of(letter)) {
          if (absl::Status s = NoteRotaryWord(*w); !s.ok()) return s;
        }
      }
    }
    if (non_modal == 280 || non_modal == 300 || non_modal == 530) {
      return MachinePositionMove(non_modal, single, has_rotary);
    }

    const bool has_linear = word_of('X') || word_of('Y') || word_of('Z');
    const bool is_arc = motion_ == Motion::kArcClockwise || motion_ == Motion::kArcCounterclockwise;
    if (!is_arc) {
      for (char letter : {'I', 'J', 'K', 'R'}) {
        if (const Word* w = word_of(letter)) {
          return Error(absl::StrCat("word ", Quote(w->text), " is only read in an arc (G2/G3)"));
        }
      }
    }
    if (!has_linear && !has_rotary) return absl::OkStatus();
    if (motion_ == Motion::kNone) {
      return Error("axis words with no motion mode in effect (program G0, G1, G2 or G3)");
    }
    if (is_arc) return ArcMove(single, has_rotary);
    return LinearMove(single);
  }

  absl::Status Dwell(const std::array<const Word*, 26>& single) {
    for (char letter : {'Y', 'Z', 'A', 'B', 'C', 'I', 'J', 'K', 'R'}) {
      if (const Word* w = single[letter - 'A']) {
        return Error(absl::StrCat("word ", Quote(w->text), " in a G4 (dwell) block"));
      }
    }
    for (char letter : {'P', 'X'}) {
      if (const Word* w = single[letter - 'A']; w != nullptr && w->value < 0) {
        return Error(absl::StrCat("dwell time must be >= 0: ", Quote(w->text)));
      }
    }
    return absl::OkStatus();
  }

  // G28/G30/G53: no waypoint; the axes named leave the known workpiece positions.
  absl::Status MachinePositionMove(int code, const std::array<const Word*, 26>& single,
                                   bool has_rotary) {
    for (char letter : {'I', 'J', 'K', 'R'}) {
      if (const Word* w = single[letter - 'A']) {
        return Error(absl::StrCat("word ", Quote(w->text), " in a ", GName(code), " block"));
      }
    }
    if (has_rotary && !options_.machine) {
      const char* letter = single['A' - 'A'] ? "A" : single['B' - 'A'] ? "B" : "C";
      if (absl::Status s = NoteMachineSignature(
              absl::StrCat(GName(code), " moving rotary axis ", letter, " to a machine position"));
          !s.ok()) {
        return s;
      }
    }
    bool any = false;
    for (char letter : {'X', 'Y', 'Z'}) {
      if (single[letter - 'A']) {
        position_known_[LinearIndex(letter)] = false;
        any = true;
      }
    }
    for (char letter : {'A', 'B', 'C'}) {
      if (!single[letter - 'A']) continue;
      any = true;
      const int index = RotaryIndex(letter);
      if (code == 280) {
        angle_[index] = 0;  // home: the machine zero of the axis
        angle_known_[index] = true;
      } else {
        angle_known_[index] = false;
      }
    }
    if (!any && code == 280) position_known_ = {false, false, false};  // G28 alone: all home
    return absl::OkStatus();
  }

  // The target of a move: X Y Z [m] and A B C [rad] after this block's words.
  void Target(const std::array<const Word*, 26>& single, Vector3* p, std::array<bool, 3>* p_known,
              std::array<double, 3>* angle, std::array<bool, 3>* angle_known) const {
    *p = position_;
    *p_known = position_known_;
    *angle = angle_;
    *angle_known = angle_known_;
    const double scale = LengthScale();
    for (char letter : {'X', 'Y', 'Z'}) {
      const Word* w = single[letter - 'A'];
      if (w == nullptr) continue;
      const int i = LinearIndex(letter);
      if (absolute_) {
        (*p)[i] = w->value * scale;
        (*p_known)[i] = true;
      } else {
        (*p)[i] += w->value * scale;  // stays unknown when unknown
      }
    }
    for (char letter : {'A', 'B', 'C'}) {
      const Word* w = single[letter - 'A'];
      if (w == nullptr) continue;
      const int i = RotaryIndex(letter);
      if (absolute_) {
        (*angle)[i] = w->value * kDegToRad;
        (*angle_known)[i] = true;
      } else {
        (*angle)[i] += w->value * kDegToRad;
      }
    }
  }

  // The tool orientation at the current angles (error when the machine's is undefined).
  absl::Status Orientation(Matrix3* R, std::optional<double>* gamma) const {
    if (!options_.machine) {
      *R = RotationFromPaperAngles(angle_[0], angle_[1], angle_[2]);
      *gamma = angle_[2];
      return absl::OkStatus();
    }
    gamma->reset();
    Matrix3 R_MW = Matrix3::Identity();
    Matrix3 R_MH = Matrix3::Identity();
    bool turned = false;
    for (const RotaryAxis& axis : options_.machine->rotary_axes) {
      const int i = RotaryIndex(axis.letter);
      if (!angle_known_[i]) {
        return Error(absl::StrCat("rotary axis ", std::string(1, axis.letter),
                                  " has no known position here (never programmed, or sent to a "
                                  "machine position by G30/G53); program it before this move"));
      }
      const double theta = angle_[i];
      if (std::abs(std::remainder(theta, 2 * std::numbers::pi)) > 1e-9) turned = true;
      const Vector3 d = axis.direction.normalized();
      if (axis.carrier == RotaryAxisCarrier::kTable) {
        R_MW = R_MW * AxisAngle(d, -theta);
      } else {
        R_MH = R_MH * AxisAngle(d, theta);
      }
    }
    if (turned && !tcpc_) {
      std::vector<std::string> angles;
      for (const RotaryAxis& axis : options_.machine->rotary_axes) {
        angles.push_back(absl::StrCat(std::string(1, axis.letter),
                                      angle_[RotaryIndex(axis.letter)] / kDegToRad));
      }
      return Error(absl::StrCat(
          "the rotary axes are turned (", absl::StrJoin(angles, " "),
          ") but no tool centre point control (G234, G43.4) is active, so X Y Z are machine "
          "positions, not tool tip positions in the workpiece"));
    }
    *R = R_MW.transpose() * R_MH;
    return absl::OkStatus();
  }

  absl::Status AddWaypoint(const Vector3& p, const Matrix3& R, const std::optional<double>& gamma,
                           bool rapid) {
    if (toolpath_.waypoints.size() >= kMaxGcodeWaypoints) {
      return absl::ResourceExhaustedError(absl::StrCat(toolpath_.source, ":", line_,
                                                       ": more than the limit of ",
                                                       kMaxGcodeWaypoints, " waypoints"));
    }
    for (int i = 0; i < 3; ++i) {
      const InputUnit length{LengthScale(), LengthUnitName()};
      if (std::string v = RangeViolation(p[i] / LengthScale(), kCoordinateRange, length);
          !v.empty()) {
        return Error(absl::StrCat("the position's ", std::string(1, "XYZ"[i]), " ", v));
      }
    }
    Waypoint waypoint;
    waypoint.p = p;
    waypoint.R = R;
    waypoint.gamma = gamma;
    waypoint.rapid = rapid;
    waypoint.feed = rapid ? options_.rapid_feed : feed_;
    waypoint.source_line = line_;
    toolpath_.waypoints.push_back(waypoint);
    return absl::OkStatus();
  }

  absl::Status LinearMove(const std::array<const Word*, 26>& single) {
    Vector3 p;
    std::array<bool, 3> p_known, angle_known;
    std::array<double, 3> angle;
    Target(single, &p, &p_known, &angle, &angle_known);
    if (absl::Status s = CheckTarget(p, p_known, angle); !s.ok()) return s;
    position_ = p;
    position_known_ = p_known;
    angle_ = angle;
    angle_known_ = angle_known;
    if (!(p_known[0] && p_known[1] && p_known[2])) return absl::OkStatus();  // positioning move
    Matrix3 R;
    std::optional<double> gamma;
    if (absl::Status s = Orientation(&R, &gamma); !s.ok()) return s;
    return AddWaypoint(p, R, gamma, motion_ == Motion::kRapid);
  }

  absl::Status ArcMove(const std::array<const Word*, 26>& single, bool has_rotary) {
    if (has_rotary) {
      return Error("rotary or angle words (A B C) in an arc block (G2/G3) are not supported");
    }
    if (!(position_known_[0] && position_known_[1] && position_known_[2])) {
      return Error("arc (G2/G3) from an unknown position (program X, Y and Z first)");
    }
    // Plane axes: first, second in the plane, and the normal.
    int a = 0, b = 1, n = 2;
    char center_letters[3] = {'I', 'J', 'K'};
    if (plane_ == Plane::kZX) {
      a = 2, b = 0, n = 1;
    } else if (plane_ == Plane::kYZ) {
      a = 1, b = 2, n = 0;
    }
    const Word* off_plane = single[center_letters[n] - 'A'];
    if (off_plane != nullptr) {
      return Error(
          absl::StrCat("word ", Quote(off_plane->text), " is along the normal of the arc's plane"));
    }
    Vector3 end;
    std::array<bool, 3> end_known, angle_known;
    std::array<double, 3> angle;
    Target(single, &end, &end_known, &angle, &angle_known);
    if (absl::Status s = CheckTarget(end, end_known, angle); !s.ok()) return s;
    const Vector3 start = position_;
    Vector3 normal = Vector3::Zero();
    normal[n] = motion_ == Motion::kArcCounterclockwise ? 1.0 : -1.0;
    const double scale = LengthScale();
    const Word* radius_word = single['R' - 'A'];
    const Word* ci = single[center_letters[a] - 'A'];
    const Word* cj = single[center_letters[b] - 'A'];
    Vector3 center = start;
    double sweep = 0;
    if (radius_word != nullptr) {
      if (ci != nullptr || cj != nullptr) {
        return Error("an arc gives both R and I/J/K; give one");
      }
      const double r = radius_word->value * scale;
      Vector3 chord = end - start;
      chord[n] = 0;
      const double length = chord.norm();
      if (!(std::abs(r) > 0) || length < 1e-12) {
        return Error(
            absl::StrCat("an arc by radius needs R != 0 and an end point apart from the "
                         "start: ",
                         Quote(radius_word->text)));
      }
      if (length > 2 * std::abs(r) * (1 + 1e-6) + 1e-8) {
        return Error(absl::StrCat("arc radius ", Quote(radius_word->text),
                                  " is smaller than half the distance to the end point"));
      }
      const double half = std::min(length / 2, std::abs(r));
      const double height = std::sqrt(std::max(0.0, r * r - half * half));
      Vector3 midpoint = start + chord / 2;
      // The centre lies left of the chord (seen along the normal of the motion's turn) for
      // the shorter arc, right of it for the longer (R < 0).
      const Vector3 left = normal.cross(chord / length);
      center = midpoint + left * (r > 0 ? height : -height);
      center[n] = start[n];
    } else {
      if (ci == nullptr && cj == nullptr) {
        return Error("an arc (G2/G3) needs its centre (I J K) or its radius (R)");
      }
      if (arc_center_absolute_) {
        center[a] = ci ? ci->value * scale : start[a];
        center[b] = cj ? cj->value * scale : start[b];
      } else {
        center[a] = start[a] + (ci ? ci->value * scale : 0.0);
        center[b] = start[b] + (cj ? cj->value * scale : 0.0);
      }
    }
    internal::Arc arc{start, end, center, normal, 0};
    const double r0 = internal::ArcRadiusAt(arc, start);
    const double r1 = internal::ArcRadiusAt(arc, end);
    if (!(r0 > 1e-9 && r1 > 1e-9 && std::isfinite(r0) && std::isfinite(r1))) {
      return Error("arc start or end point is at the centre or out of range");
    }
    if (std::abs(r0 - r1) > 1e-5 + 1e-3 * std::max(r0, r1)) {
      return Error(absl::StrCat(
          "arc start and end are not on one circle: radius ", r0 / scale, " at the start, ",
          r1 / scale, " at the end [",
          internal::LengthUnitName(units_.value_or(options_.default_length_unit)), "]"));
    }
    Vector3 u0 = start - center, u1 = end - center;
    u0[n] = 0;
    u1[n] = 0;
    sweep = internal::ArcSweep(u0, u1, normal);
    arc.sweep = sweep;
    std::vector<internal::ArcPoint> points;
    const std::size_t room = kMaxGcodeWaypoints - toolpath_.waypoints.size();
    if (!internal::InterpolateArc(arc, options_.arc_tolerance, room, &points)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          toolpath_.source, ":", line_, ": the arc needs more than the limit of ",
          kMaxGcodeWaypoints, " waypoints at arc_tolerance ", options_.arc_tolerance, " m"));
    }
    position_ = end;
    Matrix3 R;
    std::optional<double> gamma;
    if (absl::Status s = Orientation(&R, &gamma); !s.ok()) return s;
    for (const internal::ArcPoint& point : points) {
      if (absl::Status s = AddWaypoint(point.p, R, gamma, false); !s.ok()) return s;
    }
    return AddWaypoint(end, R, gamma, false);
  }

  const ToolpathReadOptions& options_;
  InterruptPoller poller_;
  Toolpath toolpath_;
  int line_ = 0;
  bool tape_opened_ = false;
  bool seen_block_ = false;
  int program_end_line_ = 0;

  // Modal state.
  Motion motion_ = Motion::kNone;
  Plane plane_ = Plane::kXY;
  std::optional<LengthUnit> units_;
  bool absolute_ = true;
  bool arc_center_absolute_ = false;
  bool tcpc_ = false;
  std::optional<double> feed_;  // [m/s]
  int work_offset_ = 0;
  int work_offset_line_ = 0;

  // Position [m] and angles [rad]; unknown until programmed (angles: when a machine is
  // declared; the paper's angles start at 0).
  Vector3 position_ = Vector3::Zero();
  std::array<bool, 3> position_known_ = {false, false, false};
  std::array<double, 3> angle_ = {0, 0, 0};
  std::array<bool, 3> angle_known_ = {true, true, true};
  std::array<bool, 3> declared_ = {false, false, false};

  // Machine-program detection (no machine declared).
  int signature_line_ = 0;
  std::string signature_;
  int first_rotary_line_ = 0;
  std::string first_rotary_;
};

}  // namespace

absl::StatusOr<Toolpath> ParseGcode(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options) {
  return GcodeParser(source, options).Parse(absl::string_view(text.data(), text.size()));
}

absl::StatusOr<Toolpath> ReadGcode(const std::string& path, const ToolpathReadOptions& options) {
  return ReadToolpath(path, ToolpathFormat::kGcode, options);
}

}  // namespace cellpath::core
