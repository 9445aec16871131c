#pragma once
/// The physical range of every number cellpath accepts, in one place. Each edge of core
/// checks its numbers against these ranges before anything computes with them: the toolpath
/// readers (pose CSV, G-code, APT CL), the options (ToolpathReadOptions, MotionOptions,
/// PlanJobOptions), the cell.yaml loader, the URDF loader, and the server's request
/// conversion. A number must be finite, not a denormal (subnormal) double, and inside its
/// range; the error names the file, line and field, or the API field path, and the range in
/// the unit of the field, e.g. `table3.csv:12: x_mm must be within ±100000 mm, got 1e+300`.
///
/// The ranges are generous, far beyond any real cell, so that no real program is refused,
/// but physically meaningful: a value outside is a unit mistake, a corrupted file or an
/// attack, never a program to plan. Inside them every derived quantity stays finite and far
/// from overflow (durations, sample counts, ramps; see the tests in
/// tests/core/motion/input_extremes_test.cc, which plan the extremes of every range).
///
/// Ranges are in SI (m, rad, s). A range whose min is > 0 accepts positive values only; one
/// whose min is 0 accepts zero; a symmetric one (min = −max) accepts zero and both signs.

#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cellpath::core {

/// The closed interval [min, max] of accepted values of one kind of number [SI].
struct InputRange {
  double min = 0;
  double max = 0;
};

// ---- lengths ---------------------------------------------------------------------------

/// Positions [m]: toolpath coordinates (x y z, G-code X Y Z I J K, APT GOTO, CIRCLE centre,
/// MSYS origin), placements in cell.yaml (xyz_mm), URDF joint and geometry origins, and the
/// poses of a request. The largest robot cells (track-mounted robots, aerospace gantries) span
/// some 50 m; a coordinate beyond ±100 m is a unit mistake (inches as µm, metres as mm). At
/// 100 m a double still resolves 1.4e-14 m.
inline constexpr InputRange kCoordinateRange{-100.0, 100.0};

/// Sizes of primitive bodies [m]: box sides, cylinder radii and lengths, sphere radii, in
/// cell.yaml and in URDF collision geometry; and APT CIRCLE radii. Nothing longer than the
/// cell (200 m across) can be in it; below 1 µm a body is below every clearance that is
/// checked (millimetres) and below the resolution of its own mesh.
inline constexpr InputRange kPrimitiveSizeRange{1e-6, 200.0};

/// Magnitude of a mesh scale factor (URDF `<mesh scale>`, per axis; a negative factor
/// mirrors the mesh, and is allowed): from a mesh drawn in µm (1e-6) to one scaled up a
/// thousandfold. Together with kMeshUnitRange this keeps a mesh of a few metres within the
/// cell.
inline constexpr InputRange kMeshScaleRange{1e-6, 1e3};

/// Metres per mesh file unit (cell.yaml length_unit: mm, m or in; a COLLADA file's
/// `<unit meter>`): from µm to km files.
inline constexpr InputRange kMeshUnitRange{1e-6, 1e3};

// ---- speeds, accelerations, jerks ------------------------------------------------------

/// Tool tip feeds [m/s]: pose CSV feed columns and directives, G-code F, APT FEDRAT, the
/// rapid feed, MotionOptions::feed and feed_override, the request's feeds. 1 µm/s
/// (0.06 mm/min) is ten times below the slowest machining feeds (creep-feed grinding, EDM);
/// 100 m/s is ten times the fastest robot's tip speed. A move across the whole coordinate
/// range at the smallest feed lasts 3.5e8 s: finite, and its sample count is refused by the
/// sample limit, computed in double before any conversion to an integer.
inline constexpr InputRange kFeedRange{1e-6, 100.0};

/// Angular feeds of the tool [rad/s] (MotionOptions::angular_feed, a waypoint's angular
/// feed): up to 100 rad/s (5730°/s), several times the fastest robot wrist (about
/// 1000°/s); down to 1e-6 rad/s, as slow as kFeedRange's minimum on a 1 m lever.
inline constexpr InputRange kAngularFeedRange{1e-6, 100.0};

/// Path acceleration of the start and stop ramps [m/s²]: up to 1e4 m/s² (about 1000 g, ten
/// times what a robot arm reaches).
inline constexpr InputRange kPathAccelerationRange{1e-6, 1e4};
/// Path jerk of the ramps [m/s³]: up to 1e6 m/s³ (100 times a robot's).
inline constexpr InputRange kPathJerkRange{1e-6, 1e6};
/// Angular acceleration of the tool in the ramps [rad/s²].
inline constexpr InputRange kAngularAccelerationRange{1e-6, 1e4};
/// Angular jerk of the tool in the ramps [rad/s³].
inline constexpr InputRange kAngularJerkRange{1e-6, 1e6};

// ---- joints ----------------------------------------------------------------------------

