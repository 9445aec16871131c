#pragma once
/// Options of the planner and the sampler (SI units). The cell gives defaults; a request or
/// the command line overrides them.

#include <optional>

namespace cellpath::core {

struct MotionOptions {
  /// Feed where neither the toolpath nor a waypoint gives one [m/s].
  double feed = 0.1;
  /// When set, replaces every feed of the toolpath [m/s] (command line --feed).
  std::optional<double> feed_override;
  /// Cornering tolerance of the tip [m]: the FK deviation of each corner blend from the
  /// commanded polyline stays within it (a guarantee, checked).
  double tolerance = 0.5e-3;
  /// Cornering tolerance of the tool axis [rad], for corners where the axis turns.
  double angular_tolerance = 0.5 * 3.14159265358979323846 / 180.0;
  /// Speed of pure re-orientations (L = 0) and cap on the tool's angular speed on every
  /// move [rad/s]; a move lasts max(L/F, θ/angular_feed).
  double angular_feed = 2.0943951023931953;  // 120 deg/s
  /// Path acceleration [m/s²] and jerk [m/s³] of the S-curve at the start and stop.
  double path_acceleration = 1.0;
  double path_jerk = 10.0;
  /// Angular acceleration [rad/s²] and jerk [rad/s³] of the tool in the S-curve ramps (the
  /// ramp obeys both these and the path limits).
  double angular_acceleration = 25.132741228718345;  // 1440 deg/s²
  double angular_jerk = 251.32741228718345;          // 14400 deg/s³
  /// Feed adaptation (off by default): where the joint velocity or acceleration limits
  /// would be exceeded, lower the feed of those moves until they hold (see
  /// core/validate/feed_adaptation.h); each slow-down is reported.
  bool adapt_feed = false;
  /// The paper's plan as programmed (off by default): one S-curve ramp at the start and stop
  /// and every move at its programmed feed, with nothing that makes the joints keep their
  /// limits (validation reports where they do not). Off: the feed schedule
  /// (core/motion/feed_schedule.h) holds every joint's velocity, acceleration and jerk
  /// limit along the whole path, slowing down only where and as much as a limit needs.
  bool as_programmed = false;
  /// Controller period [s] of the sampled trajectory.
  double period = 0.004;
  /// Threads that blend the corners, 1 to 16; a toolpath with fewer than 64 corners uses
  /// one. The corners are independent, so the plan does not depend on it (bit for bit).
  int planning_threads = 2;
};

}  // namespace cellpath::core
