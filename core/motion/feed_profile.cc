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

FeedProfile::Run FeedProfile::MakeRun(double tau0, double length, double t0,
                                      double max_acceleration, double max_jerk) {
  Run run;
  run.tau0 = tau0;
  run.length = length;
  run.t0 = t0;
  run.ramp = SCurveRamp(1.0, max_acceleration, max_jerk);
  if (2.0 * run.ramp.distance() > length) {
    run.ramp = SCurveRamp(SCurveRamp::PeakForDistance(length / 2, max_acceleration, max_jerk),
                          max_acceleration, max_jerk);
  }
  run.cruise_speed = run.ramp.peak();
  const double cruise = length - 2.0 * run.ramp.distance();
  run.duration = 2.0 * run.ramp.duration() +
                 (run.cruise_speed > 0 ? std::max(0.0, cruise) / run.cruise_speed : 0);
  return run;
}

FeedProfile::FeedProfile(double nominal_duration, double max_acceleration, double max_jerk,
                         const std::vector<FeedStop>& stops)
    : nominal_duration_(nominal_duration) {
  double tau = 0, t = 0;
  for (const FeedStop& stop : stops) {
    const double at = std::clamp(stop.tau, tau, nominal_duration_);
    if (at > tau) {
      runs_.push_back(MakeRun(tau, at - tau, t, max_acceleration, max_jerk));
      t += runs_.back().duration;
      tau = at;
    }
    t += stop.dwell;
    dwell_ += stop.dwell;
  }
  if (nominal_duration_ > tau || runs_.empty()) {
    runs_.push_back(MakeRun(tau, nominal_duration_ - tau, t, max_acceleration, max_jerk));
    t += runs_.back().duration;
  }
  duration_ = t;
}

FeedProfile FeedProfile::Identity(double nominal_duration) {
  FeedProfile p;
  p.nominal_duration_ = p.duration_ = nominal_duration;
  p.identity_ = true;
  return p;
}

const FeedProfile::Run& FeedProfile::RunAtTime(double t) const {
  auto it = std::upper_bound(runs_.begin(), runs_.end(), t,
                             [](double time, const Run& r) { return time < r.t0; });
  return it == runs_.begin() ? runs_.front() : *(it - 1);
}

const FeedProfile::Run& FeedProfile::RunAtTau(double tau) const {
  // The run that reaches tau (a stop belongs to the run arriving there).
  auto it = std::lower_bound(runs_.begin(), runs_.end(), tau,
                             [](const Run& r, double x) { return r.tau0 + r.length < x; });
  return it == runs_.end() ? runs_.back() : *it;
}

void FeedProfile::Evaluate(double t, double* tau, double* tau_dot, double* tau_ddot) const {
  t = std::clamp(t, 0.0, duration_);
  if (identity_) {
    *tau = t;
    *tau_dot = 1.0;
    *tau_ddot = 0.0;
    return;
  }
  const Run& run = RunAtTime(t);
  const double s = t - run.t0;
  const double T_r = run.ramp.duration();
  if (s <= 0.0 || s >= run.duration) {
    // At rest: before the run (a dwell at the start) or after it (a dwell at its stop).
    *tau = s <= 0.0 ? run.tau0 : run.tau0 + run.length;
    *tau_dot = 0.0;
    *tau_ddot = 0.0;
    return;
  }
  if (s <= T_r) {
    run.ramp.Evaluate(s, tau, tau_dot, tau_ddot);
    *tau += run.tau0;
    return;
  }
  if (s >= run.duration - T_r) {
    double x, v, a;
    run.ramp.Evaluate(run.duration - s, &x, &v, &a);
    *tau = run.tau0 + run.length - x;
    *tau_dot = v;
    *tau_ddot = -a;
    return;
  }
  *tau = run.tau0 + run.ramp.distance() + run.cruise_speed * (s - T_r);
  *tau_dot = run.cruise_speed;
  *tau_ddot = 0.0;
}

double FeedProfile::TimeAt(double tau) const {
  tau = std::clamp(tau, 0.0, nominal_duration_);
  if (identity_) return tau;
  const Run& run = RunAtTau(tau);
  const double x = std::clamp(tau - run.tau0, 0.0, run.length);
  const double T_r = run.ramp.duration();
  const double ramp_distance = run.ramp.distance();
  auto invert_ramp = [&](double d) {
    // τ(t) is increasing on the ramp: bisection.
    double lo = 0.0, hi = T_r;
    for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
      const double mid = 0.5 * (lo + hi);
      double xm, vm, am;
      run.ramp.Evaluate(mid, &xm, &vm, &am);
      (xm < d ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  if (x <= ramp_distance) return run.t0 + invert_ramp(x);
  if (x >= run.length - ramp_distance) {
    return run.t0 + run.duration - invert_ramp(run.length - x);
  }
  return run.t0 + T_r + (x - ramp_distance) / run.cruise_speed;
}

}  // namespace cellpath::core
