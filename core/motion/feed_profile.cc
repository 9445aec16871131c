#include "core/motion/feed_profile.h"

#include <algorithm>
#include <cmath>

namespace cellpath::core {

SCurveRamp::SCurveRamp(double peak, double max_acceleration, double max_jerk)
    : peak_(std::max(0.0, peak)), jerk_(max_jerk) {
  if (peak_ <= max_acceleration * max_acceleration / max_jerk) {
    // The acceleration never reaches its limit: a triangular acceleration profile.
    jerk_time_ = std::sqrt(peak_ / max_jerk);
    acceleration_time_ = 0.0;
  } else {
    jerk_time_ = max_acceleration / max_jerk;
    acceleration_time_ = peak_ / max_acceleration - jerk_time_;
  }
  peak_acceleration_ = jerk_ * jerk_time_;
}

void SCurveRamp::Evaluate(double t, double* x, double* v, double* a) const {
  const double T = duration();
  if (t <= 0.0) {
    *x = 0.0, *v = 0.0, *a = 0.0;
    return;
  }
  if (t >= T) {
    *x = distance() + peak_ * (t - T), *v = peak_, *a = 0.0;
    return;
  }
  const double tj = jerk_time_, ta = acceleration_time_, j = jerk_, ap = peak_acceleration_;
  if (t < tj) {
    *a = j * t;
    *v = j * t * t / 2;
    *x = j * t * t * t / 6;
    return;
  }
  const double x1 = j * tj * tj * tj / 6, v1 = j * tj * tj / 2;
  if (t < tj + ta) {
    const double h = t - tj;
    *a = ap;
    *v = v1 + ap * h;
    *x = x1 + v1 * h + ap * h * h / 2;
    return;
  }
  // Last phase: mirror of the first about the end (speed peak − j·r²/2, r = T − t).
  const double r = T - t;
  *a = j * r;
  *v = peak_ - j * r * r / 2;
  *x = distance() - peak_ * r + j * r * r * r / 6;
}

double SCurveRamp::PeakForDistance(double distance, double max_acceleration, double max_jerk) {
  if (distance <= 0.0) return 0.0;
  // Triangular: x = p·sqrt(p/j)  →  p = (x²·j)^(1/3).
  const double triangular = std::cbrt(distance * distance * max_jerk);
  const double a = max_acceleration, j = max_jerk;
  if (triangular <= a * a / j) return triangular;
  // Trapezoidal: x = p (p/a + a/j) / 2  →  p²/a + p·a/j − 2x = 0.
  const double b = a / j;
  return 0.5 * a * (-b + std::sqrt(b * b + 8.0 * distance / a));
}

FeedProfile::FeedProfile(double nominal_duration, double max_acceleration, double max_jerk)
    : nominal_duration_(nominal_duration) {
  ramp_ = SCurveRamp(1.0, max_acceleration, max_jerk);
  if (2.0 * ramp_.distance() > nominal_duration_) {
    ramp_ =
        SCurveRamp(SCurveRamp::PeakForDistance(nominal_duration_ / 2, max_acceleration, max_jerk),
                   max_acceleration, max_jerk);
  }
  cruise_speed_ = ramp_.peak();
  const double cruise = nominal_duration_ - 2.0 * ramp_.distance();
  duration_ =
      2.0 * ramp_.duration() + (cruise_speed_ > 0 ? std::max(0.0, cruise) / cruise_speed_ : 0);
}

FeedProfile FeedProfile::Identity(double nominal_duration) {
  FeedProfile p;
  p.nominal_duration_ = p.duration_ = nominal_duration;
  p.cruise_speed_ = 1.0;
  p.identity_ = true;
  return p;
}

void FeedProfile::Evaluate(double t, double* tau, double* tau_dot, double* tau_ddot) const {
  t = std::clamp(t, 0.0, duration_);
  if (identity_) {
    *tau = t;
    *tau_dot = 1.0;
    *tau_ddot = 0.0;
    return;
  }
  const double T_r = ramp_.duration();
  if (t <= T_r) {
    ramp_.Evaluate(t, tau, tau_dot, tau_ddot);
    return;
  }
  if (t >= duration_ - T_r) {
    double x, v, a;
    ramp_.Evaluate(duration_ - t, &x, &v, &a);
    *tau = nominal_duration_ - x;
    *tau_dot = v;
    *tau_ddot = -a;
    return;
  }
  *tau = ramp_.distance() + cruise_speed_ * (t - T_r);
  *tau_dot = cruise_speed_;
  *tau_ddot = 0.0;
}

double FeedProfile::TimeAt(double tau) const {
  tau = std::clamp(tau, 0.0, nominal_duration_);
  if (identity_) return tau;
  const double T_r = ramp_.duration();
  const double ramp_distance = ramp_.distance();
  auto invert_ramp = [&](double x) {
    // τ(t) is increasing on the ramp: bisection, then Newton polish.
    double lo = 0.0, hi = T_r;
    for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
      const double mid = 0.5 * (lo + hi);
      double xm, vm, am;
      ramp_.Evaluate(mid, &xm, &vm, &am);
      (xm < x ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  if (tau <= ramp_distance) return invert_ramp(tau);
  if (tau >= nominal_duration_ - ramp_distance) {
    return duration_ - invert_ramp(nominal_duration_ - tau);
  }
  return T_r + (tau - ramp_distance) / cruise_speed_;
}

}  // namespace cellpath::core
