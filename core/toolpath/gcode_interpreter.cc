#include "core/toolpath/gcode_interpreter.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/input_ranges.h"
#include "core/toolpath/gcode.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core::gcode {
namespace {

using internal::kDegToRad;
using internal::Quote;

// Longest dwell accepted [s] (a day): longer is a unit mistake (Fanuc's P in ms read as s).
constexpr double kMaxDwell = kDwellRange.max;
// G73's chip-breaking retract and G83's clearance above the previous peck (LinuxCNC: 0.010 in
// or 0.254 mm, whatever the program's unit).
constexpr double kPeckClearance = 0.254e-3;

enum class Group {
  kMotion,
  kPlane,
  kDistance,
  kArcDistance,
  kUnits,
  kFeedMode,
  kCutterCompensation,
  kLengthCompensation,  // G43, G43.4, G49, G234 (Haas group 08)
  kWorkOffset,
  kCannedReturn,
  kPathControl,
  kNonModal,  // G4, G10, G28, G30, G52, G53, G92, G92.1–.3
  kExactStopBlock,
  kDynamicWorkOffset,
  kCannedCancel,  // G80: its own group as on Fanuc (group 09), so `G0 G80` is one block
  kCount,
};

struct GCode {
  int tenths;  // the code times ten: G43.4 → 434
  Group group;
};

constexpr GCode kGCodes[] = {
    {0, Group::kMotion},
    {10, Group::kMotion},
    {20, Group::kMotion},
    {30, Group::kMotion},
    {40, Group::kNonModal},
    {90, Group::kExactStopBlock},
    {100, Group::kNonModal},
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
    {520, Group::kNonModal},
    {530, Group::kNonModal},
    {540, Group::kWorkOffset},
    {550, Group::kWorkOffset},
    {560, Group::kWorkOffset},
    {570, Group::kWorkOffset},
    {580, Group::kWorkOffset},
    {590, Group::kWorkOffset},
    {591, Group::kWorkOffset},
    {592, Group::kWorkOffset},
    {593, Group::kWorkOffset},
    {610, Group::kPathControl},
    {611, Group::kPathControl},
    {640, Group::kPathControl},
    {730, Group::kMotion},
    {800, Group::kCannedCancel},
    {810, Group::kMotion},
    {820, Group::kMotion},
    {830, Group::kMotion},
    {850, Group::kMotion},
    {860, Group::kMotion},
    {890, Group::kMotion},
    {900, Group::kDistance},
    {910, Group::kDistance},
    {901, Group::kArcDistance},
    {911, Group::kArcDistance},
    {920, Group::kNonModal},
    {921, Group::kNonModal},
    {922, Group::kNonModal},
    {923, Group::kNonModal},
    {930, Group::kFeedMode},
    {940, Group::kFeedMode},
    {980, Group::kCannedReturn},
    {990, Group::kCannedReturn},
    {2340, Group::kLengthCompensation},
    {2550, Group::kDynamicWorkOffset},
};

// G codes refused with a reason (others unknown are refused plainly).
struct Refusal {
  int first_tenths, last_tenths;
  const char* reason;
};

constexpr Refusal kRefusedGCodes[] = {
    {410, 420, "cutter radius compensation changes the path; post with G40"},
    {411, 411, "cutter radius compensation changes the path; post with G40"},
    {421, 421, "cutter radius compensation changes the path; post with G40"},
    {431, 431, "dynamic tool length offsets are not supported"},
    {432, 432, "additional tool length offsets are not supported"},
    {435, 435, "tool centre point control with I J K tool-axis vectors is not supported"},
    {680, 680, "coordinate rotation is not supported"},
    {682, 682, "tilted work planes are not supported"},
    {531, 531, "tilted work planes are not supported"},
    {740, 740,
     "tapping needs a feed synchronized with the spindle, which a robot path does not model"},
    {840, 840,
     "tapping needs a feed synchronized with the spindle, which a robot path does not model"},
    {841, 842,
     "tapping needs a feed synchronized with the spindle, which a robot path does not model"},
    {330, 331, "spindle-synchronized motion is not modelled"},
    {760, 760, "threading cycles need a spindle-synchronized feed, which is not modelled"},
    {870, 870, "back boring (G87) is not supported (LinuxCNC leaves it undefined)"},
    {880, 880, "G88 (stop for a manual retract) is not supported (LinuxCNC leaves it undefined)"},
    {950, 950,
     "feed per revolution needs the spindle speed along the path, which is not modelled; post "
     "with G94 (per minute) or G93 (inverse time)"},
    {2540, 2540, "dynamic work offsets are not supported"},
    {50, 53, "splines and NURBS are not supported"},
    {381, 385, "probing moves end where the probe touches, which is not known before the run"},
};

std::string GName(int tenths) {
  return tenths % 10 == 0 ? absl::StrCat("G", tenths / 10)
                          : absl::StrCat("G", tenths / 10, ".", tenths % 10);
}

int RotaryIndex(char letter) { return letter - 'A'; }
int LinearIndex(char letter) { return letter - 'X'; }

std::string SystemName(int system) {
  return system <= 6 ? absl::StrCat("G", 53 + system) : absl::StrCat("G59.", system - 6);
}

std::string Lower(absl::string_view s) {
  std::string out(s);
  for (char& c : out) c = absl::ascii_tolower(static_cast<unsigned char>(c));
  return out;
}

}  // namespace

struct Interpreter::Single {
  std::array<const Word*, 26> w{};
  const Word* operator()(char letter) const { return w[letter - 'A']; }
};

Interpreter::Interpreter(const std::string& source, const ToolpathReadOptions& options)
    : options_(options), max_waypoints_(std::min(options.max_waypoints, kMaxGcodeWaypoints)) {
  toolpath_.source = source;
  toolpath_.frame = "workpiece";
}

absl::Status Interpreter::Begin() {
  if (absl::Status s = internal::ValidateReadOptions(options_); !s.ok()) return s;
  if (options_.machine && options_.abc_angles) {
    return absl::InvalidArgumentError(
        "ToolpathReadOptions: machine (--rotary-axes) and abc_angles (--abc-angles) say two "
        "things about A B C; give one");
  }
  if (options_.machine) {
    abc_ = Abc::kMachine;
    for (const RotaryAxis& axis : options_.machine->rotary_axes) {
      declared_[RotaryIndex(axis.letter)] = true;
      angle_known_[RotaryIndex(axis.letter)] = false;
    }
  } else if (options_.abc_angles) {
    abc_ = Abc::kAngles;
  }
  return absl::OkStatus();
}

absl::Status Interpreter::Error(absl::string_view message) const {
  return absl::InvalidArgumentError(absl::StrCat(toolpath_.source, ":", line_, ": ", message,
                                                 context_ ? *context_ : std::string()));
}

double Interpreter::LengthScale() const {
  return internal::MetresPer(units_.value_or(options_.default_length_unit));
}

const char* Interpreter::LengthUnitName() const {
  return units_.value_or(options_.default_length_unit) == LengthUnit::kIn ? "in" : "mm";
}

void Interpreter::Note(bool warning, std::string message) {
  ToolpathNote note;
  note.waypoint = static_cast<int>(toolpath_.waypoints.size());
  note.source_line = line_;
  note.warning = warning;
  note.message = std::move(message);
  toolpath_.notes.push_back(std::move(note));
}

