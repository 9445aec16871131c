#include "core/toolpath/gcode_expression.h"

#include <charconv>
#include <cmath>
#include <numbers>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace cellpath::core::gcode {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// LinuxCNC's TOLERANCE_EQUAL: EQ/NE and whole-number checks.
constexpr double kEqualTolerance = 1e-4;
// Nesting of brackets and parameter references: deeper is refused (bounded recursion).
constexpr int kMaxNesting = 64;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

class Evaluator {
 public:
  Evaluator(absl::string_view text, std::size_t pos, const Parameters& parameters,
            std::string* error)
      : text_(text), pos_(pos), parameters_(parameters), error_(error) {}

  std::size_t pos() const { return pos_; }

  bool Binary(int level, double* value) {
    if (!Enter()) return false;
    bool ok = BinaryLevel(level, value);
    --nesting_;
    return ok;
  }

  bool Atom(double* value) {
    if (!Enter()) return false;
    bool ok = AtomInner(value);
    --nesting_;
    return ok;
  }

  // After '#': the parameter's number or name.
  bool Target(int* number, std::string* name) {
    SkipBlanks();
    if (pos_ < text_.size() && text_[pos_] == '<') {
      const std::size_t close = text_.find('>', pos_);
      if (close == absl::string_view::npos)
        return Fail("a parameter name '#<' is not closed by '>'");
      name->clear();
      for (std::size_t i = pos_ + 1; i < close; ++i) {
        const char c = text_[i];
        if (IsBlank(c)) continue;
        if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e) {
          return Fail("a parameter name has a character that is not printable");
        }
        name->push_back(absl::ascii_tolower(static_cast<unsigned char>(c)));
      }
      if (name->empty()) return Fail("a parameter name '#<>' is empty");
      pos_ = close + 1;
      *number = 0;
      return true;
    }
    double index = 0;
    if (pos_ < text_.size() && text_[pos_] == '#') {
      ++pos_;
      if (!Parameter(&index)) return false;
    } else if (pos_ < text_.size() && text_[pos_] == '[') {
      if (!Atom(&index)) return false;
    } else if (!Number(&index)) {
      return false;
    }
    const double rounded = std::round(index);
    if (std::abs(index - rounded) > kEqualTolerance || rounded < 1 || rounded > kMaxParameter) {
      return Fail(absl::StrCat("parameter number ", index, " is not a whole number from 1 to ",
                               kMaxParameter));
    }
    *number = static_cast<int>(rounded);
    name->clear();
    return true;
  }

 private:
  bool Enter() {
    if (++nesting_ > kMaxNesting) return Fail("the expression is nested too deeply");
    return true;
  }

  bool Fail(std::string message) {
    if (error_->empty()) *error_ = std::move(message);
    return false;
  }

  void SkipBlanks() {
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
  }

  bool Keyword(absl::string_view word) {
    if (pos_ + word.size() > text_.size()) return false;
    for (std::size_t i = 0; i < word.size(); ++i) {
      if (absl::ascii_toupper(static_cast<unsigned char>(text_[pos_ + i])) != word[i]) return false;
    }
    return true;
  }

  // Operators of one precedence level (0 lowest): returns the operator's code, or 0.
  int Operator(int level) {
    SkipBlanks();
    if (pos_ >= text_.size()) return 0;
    static constexpr absl::string_view kLevels[5][6] = {{"AND", "OR", "XOR"},
                                                        {"EQ", "NE", "GT", "GE", "LT", "LE"},
                                                        {"+", "-"},
                                                        {"*", "/", "MOD"},
                                                        {"**"}};
    for (int i = 0; i < 6; ++i) {
      const absl::string_view op = kLevels[level][i];
      if (op.empty()) break;
      if (!Keyword(op)) continue;
      if (op == "*" && Keyword("**")) continue;  // power, one level up
      pos_ += op.size();
      return i + 1;
    }
    return 0;
  }

  bool BinaryLevel(int level, double* value) {
    if (level == 5) return Atom(value);
    if (!Binary(level + 1, value)) return false;
    while (true) {
      const std::size_t before = pos_;
      const int op = Operator(level);
      if (op == 0) {
        pos_ = before;
        return true;
      }
      double right = 0;
      if (!Binary(level + 1, &right)) return false;
      if (!Apply(level, op, value, right)) return false;
    }
  }

  bool Apply(int level, int op, double* left, double right) {
    const double a = *left;
    switch (level) {
      case 0:
        *left = op == 1   ? ((a != 0) && (right != 0))
                : op == 2 ? ((a != 0) || (right != 0))
                          : ((a != 0) != (right != 0));
        return true;
      case 1: {
        const bool equal = std::abs(a - right) < kEqualTolerance;
        const bool results[6] = {equal, !equal, a > right, a >= right, a < right, a <= right};
        *left = results[op - 1] ? 1.0 : 0.0;
        return true;
      }
      case 2:
        *left = op == 1 ? a + right : a - right;
        break;
      case 3:
        if (op == 1) {
          *left = a * right;
        } else {
          if (right == 0) return Fail(op == 2 ? "division by zero" : "MOD by zero");
          if (op == 2) {
            *left = a / right;
          } else {
            *left = std::fmod(a, right);  // LinuxCNC: the result has the sign of nothing
            if (*left < 0) *left += std::abs(right);
          }
        }
        break;
      default:
        if (a < 0 && std::round(right) != right) {
          return Fail(
              absl::StrCat("a negative number (", a, ") to a fractional power (", right, ")"));
        }
        *left = std::pow(a, right);
        break;
    }
    if (!std::isfinite(*left)) return Fail("the expression's value is not a finite number");
    return true;
  }

  bool Number(double* value) {
    SkipBlanks();
    const std::size_t begin = pos_;
    std::size_t digits = 0;
    while (pos_ < text_.size() && absl::ascii_isdigit(static_cast<unsigned char>(text_[pos_]))) {
      ++pos_;
      ++digits;
    }
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      while (pos_ < text_.size() && absl::ascii_isdigit(static_cast<unsigned char>(text_[pos_]))) {
        ++pos_;
        ++digits;
      }
    }
    if (digits == 0) {
      pos_ = begin;
      return Fail("a value is missing");
    }
    const auto [end, ec] = std::from_chars(text_.data() + begin, text_.data() + pos_, *value,
                                           std::chars_format::fixed);
    if (ec != std::errc() || end != text_.data() + pos_ || !std::isfinite(*value)) {
      return Fail("a number is out of range");
    }
    return true;
  }

  bool Parameter(double* value) {
    int number = 0;
    std::string name;
    if (!Target(&number, &name)) return false;
    if (number == 0) return parameters_.GetNamed(name, value, error_);
    return parameters_.Get(number, value, error_);
  }

  bool Bracketed(double* value) {
    SkipBlanks();
    if (pos_ >= text_.size() || text_[pos_] != '[') return Fail("'[' expected");
    ++pos_;
    if (!Binary(0, value)) return false;
    SkipBlanks();
    if (pos_ >= text_.size() || text_[pos_] != ']') return Fail("']' expected");
    ++pos_;
    return true;
  }

  bool Function(double* value) {
    std::size_t end = pos_;
    while (end < text_.size() && absl::ascii_isalpha(static_cast<unsigned char>(text_[end]))) ++end;
    std::string name(text_.substr(pos_, end - pos_));
    for (char& c : name) c = absl::ascii_toupper(static_cast<unsigned char>(c));
    pos_ = end;
    if (name == "EXISTS") {
      SkipBlanks();
      if (!Keyword("[")) return Fail("EXISTS needs '[#<name>]'");
      ++pos_;
      SkipBlanks();
      if (!Keyword("#")) return Fail("EXISTS needs a named parameter '[#<name>]'");
      ++pos_;
      int number = 0;
      std::string parameter;
      if (!Target(&number, &parameter)) return false;
      if (number != 0) return Fail("EXISTS needs a named parameter '[#<name>]'");
      SkipBlanks();
      if (!Keyword("]")) return Fail("']' expected after EXISTS[#<name>");
      ++pos_;
      *value = parameters_.Exists(parameter) ? 1 : 0;
      return true;
    }
    static constexpr absl::string_view kNames[] = {"ABS", "ACOS", "ASIN", "ATAN", "COS",
                                                   "EXP", "FIX",  "FUP",  "LN",   "ROUND",
                                                   "SIN", "SQRT", "TAN"};
    bool known = false;
    for (absl::string_view n : kNames) known = known || n == name;
    if (!known) return Fail(absl::StrCat("unknown function or operator '", name, "'"));
    double x = 0;
    if (!Bracketed(&x)) return false;
    if (name == "ATAN") {
      SkipBlanks();
      if (!Keyword("/")) return Fail("ATAN needs two arguments: ATAN[y]/[x]");
      ++pos_;
      double x2 = 0;
      if (!Bracketed(&x2)) return false;
      *value = std::atan2(x, x2) / kRadPerDeg;
      return true;
    }
    if (name == "ABS") {
      *value = std::abs(x);
    } else if (name == "ACOS" || name == "ASIN") {
      if (x < -1 || x > 1) return Fail(absl::StrCat(name, " of ", x, ", outside [-1, 1]"));
      *value = (name == "ACOS" ? std::acos(x) : std::asin(x)) / kRadPerDeg;
    } else if (name == "COS") {
      *value = std::cos(x * kRadPerDeg);
    } else if (name == "SIN") {
      *value = std::sin(x * kRadPerDeg);
    } else if (name == "TAN") {
      *value = std::tan(x * kRadPerDeg);
    } else if (name == "EXP") {
      *value = std::exp(x);
    } else if (name == "LN") {
      if (!(x > 0)) return Fail(absl::StrCat("LN of ", x, ", not > 0"));
      *value = std::log(x);
    } else if (name == "SQRT") {
      if (x < 0) return Fail(absl::StrCat("SQRT of ", x, ", < 0"));
      *value = std::sqrt(x);
    } else if (name == "ROUND") {
      *value = std::round(x);
    } else if (name == "FIX") {
      *value = std::floor(x);
    } else {
      *value = std::ceil(x);
    }
    if (!std::isfinite(*value)) return Fail(absl::StrCat(name, " is not a finite number"));
    return true;
  }

  bool AtomInner(double* value) {
    SkipBlanks();
    if (pos_ >= text_.size()) return Fail("a value is missing");
    const char c = text_[pos_];
    if (c == '-' || c == '+') {
      ++pos_;
      if (!Atom(value)) return false;
      if (c == '-') *value = -*value;
      return true;
    }
    if (c == '[') return Bracketed(value);
    if (c == '#') {
      ++pos_;
      return Parameter(value);
    }
    if (absl::ascii_isdigit(static_cast<unsigned char>(c)) || c == '.') return Number(value);
    if (absl::ascii_isalpha(static_cast<unsigned char>(c))) return Function(value);
    return Fail("a value is missing");
  }

  absl::string_view text_;
  std::size_t pos_;
  const Parameters& parameters_;
  std::string* error_;
  int nesting_ = 0;
};

}  // namespace

