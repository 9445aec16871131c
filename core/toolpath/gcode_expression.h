#pragma once
// G-code parameters and expressions (RS274NGC / LinuxCNC, Fanuc macro B where the syntax is
// the same); a step of the G-code reader (gcode.h documents the language). Not public API.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>
#include "absl/strings/string_view.h"

namespace cellpath::core::gcode {

/// Highest numbered parameter a program may set (#1–#4999 are the program's; #5000 and up
/// are the machine's state, read through the machine callback or refused).
inline constexpr int kMaxUserParameter = 4999;
/// Highest parameter number there is (LinuxCNC: #5602); above it: an error.
inline constexpr int kMaxParameter = 5602;

/// What a read of a machine parameter (#5000 and up) gives: a value, or a refusal.
struct MachineParameter {
  bool known = false;
  double value = 0;
  std::string why;  ///< when !known: why it cannot be read (one clause, e.g. "the G55 offset")
};

/// The parameters of a running program: numbered #1–#4999, named globals #<_name>, and per
/// call frame #1–#30 and named locals #<name>.
class Parameters {
 public:
  Parameters();

  /// Enters a call: a new frame whose #1–#30 are `arguments` (the rest 0).
  void PushFrame(const std::vector<double>& arguments);
  void PopFrame();
  int depth() const { return static_cast<int>(frames_.size()) - 1; }

  /// Reads #number. Unset #31–#4999: error (the machine may hold values we do not know:
  /// Fanuc's #500–#999 keep theirs across power-off). Unset #1–#30 read 0 inside a call
  /// (arguments not passed, as LinuxCNC and Fanuc read them), an error at the top level.
  bool Get(int number, double* value, std::string* error) const;
  bool Set(int number, double value, std::string* error);
  /// Named: `name` lower case without blanks; a leading '_' is global.
  bool GetNamed(const std::string& name, double* value, std::string* error) const;
  bool Exists(const std::string& name) const;
  void SetNamed(const std::string& name, double value);

  /// Reads #5000 and up (may be unset: every such read is refused).
  std::function<MachineParameter(int)> machine;

 private:
  struct Frame {
    std::array<double, 31> local{};
    std::array<bool, 31> set{};
    std::map<std::string, double> named;
  };
  std::vector<double> numbered_;
  std::vector<uint8_t> numbered_set_;
  std::map<std::string, double> globals_;
  std::vector<Frame> frames_;
};

/// Parses and evaluates a real value at text[*pos]: a number, `[expression]`, a parameter
/// (`#12`, `##1`, `#<name>`, `#[expr]`), a function (`SIN[30]`, `ATAN[1]/[2]`, `EXISTS[#<x>]`),
/// each optionally preceded by `-` or `+`. With `binary`, operators may join such values
/// without brackets (`#1+2*#3`, Fanuc macro B assignments). Angles are in degrees. On success
/// *pos is past the value. Errors: one clause naming what is wrong.
bool EvaluateValue(absl::string_view text, std::size_t* pos, const Parameters& parameters,
                   bool binary, double* value, std::string* error);

/// The target of an assignment at text[*pos] (just after '#'): a parameter number (> 0) or a
/// name (`<name>`, lower-cased, blanks removed). Reads for `#[expr]` / `##n` use parameters.
bool ParseParameterTarget(absl::string_view text, std::size_t* pos, const Parameters& parameters,
                          int* number, std::string* name, std::string* error);

}  // namespace cellpath::core::gcode