void Interpreter::CountCode(int m, const char* what, bool warning) {
  CodeCount& count = m_codes_[m];
  if (count.count++ == 0) {
    count.first_line = line_;
    count.waypoint = static_cast<int>(toolpath_.waypoints.size());
    count.what = what;
    count.warning = warning;
  }
}

void Interpreter::Stop(StopKind kind, double dwell) {
  if (toolpath_.waypoints.empty()) return;
  Waypoint& w = toolpath_.waypoints.back();
  w.stop = std::max(w.stop, kind);
  w.dwell += dwell;
}

// `(cellpath: abc=angles)`: the program says its A B C are the paper's angles.
absl::Status Interpreter::Directive(absl::string_view comment) {
  std::string text = Lower(internal::Trim(comment));
  if (text.rfind("cellpath:", 0) != 0) return absl::OkStatus();
  std::string body;
  for (char c : text.substr(9)) {
    if (c != ' ' && c != '\t') body.push_back(c);
  }
  if (body == "abc=angles") {
    if (options_.machine) {
      return Error(
          "the program says '(cellpath: abc=angles)' but the request declares the machine's "
          "rotary axes (--rotary-axes): give one");
    }
    abc_ = Abc::kAngles;
    if (abc_directive_line_ == 0) abc_directive_line_ = line_;
    return absl::OkStatus();
  }
  return Error(absl::StrCat("unknown cellpath directive ", Quote(comment),
                            " (known: '(cellpath: abc=angles)')"));
}

