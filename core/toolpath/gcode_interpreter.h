#pragma once
// The G-code machine: modal state → waypoints; a step of the G-code reader (gcode.h documents
// what is read and refused). Not public API.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/toolpath/gcode_expression.h"
#include "core/toolpath/gcode_lexer.h"
#include "core/toolpath/toolpath.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core::gcode {

/// What a block asks of the program's flow.
struct BlockResult {
  bool end = false;   ///< M2 / M30
  bool call = false;  ///< M98 P… L…
  int program = 0;    ///< M98's P
  int repeats = 1;    ///< M98's L
  bool ret = false;   ///< M99
};

class Interpreter {
 public:
  Interpreter(const std::string& source, const ToolpathReadOptions& options);

  /// Validates the options.
  absl::Status Begin();
  /// The line of the block about to run, and what to add to its messages (the call it is in).
  void SetLine(int line, const std::string& context) {
    line_ = line;
    context_ = &context;
  }
  /// Runs one block (its assignments already applied).
  absl::Status Execute(const Block& block, BlockResult* result);
  /// The toolpath, with its notes; InvalidArgumentError when it has no waypoint.
  absl::StatusOr<Toolpath> Finish();
  /// Reads the machine's parameters (#5000 and up) that the program's state defines.
  MachineParameter Machine(int number) const;
  /// An error at the current line, with the call context.
  absl::Status Error(absl::string_view message) const;

 private:
  enum class Motion { kNone, kRapid, kLinear, kArcClockwise, kArcCounterclockwise, kCycle };
  enum class Plane { kXY, kZX, kYZ };
  enum class Abc { kUndeclared, kAngles, kMachine };
  struct Single;  // the block's words by letter

  absl::Status Directive(absl::string_view comment);
  absl::Status CheckAxisWords(const Single& s) const;
  absl::Status Dwell(const Single& s, int g4_tenths);
  absl::Status SetCoordinateSystem(int system);
  absl::Status G10(const Single& s);
  absl::Status G92(int tenths, const Single& s);
  absl::Status MachinePositionMove(int code, const Single& s, bool has_rotary);
  absl::Status Target(const Single& s, Vector3* w, std::array<bool, 3>* known,
                      std::array<double, 3>* angle, std::array<bool, 3>* angle_known);
  absl::Status Orientation(const std::array<double, 3>& angle,
                           const std::array<bool, 3>& angle_known, Matrix3* R,
                           std::optional<double>* gamma) const;
  absl::Status AddWaypoint(const Vector3& p, const Matrix3& R, const std::optional<double>& gamma,
                           bool rapid, uint8_t from_start, std::optional<double> feed,
                           std::optional<double> angular_feed, StopKind stop);
  absl::Status LinearMove(const Single& s);
  absl::Status ArcMove(const Single& s, bool has_rotary);
  absl::Status Cycle(const Single& s, bool has_rotary);
  absl::Status CycleMove(const Vector3& w, bool rapid, StopKind stop, double dwell);
  absl::Status InverseTimeFeed(const Single& s, double length, double angle,
                               std::optional<double>* feed, std::optional<double>* angular) const;
  std::optional<double> Offset(int system, int axis) const;
  void FixReference();
  void Stop(StopKind kind, double dwell);
  void Note(bool warning, std::string message);
  void CountCode(int m, const char* what, bool warning);
  double LengthScale() const;
  const char* LengthUnitName() const;
  bool PositionKnown() const {
    return position_known_[0] && position_known_[1] && position_known_[2];
  }

  const ToolpathReadOptions& options_;
  const std::size_t max_waypoints_;  // options_.max_waypoints, at most kMaxGcodeWaypoints
  Toolpath toolpath_;
  int line_ = 0;
  const std::string* context_ = nullptr;
  Abc abc_ = Abc::kUndeclared;
  int abc_directive_line_ = 0;

  // Modal state.
  Motion motion_ = Motion::kNone;
  int cycle_ = 0;  // 73, 81, 82, 83, 85, 86, 89 while motion_ is kCycle
  std::optional<double> cycle_r_, cycle_z_, cycle_q_, cycle_p_;  // sticky [program units] / [s]
  bool retract_old_z_ = true;                                    // G98 (default) / G99
  Plane plane_ = Plane::kXY;
  std::optional<LengthUnit> units_;
  bool absolute_ = true;
  bool arc_center_absolute_ = false;
  bool tcpc_ = false;
  bool inverse_time_ = false;
  bool feed_needed_ = false;    // G94 after G93: F must be given again
  std::optional<double> feed_;  // [m/s]
  bool exact_stop_mode_ = false;

  // Coordinate systems 1..9 (G54..G59.3): machine origin (G10 L2) and offset from the
  // reference system (the one active at the first waypoint), per axis [m].
  int system_ = 1;
  int reference_ = 0;  // 0 until the first waypoint fixes it
  std::array<std::array<std::optional<double>, 3>, 10> machine_origin_{};
  std::array<std::array<std::optional<double>, 3>, 10> offset_{};
  Vector3 g92_ = Vector3::Zero();
  Vector3 g92_saved_ = Vector3::Zero();

  // Position in the reference frame [m] and angles [rad].
  Vector3 position_ = Vector3::Zero();
  std::array<bool, 3> position_known_ = {false, false, false};
  bool started_ = false;  // X Y Z have all been known once, or a machine move was made
  std::array<double, 3> angle_ = {0, 0, 0};
  std::array<bool, 3> angle_known_ = {true, true, true};
  std::array<bool, 3> declared_ = {false, false, false};
  bool block_exact_stop_ = false;  // G9 in this block
  int block_first_waypoint_ = 0;

  // Tools and notes.
  std::optional<double> tool_;
  std::string tool_comment_;
  struct CodeCount {
    int count = 0;
    int first_line = 0;
    int waypoint = 0;
    const char* what = "";
    bool warning = false;
  };
  std::map<int, CodeCount> m_codes_;
  std::vector<std::pair<double, int>> g64_tolerances_;  // P [m], line
  int g64_q_line_ = 0;
  int fanuc_dwell_line_ = 0;
  double fanuc_dwell_p_ = 0;
};

}  // namespace cellpath::core::gcode