/// Joint position limits [rad] (URDF `<limit lower upper>`): two turns each way, the range
/// continuous joints get (RobotModel), so that IK's 2π copies stay few and finite.
inline constexpr InputRange kJointPositionLimitRange{-4 * std::numbers::pi, 4 * std::numbers::pi};
/// Joint velocity limits [rad/s] (URDF `<limit velocity>`): the fastest robot axes turn at
/// about 15 rad/s (860°/s); 100 rad/s leaves room for any.
inline constexpr InputRange kJointVelocityRange{1e-6, 100.0};
/// Joint acceleration limits [rad/s²] (cell.yaml robot.joints.*.acceleration_deg_per_s2, and
/// RobotModelOptions::default_acceleration): up to 1e4 rad/s², ten times the fastest axes.
inline constexpr InputRange kJointAccelerationRange{1e-6, 1e4};
/// Joint jerk limits [rad/s³] (cell.yaml jerk_deg_per_s3, default_jerk).
inline constexpr InputRange kJointJerkRange{1e-6, 1e6};

/// Joint positions of a trajectory's samples [rad] (ValidateTrajectory's uploads): a hundred
/// turns either way. A sample outside a joint's limits is a violation (an event), not an
/// error; one beyond a hundred turns is garbage.
inline constexpr InputRange kJointSamplePositionRange{-200 * std::numbers::pi,
                                                      200 * std::numbers::pi};
/// Joint velocities of a trajectory's samples [rad/s]: 100 times the largest velocity limit.
inline constexpr InputRange kJointSampleVelocityRange{-1e4, 1e4};
/// Joint accelerations of a trajectory's samples [rad/s²]: 100 times the largest limit.
inline constexpr InputRange kJointSampleAccelerationRange{-1e6, 1e6};

// ---- time ------------------------------------------------------------------------------

/// Controller period [s] (MotionOptions::period, cell.yaml motion.period_s, the request's
/// period_s): from 0.1 ms (the fastest servo interfaces) to 1 s.
inline constexpr InputRange kPeriodRange{1e-4, 1.0};

/// A dwell [s] (G-code G4 P and a canned cycle's P, Waypoint::dwell, the dwells at one
/// waypoint added up): at most a day; longer is a unit mistake (ms read as s). APT DELAY has
/// a tighter limit of its own (core/toolpath/apt_cl.h).
inline constexpr InputRange kDwellRange{0.0, 86400.0};
/// Sample times of a trajectory [s] (ValidateTrajectory's t_s): ±1e7 s (115 days).
inline constexpr InputRange kSampleTimeRange{-1e7, 1e7};
/// Smallest step between two sample times [s]: 1 ns. Below it the finite differences that
/// give velocities and accelerations lose every digit (and overflow for steps near 1e-300).
inline constexpr double kMinSampleInterval = 1e-9;

// ---- tolerances and angles -------------------------------------------------------------

/// Cornering tolerance of the tool tip [m] (MotionOptions::tolerance, tolerance_mm in files,
/// cells and requests): from 0.1 µm, below any machine's repeatability, to 1 m.
inline constexpr InputRange kToleranceRange{1e-7, 1.0};
/// Cornering tolerance of the tool axis [rad] (angular_tolerance_deg): from 1e-6 rad
/// (0.00006°) to 90°.
inline constexpr InputRange kAngularToleranceRange{1e-6, std::numbers::pi / 2};
/// Chord tolerance of arcs replaced by moves [m] (ToolpathReadOptions::arc_tolerance,
/// arc_tolerance_mm): from 0.1 µm (CAM systems write 1 µm at best) to 1 m.
inline constexpr InputRange kArcToleranceRange{1e-7, 1.0};

/// Angles [rad]: the paper's α β γ (pose CSV, G-code A B C, a request's paper angles), a
/// machine's rotary axis positions, rpy_deg of placements: a hundred turns
/// either way (a rotary table may wind many turns in a 4-axis program; γ keeps the spin a
/// user wrote). At 200π a double still resolves 1e-13 rad. (A URDF's origin rpy reaches us
/// as urdfdom's quaternion: it is checked to be a finite rotation.)
inline constexpr InputRange kAngleRange{-200 * std::numbers::pi, 200 * std::numbers::pi};

/// Singularity thresholds of validation [rad] (wrist_singularity_deg, elbow_singularity_deg):
/// 0 (off) to 90°.
inline constexpr InputRange kSingularityAngleRange{0.0, std::numbers::pi / 2};
/// Shoulder singularity threshold [m] (shoulder_singularity_mm): 0 to 10 m.
inline constexpr InputRange kShoulderSingularityRange{0.0, 10.0};
/// Threshold of the smallest singular value of J (angular rows × 1 m; dimensionless): 0 to
/// 100, above the largest singular value of any arm of a few metres' reach.
inline constexpr InputRange kSingularValueRange{0.0, 100.0};
/// Warning margin to a joint limit [rad] (position_margin_deg): 0 to 180°.
inline constexpr InputRange kPositionMarginRange{0.0, std::numbers::pi};
/// Clearance margin between bodies [m] (clearance_mm): 0 to 1 m.
inline constexpr InputRange kClearanceRange{0.0, 1.0};
/// Clearance horizons [m] (validation.clearance_horizon_mm, self_clearance_horizon_mm): 0 to
/// 10 m (ClearanceHorizons; within them the minimum clearance is measured exactly).
inline constexpr InputRange kClearanceHorizonRange{0.0, 10.0};