absl::Status Interpreter::CheckAxisWords(const Single& s) const {
  const InputUnit length{LengthScale(), LengthUnitName()};
  for (char letter : {'X', 'Y', 'Z', 'I', 'J', 'K', 'R', 'A', 'B', 'C'}) {
    const Word* w = s(letter);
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

void Interpreter::FixReference() {
  if (reference_ != 0) return;
  reference_ = system_;
  for (int k = 1; k <= 9; ++k) {
    for (int i = 0; i < 3; ++i) {
      if (k == reference_) {
        offset_[k][i] = 0.0;
      } else if (machine_origin_[k][i] && machine_origin_[reference_][i]) {
        offset_[k][i] = *machine_origin_[k][i] - *machine_origin_[reference_][i];
      }
    }
  }
}

std::optional<double> Interpreter::Offset(int system, int axis) const {
  if (reference_ == 0 || system == reference_) return 0.0;
  return offset_[system][axis];
}

MachineParameter Interpreter::Machine(int number) const {
  MachineParameter p;
  if (number == 5220) {
    p.known = true;
    p.value = system_;
    return p;
  }
  if (number == 5400) {
    if (tool_) {
      p.known = true;
      p.value = *tool_;
    } else {
      p.why = "the tool number, before any T word";
    }
    return p;
  }
  if (number >= 5420 && number <= 5425) {
    if (number <= 5422) {
      const int i = number - 5420;
      const std::optional<double> d = Offset(system_, i);
      if (position_known_[i] && d) {
        p.known = true;
        p.value = (position_[i] - *d - g92_[i]) / LengthScale();
      } else {
        p.why = absl::StrCat("the current ", std::string(1, "XYZ"[i]), " position, not known here");
      }
    } else {
      const int i = number - 5423;
      if (angle_known_[i]) {
        p.known = true;
        p.value = angle_[i] / kDegToRad;
      } else {
        p.why = absl::StrCat("the current ", std::string(1, "ABC"[i]), " position, not known here");
      }
    }
    return p;
  }
  if (number >= 5161 && number <= 5186) p.why = "the G28/G30 home positions";
  if (number >= 5210 && number <= 5219) p.why = "the G92 offsets";
  if (number >= 5221 && number <= 5390) {
    p.why = absl::StrCat("the ", SystemName((number - 5201) / 20), " work offset");
  }
  if (number >= 5401 && number <= 5413) p.why = "the tool's offsets";
  if (number == 5399) p.why = "the result of M66";
  if (number >= 5426 && number <= 5428) p.why = "the U V W positions";
  return p;
}

absl::Status Interpreter::Execute(const Block& block, BlockResult* result) {
  *result = BlockResult{};
  block_exact_stop_ = false;
  block_first_waypoint_ = static_cast<int>(toolpath_.waypoints.size());
  for (absl::string_view comment : block.comments) {
    if (absl::Status s = Directive(comment); !s.ok()) return s;
  }

  Single s;
  std::array<const Word*, static_cast<int>(Group::kCount)> group_word{};
  std::array<int, static_cast<int>(Group::kCount)> group_code{};
  group_code.fill(-1);
  std::vector<const Word*> m_words;
  bool has_rotary = false;
  for (const Word& word : block.words) {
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
              return Error(
                  absl::StrCat("unsupported word: ", Quote(word.text), " (", refusal.reason, ")"));
            }
          }
        }
      }
      if (code == nullptr) return Error(absl::StrCat("unsupported word: ", Quote(word.text)));
      const int g = static_cast<int>(code->group);
      if (group_word[g] != nullptr) {
        return Error(absl::StrCat("two codes of one modal group in a block: ",
                                  Quote(group_word[g]->text), " and ", Quote(word.text)));
      }
      group_word[g] = &word;
      group_code[g] = code->tenths;
      continue;
    }
    if (word.letter == 'M') {
      if (word.value != std::round(word.value) || word.value < 0 || word.value > 9999) {
        return Error(
            absl::StrCat("unsupported word: ", Quote(word.text), " (an M code is a whole number)"));
      }
      m_words.push_back(&word);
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
      case 'Q':
      case 'L':
      case 'I':
      case 'J':
      case 'K':
      case 'R':
        break;
      case 'D':
        return Error(absl::StrCat("unsupported word: ", Quote(word.text),
                                  " (D is the cutter radius of G41/G42, which are not supported)"));
      default:
        return Error(absl::StrCat("unsupported word: ", Quote(word.text)));
    }
    const Word*& slot = s.w[word.letter - 'A'];
    if (slot != nullptr) {
      return Error(absl::StrCat("word '", std::string(1, word.letter),
                                "' appears twice in the block: ", Quote(slot->text), " and ",
                                Quote(word.text)));
    }
    slot = &word;
    if (word.letter == 'A' || word.letter == 'B' || word.letter == 'C') has_rotary = true;
  }
  const auto code_of = [&](Group g) { return group_code[static_cast<int>(g)]; };
  const auto word_of_group = [&](Group g) { return group_word[static_cast<int>(g)]; };
  int motion_code = code_of(Group::kMotion);
  if (motion_code < 0 && code_of(Group::kCannedCancel) == 800) motion_code = 800;
  const int non_modal = code_of(Group::kNonModal);

  // Words every block may use, checked before anything runs.
  if (const Word* h = s('H'); h != nullptr && (h->value < 0 || h->value != std::floor(h->value))) {
    return Error(
        absl::StrCat("tool length offset number must be a whole number >= 0: ", Quote(h->text)));
  }
  if (const Word* sp = s('S'); sp != nullptr && sp->value < 0) {
    return Error(absl::StrCat("spindle speed must be >= 0: ", Quote(sp->text)));
  }
  if (has_rotary) {
    for (char letter : {'A', 'B', 'C'}) {
      const Word* w = s(letter);
      if (w == nullptr) continue;
      if (abc_ == Abc::kUndeclared) {
        return Error(absl::StrCat(
            Quote(w->text),
            ": the program does not say what its A B C words are; declare the machine's "
            "rotary axes (--rotary-axes, API PlanOptions.machine) to read them as the "
            "machine's axes, or say they are the paper's tool angles alpha beta gamma (a "
            "comment '(cellpath: abc=angles)' in the program, or --abc-angles, API "
            "PlanOptions.abc_angles)"));
      }
      if (abc_ == Abc::kMachine && !declared_[RotaryIndex(letter)]) {
        std::vector<std::string> letters;
        for (const RotaryAxis& axis : options_.machine->rotary_axes) {
          letters.emplace_back(1, axis.letter);
        }
        return Error(absl::StrCat("word ", Quote(w->text),
                                  " names a rotary axis the declared machine does not have (",
                                  absl::StrJoin(letters, ", "), ")"));
      }
    }
  }
  const bool cycle_now = motion_code >= 730 && motion_code != 800
                             ? true
                             : (motion_code < 0 && motion_ == Motion::kCycle);
  const bool g10 = non_modal == 100;
  const bool m98 =
      std::any_of(m_words.begin(), m_words.end(), [](const Word* w) { return w->value == 98; });
  // Letters read only with some codes.
  if (const Word* l = s('L'); l != nullptr && !g10 && !cycle_now && !m98) {
    return Error(absl::StrCat("word ", Quote(l->text),
                              " is only read with G10, a canned cycle (repeats) or M98"));
  }
  if (const Word* q = s('Q');
      q != nullptr &&
      !(cycle_now && (cycle_ == 83 || cycle_ == 73 || motion_code == 830 || motion_code == 730)) &&
      code_of(Group::kPathControl) != 640) {
    return Error(absl::StrCat("word ", Quote(q->text),
                              " is only read with G64 (naive CAM tolerance) and G73/G83 (peck)"));
  }
  if (const Word* p = s('P'); p != nullptr && non_modal != 40 && !g10 && !m98 &&
                              code_of(Group::kPathControl) != 640 && !cycle_now) {
    return Error(absl::StrCat("word ", Quote(p->text),
                              " is only read with G4 (dwell), G10, G64, a canned cycle and M98"));
  }

  // 1. Feed mode, then F.
  if (const int fm = code_of(Group::kFeedMode); fm >= 0) {
    const bool inverse = fm == 930;
    if (inverse != inverse_time_) {
      inverse_time_ = inverse;
      if (!inverse) {
        feed_.reset();
        feed_needed_ = true;
      }
    }
  }
  if (const Word* f = s('F')) {
    if (!(f->value > 0)) return Error(absl::StrCat("feed must be > 0: ", Quote(f->text)));
    if (!inverse_time_) {
      const std::string unit = absl::StrCat(LengthUnitName(), "/min");
      const InputUnit per_minute{LengthScale() / internal::kSecondsPerMinute, unit.c_str()};
      if (std::string v = RangeViolation(f->value, kFeedRange, per_minute); !v.empty()) {
        return Error(absl::StrCat("feed ", v, " (", Quote(f->text), ")"));
      }
      feed_ = f->value * LengthScale() / internal::kSecondsPerMinute;
      feed_needed_ = false;
    }
  }
  // 2. T, tool change (before the block's motion, as RS274NGC orders a block).
  if (const Word* t = s('T')) {
    if (!(t->value >= 0 && t->value <= 1e9) || t->value != std::floor(t->value)) {
      return Error(
          absl::StrCat("tool number must be a whole number in [0, 1e9]: ", Quote(t->text)));
    }
    tool_ = t->value;
    tool_comment_.clear();
    for (absl::string_view comment : block.comments) {
      const absl::string_view trimmed = internal::Trim(comment);
      if (!trimmed.empty() && Lower(trimmed).rfind("cellpath:", 0) != 0) {
        tool_comment_ = std::string(trimmed.substr(0, 80));
        break;
      }
    }
  }
  std::vector<int> stops;  // M0 M1 M60, after the motion
  for (const Word* m : m_words) {
    const int code = static_cast<int>(m->value);
    switch (code) {
      case 0:
      case 1:
      case 60:
        stops.push_back(code);
        break;
      case 2:
      case 30:
        result->end = true;
        break;
      case 6: {
        std::string comment = tool_comment_;
        if (comment.empty()) {
          for (absl::string_view c : block.comments) {
            const absl::string_view trimmed = internal::Trim(c);
            if (!trimmed.empty() && Lower(trimmed).rfind("cellpath:", 0) != 0) {
              comment = std::string(trimmed.substr(0, 80));
              break;
            }
          }
        }
        Stop(StopKind::kToolChange, 0);
        if (tool_) {
          Note(false, absl::StrCat("tool change (M6) at line ", line_, " to tool T",
                                   static_cast<long long>(*tool_),
                                   comment.empty() ? "" : absl::StrCat(" (", comment, ")")));
        } else {
          Note(true, absl::StrCat("tool change (M6) at line ", line_,
                                  " with no T word before it: the tool is not known"));
        }
        break;
      }
      case 3:
      case 4:
      case 5:
        CountCode(code, "spindle", false);
        break;
      case 7:
      case 8:
      case 9:
        CountCode(code, "coolant", false);
        break;
      case 98:
        result->call = true;
        break;
      case 99:
        result->ret = true;
        break;
      case 428:
        tcpc_ = false;
        CountCode(code,
                  "LinuxCNC switchkins kinstype 0, identity kinematics in its 5-axis sim "
                  "configurations: X Y Z are machine positions, tool centre point control off",
                  false);
        break;
      case 429:
        tcpc_ = true;
        CountCode(code,
                  "LinuxCNC switchkins kinstype 1, the machine's 5-axis kinematics in its sim "
                  "configurations: X Y Z are the tool tip in the workpiece (tool centre point "
                  "control on)",
                  false);
        break;
      case 430:
        return Error(absl::StrCat(
            "unsupported word: ", Quote(m->text),
            " (LinuxCNC switchkins kinstype 2, user-provided kinematics, is not known here)"));
      default:
        CountCode(code,
                  code >= 100 && code <= 199
                      ? "a user M-code (it runs a program of the machine's own), read as not "
                        "moving the tool"
                      : "a code this reader does not know, read as not moving the tool",
                  true);
        break;
    }
  }
  if (result->call) {
    const Word* p = s('P');
    if (p == nullptr || p->value != std::floor(p->value) || p->value < 0 || p->value > 99999999) {
      return Error(
          "M98 needs P, the number of the O subprogram to call (a whole number up to 99999999)");
    }
    result->program = static_cast<int>(p->value);
    if (const Word* l = s('L')) {
      if (l->value != std::floor(l->value) || l->value < 0 || l->value > 1e6) {
        return Error(
            absl::StrCat("M98's repeat count must be a whole number >= 0: ", Quote(l->text)));
      }
      result->repeats = static_cast<int>(l->value);
    }
  }

  // 3. Dwell.
  if (non_modal == 40) {
    if (absl::Status st = Dwell(s, non_modal); !st.ok()) return st;
  }
  // 4. Plane, units, compensation, coordinate system, path control, distance, retract.
  if (const int c = code_of(Group::kPlane); c >= 0) {
    plane_ = c == 170 ? Plane::kXY : c == 180 ? Plane::kZX : Plane::kYZ;
  }
  if (const int c = code_of(Group::kUnits); c >= 0) {
    units_ = c == 200 ? LengthUnit::kIn : LengthUnit::kMm;
  }
  if (const int c = code_of(Group::kLengthCompensation); c >= 0) {
    tcpc_ = c == 434 || c == 2340;
  }
  if (const int c = code_of(Group::kWorkOffset); c >= 0) {
    const int system = c <= 590 ? (c - 530) / 10 : 6 + (c - 590);
    if (absl::Status st = SetCoordinateSystem(system); !st.ok()) return st;
  }
  if (const int c = code_of(Group::kPathControl); c >= 0) {
    exact_stop_mode_ = c != 640;
    if (c == 640) {
      if (const Word* p = s('P'); p != nullptr && p->value != 0) {
        const InputUnit length{LengthScale(), LengthUnitName()};
        if (std::string v = RangeViolation(p->value, kToleranceRange, length); !v.empty()) {
          return Error(absl::StrCat("G64's path tolerance P ", v, " (", Quote(p->text), ")"));
        }
        g64_tolerances_.emplace_back(p->value * LengthScale(), line_);
      }
      if (s('Q') != nullptr && g64_q_line_ == 0) g64_q_line_ = line_;
    }
  }
  if (code_of(Group::kExactStopBlock) == 90) block_exact_stop_ = true;
  if (const int c = code_of(Group::kDistance); c >= 0) absolute_ = c == 900;
  if (const int c = code_of(Group::kArcDistance); c >= 0) arc_center_absolute_ = c == 901;
  if (const int c = code_of(Group::kCannedReturn); c >= 0) retract_old_z_ = c == 980;

  if (non_modal == 40) {
    // The dwell's words are consumed; the block may still end with a stop.
  } else {
    if (absl::Status st = CheckAxisWords(s); !st.ok()) return st;
  }
  // 5. G10, G28, G30, G52, G53, G92.
  const bool axis_words = s('X') || s('Y') || s('Z') || has_rotary;
  if (non_modal == 100) {
    if (absl::Status st = G10(s); !st.ok()) return st;
  } else if (non_modal == 520 || (non_modal >= 920 && non_modal <= 923)) {
    if (absl::Status st = G92(non_modal, s); !st.ok()) return st;
  } else if (non_modal == 280 || non_modal == 300 || non_modal == 530) {
    if (motion_code >= 0 && motion_code != 0 && motion_code != 10) {
      const Word* mw = word_of_group(Group::kMotion) != nullptr
                           ? word_of_group(Group::kMotion)
                           : word_of_group(Group::kCannedCancel);
      return Error(absl::StrCat(Quote(mw->text), " with ", GName(non_modal), " in one block"));
    }
    if (motion_code >= 0) motion_ = motion_code == 0 ? Motion::kRapid : Motion::kLinear;
    if (absl::Status st = MachinePositionMove(non_modal, s, has_rotary); !st.ok()) return st;
  } else if (non_modal != 40) {
    // 6. Motion.
    if (motion_code >= 0) {
      switch (motion_code) {
        case 0:
          motion_ = Motion::kRapid;
          break;
        case 10:
          motion_ = Motion::kLinear;
          break;
        case 20:
          motion_ = Motion::kArcClockwise;
          break;
        case 30:
          motion_ = Motion::kArcCounterclockwise;
          break;
        case 800:
          motion_ = Motion::kNone;
          break;
        default:
          if (motion_ != Motion::kCycle || cycle_ != motion_code / 10) {
            cycle_r_.reset();
            cycle_z_.reset();
            cycle_q_.reset();
            cycle_p_.reset();
          }
          motion_ = Motion::kCycle;
          cycle_ = motion_code / 10;
          break;
      }
    }
    const bool is_arc = motion_ == Motion::kArcClockwise || motion_ == Motion::kArcCounterclockwise;
    if (!is_arc && motion_ != Motion::kCycle) {
      for (char letter : {'I', 'J', 'K', 'R'}) {
        if (const Word* w = s(letter)) {
          return Error(absl::StrCat("word ", Quote(w->text), " is only read in an arc (G2/G3)",
                                    letter == 'R' ? " or a canned cycle" : ""));
        }
      }
    }
    if (motion_ == Motion::kCycle) {
      if (axis_words || s('R')) {
        if (absl::Status st = Cycle(s, has_rotary); !st.ok()) return st;
      }
    } else if (axis_words) {
      if (motion_ == Motion::kNone) {
        return Error(motion_code == 800
                         ? "axis words with G80 (canned cycle off) and no motion mode"
                         : "axis words with no motion mode in effect (program G0, G1, G2 or G3)");
      }
      if (is_arc) {
        if (absl::Status st = ArcMove(s, has_rotary); !st.ok()) return st;
      } else if (absl::Status st = LinearMove(s); !st.ok()) {
        return st;
      }
    }
  }
  if (block_exact_stop_) {
    if (static_cast<int>(toolpath_.waypoints.size()) > block_first_waypoint_) {
      Stop(StopKind::kExactStop, 0);
    }
  }
  // 7. Stops after the motion.
  for (int code : stops) {
    Stop(StopKind::kProgramStop, 0);
    CountCode(code,
              code == 0   ? "program stop, read as a stop at rest"
              : code == 1 ? "optional stop, read as a stop at rest (the switch on)"
                          : "pallet change stop, read as a stop at rest",
              false);
  }
  return absl::OkStatus();
}