Parameters::Parameters()
    : numbered_(kMaxUserParameter + 1, 0.0), numbered_set_(kMaxUserParameter + 1, 0) {
  frames_.emplace_back();
}

void Parameters::PushFrame(const std::vector<double>& arguments) {
  Frame frame;
  for (std::size_t i = 0; i < arguments.size() && i < 30; ++i) {
    frame.local[i + 1] = arguments[i];
    frame.set[i + 1] = true;
  }
  frames_.push_back(std::move(frame));
}

void Parameters::PopFrame() {
  if (frames_.size() > 1) frames_.pop_back();
}

bool Parameters::Get(int number, double* value, std::string* error) const {
  if (number <= 30 && number >= 1) {
    const Frame& frame = frames_.back();
    if (frames_.size() > 1 || frame.set[number]) {
      *value = frame.local[number];  // unset call arguments read 0
      return true;
    }
  } else if (number <= kMaxUserParameter && number >= 1) {
    if (numbered_set_[number]) {
      *value = numbered_[number];
      return true;
    }
  } else if (number > kMaxUserParameter && number <= kMaxParameter) {
    MachineParameter p = machine ? machine(number) : MachineParameter{};
    if (p.known) {
      *value = p.value;
      return true;
    }
    if (error->empty()) {
      *error = absl::StrCat("parameter #", number, " is the machine's state",
                            p.why.empty() ? "" : absl::StrCat(" (", p.why, ")"),
                            ", which the program does not know");
    }
    return false;
  }
  if (error->empty()) {
    *error = absl::StrCat("parameter #", number,
                          " is read before the program sets it (its value would be the "
                          "machine's, which is not known here)");
  }
  return false;
}

