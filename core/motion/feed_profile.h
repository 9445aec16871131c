#pragma once
/// The feed along the whole path as a time warp: nominal time τ (the time the path takes at
/// the commanded feeds) as a function of real time t. τ̇ ramps from 0 to 1 with a
/// jerk-limited S-curve at the start and back to 0 at the stop (Fig. 3b) and is 1 in
/// between, so every move runs at its own feed and the ramps may span many short moves of a
/// dense CAM path. A path too short for full ramps peaks below 1.
///
/// Stops (a dwell, a program stop, a tool change: core/toolpath/toolpath.h) split the path
/// into runs: each run ramps up from rest and back down to rest on its own, and τ stays at a
/// stop for its dwell.

#include <vector>

namespace cellpath::core {

/// A jerk-limited rise of a speed from 0 to `peak`: jerk +j, 0, −j (3 phases).
class SCurveRamp {
 public:
  SCurveRamp() = default;
  /// @param peak final speed, ≥ 0; max_acceleration, max_jerk > 0 (units of the speed).
  SCurveRamp(double peak, double max_acceleration, double max_jerk);

  double duration() const { return 2.0 * jerk_time_ + acceleration_time_; }
  /// The distance covered (peak · duration / 2 by symmetry).
  double distance() const { return 0.5 * peak_ * duration(); }
  double peak() const { return peak_; }

  /// Position, speed, acceleration at t ∈ [0, duration()] (clamped beyond).
  void Evaluate(double t, double* x, double* v, double* a) const;

  /// The peak whose ramp covers `distance` (inverse of distance() in the peak).
  static double PeakForDistance(double distance, double max_acceleration, double max_jerk);

 private:
  double peak_ = 0, jerk_ = 0, jerk_time_ = 0, acceleration_time_ = 0, peak_acceleration_ = 0;
};

/// Where the path comes to rest: at nominal time tau, for dwell seconds.
struct FeedStop {
  double tau = 0;    ///< [s], in [0, nominal duration]
  double dwell = 0;  ///< [s], ≥ 0
};

class FeedProfile {
 public:
  FeedProfile() = default;
  /// @param nominal_duration τ at the end of the path [s], > 0.
  /// @param max_acceleration, max_jerk limits of τ̈ [1/s] and τ⃛ [1/s²], > 0.
  /// @param stops where τ̇ comes to 0 (sorted by tau; at 0 or at the end: a dwell there).
  ///        Memory: one run per stop.
  FeedProfile(double nominal_duration, double max_acceleration, double max_jerk,
              const std::vector<FeedStop>& stops = {});
  /// τ = t throughout (no ramps): the nominal timeline a FeedSchedule then warps.
  static FeedProfile Identity(double nominal_duration);
  bool identity() const { return identity_; }

  /// Real duration of the path [s].
  double duration() const { return duration_; }
  double nominal_duration() const { return nominal_duration_; }
  /// The peak of τ̇ of the first run (1 unless it is too short for full ramps).
  double peak() const { return runs_.empty() ? 1.0 : runs_.front().ramp.peak(); }
  double ramp_duration() const { return runs_.empty() ? 0.0 : runs_.front().ramp.duration(); }
  /// The dwells' total [s].
  double dwell() const { return dwell_; }

  /// τ, τ̇, τ̈ at real time t (clamped to [0, duration()]).
  void Evaluate(double t, double* tau, double* tau_dot, double* tau_ddot) const;

  /// The real time at which τ(t) = tau (clamped to [0, nominal_duration()]); at a stop, the
  /// time it is reached.
  double TimeAt(double tau) const;

 private:
  // A run from rest to rest over [tau0, tau0 + length] of nominal time, starting at real
  // time t0 (after the dwell before it), lasting `duration`.
  struct Run {
    double tau0 = 0, length = 0, t0 = 0, duration = 0, cruise_speed = 0;
    SCurveRamp ramp;
  };
  static Run MakeRun(double tau0, double length, double t0, double max_acceleration,
                     double max_jerk);
  const Run& RunAtTime(double t) const;
  const Run& RunAtTau(double tau) const;

  double nominal_duration_ = 0, duration_ = 0, dwell_ = 0;
  bool identity_ = false;
  std::vector<Run> runs_;
};

}  // namespace cellpath::core