absl::Status Interpreter::Dwell(const Single& s, int) {
  for (char letter : {'Y', 'Z', 'A', 'B', 'C', 'I', 'J', 'K', 'R', 'Q', 'L'}) {
    if (const Word* w = s(letter)) {
      return Error(absl::StrCat("word ", Quote(w->text), " in a G4 (dwell) block"));
    }
  }
  const Word* p = s('P');
  const Word* x = s('X');
  if (p != nullptr && x != nullptr) {
    return Error("a G4 (dwell) block gives both P and X; give one, the time in seconds");
  }
  const Word* time = p != nullptr ? p : x;
  if (time == nullptr) return Error("G4 (dwell) needs P, the time in seconds");
  if (time->value < 0) return Error(absl::StrCat("dwell time must be >= 0: ", Quote(time->text)));
  if (time->value > kMaxDwell) {
    return Error(absl::StrCat("dwell time ", Quote(time->text), " is longer than a day (",
                              kMaxDwell, " s): P is in seconds"));
  }
  if (p != nullptr && p->literal && !p->has_point && p->value >= 100 && fanuc_dwell_line_ == 0) {
    fanuc_dwell_line_ = line_;
    fanuc_dwell_p_ = p->value;
  }
  if (toolpath_.waypoints.empty()) {
    Note(false, absl::StrCat("dwell (G4) at line ", line_,
                             " before the first move: the tool rests at its start"));
    return absl::OkStatus();
  }
  Stop(StopKind::kDwell, time->value);
  return absl::OkStatus();
}

absl::Status Interpreter::SetCoordinateSystem(int system) {
  if (reference_ != 0 && system != reference_) {
    for (int i = 0; i < 3; ++i) {
      if (!offset_[system][i]) {
        return Error(absl::StrCat(
            "the program switches to ", SystemName(system), " but never sets its ",
            std::string(1, "XYZ"[i]), " offset relative to ", SystemName(reference_),
            " (the frame of the poses, the first work offset used): set it with G10 L2 (both "
            "offsets) or G10 L20, or the poses would be in an unknown frame"));
      }
    }
  }
  system_ = system;
  return absl::OkStatus();
}