// ---- checking --------------------------------------------------------------------------

/// The unit a number is written in: SI per unit and its name, for messages.
struct InputUnit {
  double si_per_unit = 1.0;
  const char* name = "";
};

inline constexpr double kDegree = std::numbers::pi / 180.0;
inline constexpr InputUnit kUnitMm{1e-3, "mm"};
inline constexpr InputUnit kUnitM{1.0, "m"};
inline constexpr InputUnit kUnitDeg{kDegree, "deg"};
inline constexpr InputUnit kUnitRad{1.0, "rad"};
inline constexpr InputUnit kUnitMmPerS{1e-3, "mm/s"};
inline constexpr InputUnit kUnitMPerS{1.0, "m/s"};
inline constexpr InputUnit kUnitDegPerS{kDegree, "deg/s"};
inline constexpr InputUnit kUnitRadPerS{1.0, "rad/s"};
inline constexpr InputUnit kUnitMmPerS2{1e-3, "mm/s^2"};
inline constexpr InputUnit kUnitMPerS2{1.0, "m/s^2"};
inline constexpr InputUnit kUnitMmPerS3{1e-3, "mm/s^3"};
inline constexpr InputUnit kUnitMPerS3{1.0, "m/s^3"};
inline constexpr InputUnit kUnitDegPerS2{kDegree, "deg/s^2"};
inline constexpr InputUnit kUnitRadPerS2{1.0, "rad/s^2"};
inline constexpr InputUnit kUnitDegPerS3{kDegree, "deg/s^3"};
inline constexpr InputUnit kUnitRadPerS3{1.0, "rad/s^3"};
inline constexpr InputUnit kUnitS{1.0, "s"};
inline constexpr InputUnit kUnitNone{1.0, ""};

/// Why `value`, written in `unit`, is not accepted by `range` (SI), as the end of a sentence
/// that starts with the field's name; empty when it is accepted. The value must be finite
/// ("must be finite, got nan"), positive when the range is ("must be > 0, got -5"),
/// non-negative when the range starts at 0 ("must be >= 0, got -1"), a normal double, in
/// `unit` and in SI ("must not be a denormal number, got 4.94066e-324"), and inside the
/// range, with a relative slack of 1e-12 for the rounding of unit conversions ("must be
/// within ±100000 mm, got 1e+300", "must be within [0.001, 100000] mm/s, got 1e-09").
inline std::string RangeViolation(double value, const InputRange& range, const InputUnit& unit) {
  const std::string space = unit.name[0] == '\0' ? "" : " ";
  // The value with 9 digits (a value just past a bound shows as past it), the bounds with 6.
  if (!std::isfinite(value)) return absl::StrFormat("must be finite, got %.9g", value);
  if (range.min > 0 && !(value > 0)) return absl::StrFormat("must be > 0, got %.9g", value);
  if (range.min == 0 && value < 0) return absl::StrFormat("must be >= 0, got %.9g", value);
  const double si = value * unit.si_per_unit;
  if (std::fpclassify(value) == FP_SUBNORMAL || std::fpclassify(si) == FP_SUBNORMAL) {
    return absl::StrFormat("must not be a denormal number, got %.9g", value);
  }
  const double lo = range.min / unit.si_per_unit, hi = range.max / unit.si_per_unit;
  constexpr double kSlack = 1e-12;
  if (value >= lo - kSlack * std::abs(lo) && value <= hi + kSlack * std::abs(hi) &&
      std::isfinite(si)) {
    return "";
  }
  if (range.min == -range.max) {
    return absl::StrFormat("must be within ±%g%s%s, got %.9g", hi, space, unit.name, value);
  }
  return absl::StrFormat("must be within [%g, %g]%s%s, got %.9g", lo, hi, space, unit.name, value);
}

/// InvalidArgumentError "<prefix><field> <RangeViolation>" when `value` is not accepted;
/// OkStatus otherwise. `prefix` is where the number is ("part.csv:12: ", "cell.yaml:4: ", or
/// empty for an API field path).
inline absl::Status CheckInputRange(double value, const InputRange& range, const InputUnit& unit,
                                    std::string_view field, std::string_view prefix = {}) {
  std::string violation = RangeViolation(value, range, unit);
  if (violation.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(absl::string_view(prefix.data(), prefix.size()),
                                                 absl::string_view(field.data(), field.size()),
                                                 field.empty() ? "" : " ", violation));
}

}  // namespace cellpath::core