bool Parameters::Set(int number, double value, std::string* error) {
  if (number >= 1 && number <= 30) {
    frames_.back().local[number] = value;
    frames_.back().set[number] = true;
    return true;
  }
  if (number >= 1 && number <= kMaxUserParameter) {
    numbered_[number] = value;
    numbered_set_[number] = 1;
    return true;
  }
  *error = absl::StrCat("parameter #", number,
                        " is the machine's state (offsets, tool data, positions): the program "
                        "may not set it (use G10 L2 / L20 for work offsets)");
  return false;
}

bool Parameters::GetNamed(const std::string& name, double* value, std::string* error) const {
  const std::map<std::string, double>& map = name[0] == '_' ? globals_ : frames_.back().named;
  auto it = map.find(name);
  if (it != map.end()) {
    *value = it->second;
    return true;
  }
  if (error->empty()) {
    *error = absl::StrCat(
        "parameter #<", name, "> is read before the program sets it",
        name[0] == '_' ? " (LinuxCNC's predefined named parameters are not known here)" : "");
  }
  return false;
}

bool Parameters::Exists(const std::string& name) const {
  const std::map<std::string, double>& map = name[0] == '_' ? globals_ : frames_.back().named;
  return map.count(name) > 0;
}

void Parameters::SetNamed(const std::string& name, double value) {
  std::map<std::string, double>& map = name[0] == '_' ? globals_ : frames_.back().named;
  map[name] = value;
}

bool EvaluateValue(absl::string_view text, std::size_t* pos, const Parameters& parameters,
                   bool binary, double* value, std::string* error) {
  Evaluator evaluator(text, *pos, parameters, error);
  const bool ok = binary ? evaluator.Binary(0, value) : evaluator.Atom(value);
  if (ok) *pos = evaluator.pos();
  return ok;
}

bool ParseParameterTarget(absl::string_view text, std::size_t* pos, const Parameters& parameters,
                          int* number, std::string* name, std::string* error) {
  Evaluator evaluator(text, *pos, parameters, error);
  if (!evaluator.Target(number, name)) return false;
  *pos = evaluator.pos();
  return true;
}

}  // namespace cellpath::core::gcode