absl::Status Interpreter::G10(const Single& s) {
  const Word* l = s('L');
  const Word* p = s('P');
  if (l == nullptr) return Error("G10 needs L (L2 or L20: work offsets)");
  if (l->value != 2 && l->value != 20) {
    return Error(absl::StrCat("unsupported word: 'G10 ", l->text,
                              "' (only G10 L2 and L20, work offsets, are read; tool tables are "
                              "not modelled)"));
  }
  if (p == nullptr || p->value != std::floor(p->value) || p->value < 0 || p->value > 9) {
    return Error("G10 L2/L20 needs P0 to P9, the coordinate system (0: the active one)");
  }
  for (char letter : {'A', 'B', 'C', 'I', 'J', 'K', 'Q'}) {
    if (const Word* w = s(letter)) {
      return Error(absl::StrCat("word ", Quote(w->text),
                                " in G10: offsets of rotary axes are not supported"));
    }
  }
  if (const Word* r = s('R'); r != nullptr && r->value != 0) {
    return Error(absl::StrCat("word ", Quote(r->text),
                              " in G10: rotated coordinate systems are not supported"));
  }
  const int system = p->value == 0 ? system_ : static_cast<int>(p->value);
  if (reference_ != 0 && system == reference_) {
    return Error(absl::StrCat("G10 changes the offset of ", SystemName(system),
                              ", the frame the poses are in (the first work offset used), after "
                              "the first move"));
  }
  const double scale = LengthScale();
  for (char letter : {'X', 'Y', 'Z'}) {
    const Word* w = s(letter);
    if (w == nullptr) continue;
    const int i = LinearIndex(letter);
    if (l->value == 2) {
      machine_origin_[system][i] = w->value * scale;
      if (reference_ != 0 && machine_origin_[reference_][i]) {
        offset_[system][i] = w->value * scale - *machine_origin_[reference_][i];
      } else {
        offset_[system][i].reset();
      }
    } else {
      if (reference_ == 0 || !position_known_[i]) {
        return Error(absl::StrCat("G10 L20 sets ", SystemName(system), "'s ",
                                  std::string(1, letter),
                                  " from the current position, which is not known here"));
      }
      // The current position reads w->value in the system (its G92 offset included).
      offset_[system][i] = position_[i] - g92_[i] - w->value * scale;
      machine_origin_[system][i].reset();
      if (machine_origin_[reference_][i]) {
        machine_origin_[system][i] = *machine_origin_[reference_][i] + *offset_[system][i];
      }
    }
  }
  if (system == system_ && reference_ != 0) {
    return SetCoordinateSystem(system_);  // the active system must stay known
  }
  return absl::OkStatus();
}

absl::Status Interpreter::G92(int tenths, const Single& s) {
  for (char letter : {'A', 'B', 'C'}) {
    if (const Word* w = s(letter)) {
      return Error(absl::StrCat("word ", Quote(w->text), " in ", GName(tenths),
                                ": offsets of rotary axes are not supported"));
    }
  }
  if (tenths == 921 || tenths == 922) {
    g92_ = Vector3::Zero();
    if (tenths == 921) g92_saved_ = Vector3::Zero();
    return absl::OkStatus();
  }
  if (tenths == 923) {
    g92_ = g92_saved_;
    return absl::OkStatus();
  }
  const double scale = LengthScale();
  bool any = false;
  for (char letter : {'X', 'Y', 'Z'}) {
    const Word* w = s(letter);
    if (w == nullptr) continue;
    any = true;
    const int i = LinearIndex(letter);
    if (tenths == 520) {
      g92_[i] = w->value * scale;  // G52: the local offset itself
      continue;
    }
    const std::optional<double> d = Offset(system_, i);
    if (!position_known_[i] || !d) {
      return Error(absl::StrCat("G92 sets the ", std::string(1, letter),
                                " coordinate of the current position, which is not known here "
                                "(the program has not programmed it yet, or a home move left "
                                "it): the poses would be in an unknown frame"));
    }
    g92_[i] = position_[i] - *d - w->value * scale;
  }
  if (!any) return Error(absl::StrCat(GName(tenths), " needs at least one of X Y Z"));
  g92_saved_ = g92_;
  return absl::OkStatus();
}

// G28/G30/G53: no waypoint; the axes named leave the known workpiece positions.
absl::Status Interpreter::MachinePositionMove(int code, const Single& s, bool) {
  for (char letter : {'I', 'J', 'K', 'R'}) {
    if (const Word* w = s(letter)) {
      return Error(absl::StrCat("word ", Quote(w->text), " in a ", GName(code), " block"));
    }
  }
  started_ = true;
  bool any = false;
  for (char letter : {'X', 'Y', 'Z'}) {
    if (s(letter)) {
      position_known_[LinearIndex(letter)] = false;
      any = true;
    }
  }
  for (char letter : {'A', 'B', 'C'}) {
    if (!s(letter)) continue;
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

absl::Status Interpreter::Target(const Single& s, Vector3* w, std::array<bool, 3>* known,
                                 std::array<double, 3>* angle, std::array<bool, 3>* angle_known) {
  FixReference();
  *w = position_;
  *known = position_known_;
  *angle = angle_;
  *angle_known = angle_known_;
  const double scale = LengthScale();
  for (char letter : {'X', 'Y', 'Z'}) {
    const Word* word = s(letter);
    if (word == nullptr) continue;
    const int i = LinearIndex(letter);
    if (absolute_) {
      const std::optional<double> d = Offset(system_, i);
      if (!d) return SetCoordinateSystem(system_);
      (*w)[i] = word->value * scale + *d + g92_[i];
      (*known)[i] = true;
    } else if (!(*known)[i] && !started_) {
      return Error(absl::StrCat("incremental move (G91) of ", std::string(1, letter),
                                " from an unknown position (the program has not programmed "
                                "it yet): ",
                                Quote(word->text)));
    } else {
      (*w)[i] += word->value * scale;  // stays unknown when unknown
    }
  }
  for (char letter : {'A', 'B', 'C'}) {
    const Word* word = s(letter);
    if (word == nullptr) continue;
    const int i = RotaryIndex(letter);
    if (absolute_) {
      (*angle)[i] = word->value * kDegToRad;
      (*angle_known)[i] = true;
    } else {
      (*angle)[i] += word->value * kDegToRad;
    }
  }
  const InputUnit length{scale, LengthUnitName()};
  for (int i = 0; i < 3; ++i) {
    if ((*known)[i]) {
      if (std::string v = RangeViolation((*w)[i] / scale, kCoordinateRange, length); !v.empty()) {
        return Error(absl::StrCat("the position's ", std::string(1, "XYZ"[i]), " ", v));
      }
    }
    if (std::string v = RangeViolation((*angle)[i] / kDegree, kAngleRange, kUnitDeg); !v.empty()) {
      return Error(absl::StrCat("the angle ", std::string(1, "ABC"[i]), " ", v));
    }
  }
  return absl::OkStatus();
}

absl::Status Interpreter::Orientation(const std::array<double, 3>& angle,
                                      const std::array<bool, 3>& angle_known, Matrix3* R,
                                      std::optional<double>* gamma) const {
  if (abc_ != Abc::kMachine) {
    *R = RotationFromPaperAngles(angle[0], angle[1], angle[2]);
    if (abc_ == Abc::kAngles) {
      *gamma = angle[2];
    } else {
      gamma->reset();
    }
    return absl::OkStatus();
  }
  gamma->reset();
  Matrix3 R_MW = Matrix3::Identity();
  Matrix3 R_MH = Matrix3::Identity();
  bool turned = false;
  for (const RotaryAxis& axis : options_.machine->rotary_axes) {
    const int i = RotaryIndex(axis.letter);
    if (!angle_known[i]) {
      return Error(absl::StrCat("rotary axis ", std::string(1, axis.letter),
                                " has no known position here (never programmed, or sent to a "
                                "machine position by G30/G53); program it before this move"));
    }
    const double theta = angle[i];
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
      angles.push_back(
          absl::StrCat(std::string(1, axis.letter), angle[RotaryIndex(axis.letter)] / kDegToRad));
    }
    return Error(absl::StrCat(
        "the rotary axes are turned (", absl::StrJoin(angles, " "),
        ") but no tool centre point control (G43.4, G234, M429) is active, so X Y Z are "
        "machine positions, not tool tip positions in the workpiece"));
  }
  *R = R_MW.transpose() * R_MH;
  return absl::OkStatus();
}

absl::Status Interpreter::AddWaypoint(const Vector3& p, const Matrix3& R,
                                      const std::optional<double>& gamma, bool rapid,
                                      uint8_t from_start, std::optional<double> feed,
                                      std::optional<double> angular_feed, StopKind stop) {
  if (toolpath_.waypoints.size() >= max_waypoints_) {
    return absl::ResourceExhaustedError(absl::StrCat(
        toolpath_.source, ":", line_, ": more than the limit of ", max_waypoints_, " waypoints"));
  }
  Waypoint& waypoint = toolpath_.waypoints.emplace_back();
  waypoint.p = p;
  for (int i = 0; i < 3; ++i) {
    if (from_start & (1u << i)) waypoint.p[i] = 0;
  }
  waypoint.R = R;
  waypoint.gamma = gamma;
  waypoint.rapid = rapid;
  waypoint.feed = rapid ? options_.rapid_feed : feed;
  waypoint.angular_feed = rapid ? std::nullopt : angular_feed;
  waypoint.axes_from_start = from_start;
  waypoint.stop = exact_stop_mode_ ? std::max(stop, StopKind::kExactStop) : stop;
  waypoint.source_line = line_;
  return absl::OkStatus();
}

absl::Status Interpreter::InverseTimeFeed(const Single& s, double length, double angle,
                                          std::optional<double>* feed,
                                          std::optional<double>* angular) const {
  const Word* f = s('F');
  if (f == nullptr) {
    return Error(
        "a feed move in inverse time mode (G93) needs its own F (1/minutes: the move takes "
        "1/F minutes)");
  }
  const double time = internal::kSecondsPerMinute / f->value;
  feed->reset();
  angular->reset();
  if (length > 0) {
    *feed = length / time;
    if (std::string v = RangeViolation(**feed, kFeedRange, kUnitMPerS); !v.empty()) {
      return Error(absl::StrCat("the feed that G93 ", Quote(f->text), " gives this move (",
                                **feed * 1e3 * internal::kSecondsPerMinute, " mm/min) ", v));
    }
  }
  if (angle > 0) {
    *angular = angle / time;
    if (std::string v = RangeViolation(**angular, kAngularFeedRange, kUnitRadPerS); !v.empty()) {
      return Error(
          absl::StrCat("the angular feed that G93 ", Quote(f->text), " gives this move ", v));
    }
  }
  return absl::OkStatus();
}

absl::Status Interpreter::LinearMove(const Single& s) {
  Vector3 w;
  std::array<bool, 3> known, angle_known;
  std::array<double, 3> angle;
  if (absl::Status st = Target(s, &w, &known, &angle, &angle_known); !st.ok()) return st;
  const bool all_known = known[0] && known[1] && known[2];
  if (!all_known && started_) {
    // A positioning move from a machine position (after G28/G30/G53): no waypoint.
    position_ = w;
    position_known_ = known;
    angle_ = angle;
    angle_known_ = angle_known;
    return absl::OkStatus();
  }
  uint8_t from_start = 0;
  for (int i = 0; i < 3; ++i) {
    if (!known[i]) from_start |= static_cast<uint8_t>(1u << i);
  }
  Matrix3 R;
  std::optional<double> gamma;
  if (absl::Status st = Orientation(angle, angle_known, &R, &gamma); !st.ok()) return st;
  const bool rapid = motion_ == Motion::kRapid;
  std::optional<double> feed = feed_, angular;
  if (!rapid) {
    if (feed_needed_) {
      return Error("a feed move after G94 with no F since G93 (inverse time): program F again");
    }
    if (inverse_time_) {
      double length = 0, turn = 0;
      if (!toolpath_.waypoints.empty()) {
        const Waypoint& last = toolpath_.waypoints.back();
        length = (w - position_).norm();
        if (from_start != 0 || last.axes_from_start != 0) length = 0;
        turn = Eigen::AngleAxisd(last.R.transpose() * R).angle();
      }
      if (absl::Status st = InverseTimeFeed(s, length, turn, &feed, &angular); !st.ok()) return st;
    }
  }
  position_ = w;
  position_known_ = known;
  angle_ = angle;
  angle_known_ = angle_known;
  if (all_known) started_ = true;
  return AddWaypoint(w, R, gamma, rapid, from_start, feed, angular, StopKind::kNone);
}

absl::Status Interpreter::ArcMove(const Single& s, bool has_rotary) {
  if (has_rotary) {
    return Error("rotary or angle words (A B C) in an arc block (G2/G3) are not supported");
  }
  if (!PositionKnown()) {
    return Error("arc (G2/G3) from an unknown position (program X, Y and Z first)");
  }
  if (const Word* p = s('P')) {
    return Error(absl::StrCat("word ", Quote(p->text),
                              " in an arc: arcs of more than one turn are not supported"));
  }
  int a = 0, b = 1, n = 2;
  const char center_letters[3] = {'I', 'J', 'K'};
  if (plane_ == Plane::kZX) {
    a = 2, b = 0, n = 1;
  } else if (plane_ == Plane::kYZ) {
    a = 1, b = 2, n = 0;
  }
  const Word* off_plane = s(center_letters[n]);
  if (off_plane != nullptr) {
    return Error(
        absl::StrCat("word ", Quote(off_plane->text), " is along the normal of the arc's plane"));
  }
  Vector3 end;
  std::array<bool, 3> end_known, angle_known;
  std::array<double, 3> angle;
  if (absl::Status st = Target(s, &end, &end_known, &angle, &angle_known); !st.ok()) return st;
  const Vector3 start = position_;
  Vector3 normal = Vector3::Zero();
  normal[n] = motion_ == Motion::kArcCounterclockwise ? 1.0 : -1.0;
  const double scale = LengthScale();
  const Word* radius_word = s('R');
  const Word* ci = s(center_letters[a]);
  const Word* cj = s(center_letters[b]);
  Vector3 center = start;
  if (radius_word != nullptr) {
    if (ci != nullptr || cj != nullptr) return Error("an arc gives both R and I/J/K; give one");
    const double r = radius_word->value * scale;
    Vector3 chord = end - start;
    chord[n] = 0;
    const double length = chord.norm();
    if (!(std::abs(r) > 0) || length < 1e-12) {
      return Error(
          absl::StrCat("an arc by radius needs R != 0 and an end point apart from the start: ",
                       Quote(radius_word->text)));
    }
    if (length > 2 * std::abs(r) * (1 + 1e-6) + 1e-8) {
      return Error(absl::StrCat("arc radius ", Quote(radius_word->text),
                                " is smaller than half the distance to the end point"));
    }
    const double half = std::min(length / 2, std::abs(r));
    const double height = std::sqrt(std::max(0.0, r * r - half * half));
    const Vector3 midpoint = start + chord / 2;
    const Vector3 left = normal.cross(chord / length);
    center = midpoint + left * (r > 0 ? height : -height);
    center[n] = start[n];
  } else {
    if (ci == nullptr && cj == nullptr) {
      return Error("an arc (G2/G3) needs its centre (I J K) or its radius (R)");
    }
    if (arc_center_absolute_) {
      const std::optional<double> da = Offset(system_, a), db = Offset(system_, b);
      center[a] = ci ? ci->value * scale + da.value_or(0) + g92_[a] : start[a];
      center[b] = cj ? cj->value * scale + db.value_or(0) + g92_[b] : start[b];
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
    return Error(absl::StrCat("arc start and end are not on one circle: radius ", r0 / scale,
                              " at the start, ", r1 / scale, " at the end [", LengthUnitName(),
                              "]"));
  }
  Vector3 u0 = start - center, u1 = end - center;
  u0[n] = 0;
  u1[n] = 0;
  arc.sweep = internal::ArcSweep(u0, u1, normal);
  std::vector<internal::ArcPoint> points;
  const std::size_t room = max_waypoints_ - toolpath_.waypoints.size();
  if (!internal::InterpolateArc(arc, options_.arc_tolerance, room, &points)) {
    return absl::ResourceExhaustedError(
        absl::StrCat(toolpath_.source, ":", line_, ": the arc needs more than the limit of ",
                     max_waypoints_, " waypoints at arc_tolerance ", options_.arc_tolerance, " m"));
  }
  Matrix3 R;
  std::optional<double> gamma;
  if (absl::Status st = Orientation(angle_, angle_known_, &R, &gamma); !st.ok()) return st;
  std::optional<double> feed = feed_, angular;
  if (feed_needed_) {
    return Error("a feed move after G94 with no F since G93 (inverse time): program F again");
  }
  if (inverse_time_) {
    double length = 0;
    Vector3 previous = start;
    for (const internal::ArcPoint& point : points) {
      length += (point.p - previous).norm();
      previous = point.p;
    }
    length += (end - previous).norm();
    if (absl::Status st = InverseTimeFeed(s, length, 0, &feed, &angular); !st.ok()) return st;
  }
  position_ = end;
  for (const internal::ArcPoint& point : points) {
    if (absl::Status st = AddWaypoint(point.p, R, gamma, false, 0, feed, angular, StopKind::kNone);
        !st.ok()) {
      return st;
    }
    if (exact_stop_mode_) toolpath_.waypoints.back().stop = StopKind::kNone;  // not programmed
  }
  return AddWaypoint(end, R, gamma, false, 0, feed, angular, StopKind::kNone);
}

absl::Status Interpreter::CycleMove(const Vector3& w, bool rapid, StopKind stop, double dwell) {
  Matrix3 R;
  std::optional<double> gamma;
  if (absl::Status st = Orientation(angle_, angle_known_, &R, &gamma); !st.ok()) return st;
  position_ = w;
  if (absl::Status st = AddWaypoint(w, R, gamma, rapid, 0, feed_, std::nullopt,
                                    std::max(stop, StopKind::kExactStop));
      !st.ok()) {
    return st;
  }
  toolpath_.waypoints.back().dwell = dwell;
  return absl::OkStatus();
}

// G73 G81 G82 G83 G85 G86 G89 in the XY plane (LinuxCNC's "G80-G89 Canned Cycles").
absl::Status Interpreter::Cycle(const Single& s, bool has_rotary) {
  const std::string name = absl::StrCat("G", cycle_);
  if (has_rotary) return Error(absl::StrCat("rotary axis words in a canned cycle (", name, ")"));
  if (plane_ != Plane::kXY) {
    return Error(absl::StrCat("canned cycle ", name, " outside the XY plane (G17)"));
  }
  if (inverse_time_) return Error(absl::StrCat("canned cycle ", name, " in inverse time (G93)"));
  if (feed_needed_ || !feed_) {
    return Error(absl::StrCat("canned cycle ", name, " with no feed F programmed"));
  }
  FixReference();
  if (!PositionKnown()) {
    return Error(absl::StrCat("canned cycle ", name,
                              " from an unknown position (program X, Y and Z first)"));
  }
  for (char letter : {'I', 'J', 'K'}) {
    if (const Word* w = s(letter)) {
      return Error(absl::StrCat("word ", Quote(w->text), " in a canned cycle (", name, ")"));
    }
  }
  const double scale = LengthScale();
  if (const Word* r = s('R')) cycle_r_ = r->value;
  if (const Word* z = s('Z')) cycle_z_ = z->value;
  if (!cycle_r_) return Error(absl::StrCat("canned cycle ", name, " needs R (the retract plane)"));
  if (!cycle_z_) return Error(absl::StrCat("canned cycle ", name, " needs Z (the hole bottom)"));
  const bool peck = cycle_ == 73 || cycle_ == 83;
  if (const Word* q = s('Q')) {
    if (!(q->value > 0)) return Error(absl::StrCat("peck depth Q must be > 0: ", Quote(q->text)));
    cycle_q_ = q->value;
  }
  if (peck && !cycle_q_) {
    return Error(absl::StrCat(name, " needs Q, the peck depth"));
  }
  if (const Word* p = s('P')) {
    if (peck) {
      return Error(absl::StrCat("word ", Quote(p->text), " in ", name,
                                ": LinuxCNC reads it as the peck clearance and Fanuc as a "
                                "dwell, so it is not read"));
    }
    if (cycle_ == 81 || cycle_ == 85) {
      return Error(absl::StrCat("word ", Quote(p->text), " in ", name, ", which has no dwell"));
    }
    if (p->value < 0 || p->value > kMaxDwell) {
      return Error(
          absl::StrCat("dwell time P must be within [0, ", kMaxDwell, "] s: ", Quote(p->text)));
    }
    cycle_p_ = p->value;
  }
  int repeats = 1;
  if (const Word* l = s('L')) {
    if (l->value != std::floor(l->value) || l->value < 1 || l->value > 1e5) {
      return Error(
          absl::StrCat("canned cycle repeats L must be a whole number >= 1: ", Quote(l->text)));
    }
    repeats = static_cast<int>(l->value);
  }
  const std::optional<double> dz = Offset(system_, 2);
  if (!dz) return SetCoordinateSystem(system_);
  const double old_z = position_[2];
  double r_plane, bottom;
  if (absolute_) {
    r_plane = *cycle_r_ * scale + *dz + g92_[2];
    bottom = *cycle_z_ * scale + *dz + g92_[2];
  } else {
    r_plane = old_z + *cycle_r_ * scale;
    bottom = r_plane + *cycle_z_ * scale;
  }
  if (bottom > r_plane + 1e-12) {
    return Error(absl::StrCat("canned cycle ", name,
                              ": the hole bottom Z is above the retract "
                              "plane R"));
  }
  const InputUnit length{scale, LengthUnitName()};
  for (double z : {r_plane, bottom}) {
    if (std::string v = RangeViolation(z / scale, kCoordinateRange, length); !v.empty()) {
      return Error(absl::StrCat("the canned cycle's Z ", v));
    }
  }
  const double clear = retract_old_z_ ? std::max(old_z, r_plane) : r_plane;
  const double period_dwell = cycle_p_.value_or(0);
  // Preliminary motion: up to R once, when below it.
  if (position_[2] < r_plane) {
    Vector3 up = position_;
    up[2] = r_plane;
    if (absl::Status st = CycleMove(up, true, StopKind::kExactStop, 0); !st.ok()) return st;
  }
  Vector3 xy = position_;
  for (int repeat = 0; repeat < repeats; ++repeat) {
    for (char letter : {'X', 'Y'}) {
      const Word* w = s(letter);
      if (w == nullptr) continue;
      const int i = LinearIndex(letter);
      if (absolute_) {
        const std::optional<double> d = Offset(system_, i);
        if (!d) return SetCoordinateSystem(system_);
        xy[i] = w->value * scale + *d + g92_[i];
      } else {
        xy[i] += w->value * scale;
      }
      if (std::string v = RangeViolation(xy[i] / scale, kCoordinateRange, length); !v.empty()) {
        return Error(absl::StrCat("the position's ", std::string(1, letter), " ", v));
      }
    }
    Vector3 at = xy;
    at[2] = position_[2];
    if ((at - position_).norm() > 0) {
      if (absl::Status st = CycleMove(at, true, StopKind::kExactStop, 0); !st.ok()) return st;
    }
    const auto z_at = [&](double z) {
      Vector3 p = xy;
      p[2] = z;
      return p;
    };
    if (position_[2] != r_plane) {
      if (absl::Status st = CycleMove(z_at(r_plane), true, StopKind::kExactStop, 0); !st.ok()) {
        return st;
      }
    }
    absl::Status st;
    switch (cycle_) {
      case 81:
      case 82:
      case 86: {
        const bool dwell = cycle_ != 81 && period_dwell > 0;
        st = CycleMove(z_at(bottom), false, dwell ? StopKind::kDwell : StopKind::kExactStop,
                       cycle_ == 81 ? 0 : period_dwell);
        if (st.ok()) st = CycleMove(z_at(clear), true, StopKind::kExactStop, 0);
        break;
      }
      case 85:
      case 89: {
        const bool dwell = cycle_ == 89 && period_dwell > 0;
        st = CycleMove(z_at(bottom), false, dwell ? StopKind::kDwell : StopKind::kExactStop,
                       cycle_ == 89 ? period_dwell : 0);
        if (cycle_ == 85) {
          if (st.ok()) st = CycleMove(z_at(r_plane), false, StopKind::kExactStop, 0);
          if (st.ok() && clear != r_plane) {
            st = CycleMove(z_at(clear), true, StopKind::kExactStop, 0);
          }
        } else if (st.ok()) {
          st = CycleMove(z_at(clear), false, StopKind::kExactStop, 0);
        }
        break;
      }
      default: {  // 73, 83: pecks of Q
        const double q = *cycle_q_ * scale;
        double depth = r_plane;
        const int max_pecks =
            static_cast<int>(std::min(1e6, std::ceil((r_plane - bottom) / q) + 1));
        for (int k = 0; k < max_pecks && st.ok(); ++k) {
          const double next = std::max(depth - q, bottom);
          if (k > 0 && cycle_ == 83) {
            const double down = depth + kPeckClearance;
            if (down < r_plane) st = CycleMove(z_at(down), true, StopKind::kExactStop, 0);
          }
          if (st.ok()) st = CycleMove(z_at(next), false, StopKind::kExactStop, 0);
          depth = next;
          if (depth <= bottom) break;
          if (st.ok()) {
            st = CycleMove(z_at(cycle_ == 83 ? r_plane : std::min(depth + kPeckClearance, r_plane)),
                           true, StopKind::kExactStop, 0);
          }
        }
        if (st.ok()) st = CycleMove(z_at(clear), true, StopKind::kExactStop, 0);
        break;
      }
    }
    if (!st.ok()) return st;
  }
  started_ = true;
  return absl::OkStatus();
}

absl::StatusOr<Toolpath> Interpreter::Finish() {
  if (toolpath_.waypoints.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(toolpath_.source,
                     ": has no moves (a move makes a waypoint: G0/G1/G2/G3 or a canned "
                     "cycle with axis words)"));
  }
  const int last = static_cast<int>(toolpath_.waypoints.size()) - 1;
  for (ToolpathNote& note : toolpath_.notes) note.waypoint = std::min(note.waypoint, last);
  const auto add = [&](int waypoint, int line, bool warning, std::string message) {
    ToolpathNote note;
    note.waypoint = std::min(waypoint, last);
    note.source_line = line;
    note.warning = warning;
    note.message = std::move(message);
    toolpath_.notes.push_back(std::move(note));
  };
  for (const auto& [code, count] : m_codes_) {
    add(count.waypoint, count.first_line, count.warning,
        absl::StrCat("M", code, " (", count.what, ") ", count.count == 1 ? "once" : "",
                     count.count == 1 ? "" : absl::StrCat(count.count, " times"),
                     ", first at line ", count.first_line));
  }
  if (!g64_tolerances_.empty()) {
    double smallest = g64_tolerances_[0].first;
    int smallest_line = g64_tolerances_[0].second;
    bool changes = false;
    for (const auto& [p, line] : g64_tolerances_) {
      if (p != g64_tolerances_[0].first) changes = true;
      if (p < smallest) {
        smallest = p;
        smallest_line = line;
      }
    }
    toolpath_.tolerance = smallest;
    if (changes) {
      add(0, smallest_line, true,
          absl::StrCat("G64 P changes along the program (", g64_tolerances_.size(),
                       " G64 P blocks, first at line ", g64_tolerances_[0].second,
                       "): the smallest, ", smallest * 1e3, " mm at line ", smallest_line,
                       ", is the program's cornering tolerance everywhere (a request's "
                       "tolerance overrides it)"));
    } else {
      add(0, g64_tolerances_[0].second, false,
          absl::StrCat("G64 P at line ", g64_tolerances_[0].second, ": ", smallest * 1e3,
                       " mm is the program's cornering tolerance (a request's tolerance "
                       "overrides it)"));
    }
  }
  if (g64_q_line_ != 0) {
    add(0, g64_q_line_, false,
        absl::StrCat("G64 Q (LinuxCNC's naive CAM detector) at line ", g64_q_line_,
                     " is not read: the planner joins dense stretches within the cornering "
                     "tolerance itself"));
  }
  if (fanuc_dwell_line_ != 0) {
    add(0, fanuc_dwell_line_, true,
        absl::StrCat("G4 P", fanuc_dwell_p_, " at line ", fanuc_dwell_line_, " is read as ",
                     fanuc_dwell_p_,
                     " s (RS274NGC: P in seconds); a Fanuc control reads a P without a decimal "
                     "point in milliseconds: if the program is for one, write the dwell as X "
                     "or P with a decimal point, in seconds"));
  }
  if (abc_ == Abc::kMachine) {
    toolpath_.machine_axes = true;
    int into_part = 0;
    for (const Waypoint& w : toolpath_.waypoints) {
      if (w.R(2, 2) < -1e-9) ++into_part;
    }
    if (2 * into_part > static_cast<int>(toolpath_.waypoints.size())) {
      add(0, 0, true,
          absl::StrCat(into_part, " of ", toolpath_.waypoints.size(),
                       " waypoints have the tool axis pointing into the part (the spindle "
                       "below the tip in the workpiece frame) with the declared rotary axes "
                       "(--rotary-axes, PlanOptions.machine): check the axes' directions and "
                       "carriers"));
    }
  }
  std::stable_sort(
      toolpath_.notes.begin(), toolpath_.notes.end(),
      [](const ToolpathNote& a, const ToolpathNote& b) { return a.waypoint < b.waypoint; });
  return std::move(toolpath_);
}

}  // namespace cellpath::core::gcode
