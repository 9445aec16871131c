#include "core/validate/limit_scan.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/strings/str_format.h"
#include "core/motion/sampler.h"

namespace cellpath::core {

int LimitScan::count(EventKind kind) const {
  return static_cast<int>(std::count_if(excesses.begin(), excesses.end(),
                                        [&](const LimitExcess& e) { return e.kind == kind; }));
}

absl::StatusOr<LimitScan> ScanPlanLimits(const MotionPlan& plan, const LimitScanOptions& options) {
  LimitScan scan;
  const double duration = plan.duration();
  if (!(std::isfinite(duration) && duration > 0) || !(options.step > 0)) {
    return absl::InvalidArgumentError("ScanPlanLimits needs a whole plan and a step > 0");
  }
  const double n = std::ceil(duration / options.step) + 1;
  if (!(n <= static_cast<double>(options.max_points))) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("a limit scan of %g s at %g s has %.0f points, more than %zu", duration,
                        options.step, n, options.max_points));
  }
  const auto& joints = plan.context.robot->joints();
  // Open intervals per (kind, joint).
  std::map<std::pair<int, int>, LimitExcess> open;
  const auto close = [&](std::map<std::pair<int, int>, LimitExcess>::iterator it) {
    scan.excesses.push_back(it->second);
    return open.erase(it);
  };
  const auto violate = [&](EventKind kind, int j, double t, double value, double limit, int move) {
    const std::pair<int, int> key{static_cast<int>(kind), j};
    auto it = open.find(key);
    if (it != open.end() && t - it->second.t_end <= options.merge_gap) {
      LimitExcess& e = it->second;
      e.t_end = t;
      if (value > e.peak) {
        e.peak = value;
        e.t_peak = t;
      }
      return;
    }
    if (it != open.end()) close(it);
    open[key] = LimitExcess{kind, j, t, t, t, value, limit, move};
  };
  TrajectorySampler sampler(plan, options.step);
  JointSample previous, s;
  bool has_previous = false;
  while (sampler.Next(&s)) {
    ++scan.points;
    const bool reachable = !(s.flags & kSampleUnreachable);
    if (reachable) {
      scan.max_deviation = std::max(scan.max_deviation, s.deviation);
      double feed = plan.move(s.move).feed;
      if (s.blend >= 0) {
        const CornerBlend& b = plan.blend(s.blend);
        feed = std::max(plan.move(b.waypoint - 1).feed, plan.move(b.waypoint).feed);
      }
      if (feed > 0) scan.feed_ratio = std::max(scan.feed_ratio, s.feed / feed);
    }
    // The exact jerk in blends (the profile's, through the warp).
    Joints blend_jerk = Joints::Zero();
    const bool in_blend = s.blend >= 0 && reachable;
    if (in_blend) {
      double x, x_dot, x_ddot, x_dddot;
      plan.DomainTime(s.t, &x, &x_dot, &x_ddot, &x_dddot);
      JointState state;
      plan.BlendStateAt(plan.blend(s.blend), x, x_dot, x_ddot, x_dddot, &state, &blend_jerk);
    }
    for (int j = 0; j < kDof && reachable; ++j) {
      const JointLimits& l = joints[j].limits;
      const double v = std::abs(s.joints.v[j]), a = std::abs(s.joints.a[j]);
      scan.velocity_ratio[j] = std::max(scan.velocity_ratio[j], v / l.velocity);
      scan.acceleration_ratio[j] = std::max(scan.acceleration_ratio[j], a / l.acceleration);
      if (v > l.velocity * (1 + 1e-9)) {
        violate(EventKind::kVelocityLimit, j, s.t, v, l.velocity, s.move);
      }
      if (a > l.acceleration * (1 + 1e-9)) {
        violate(EventKind::kAccelerationLimit, j, s.t, a, l.acceleration, s.move);
      }
      double jerk = in_blend ? std::abs(blend_jerk[j]) : 0.0;
      // Not across a branch change: a joint jump is its own event (kConfigurationChange).
      if (has_previous && !(previous.flags & kSampleUnreachable) &&
          !(s.flags & kSampleConfigurationChange)) {
        jerk = std::max(jerk, std::abs(s.joints.a[j] - previous.joints.a[j]) / (s.t - previous.t));
      }
      scan.jerk_ratio[j] = std::max(scan.jerk_ratio[j], jerk / l.jerk);
      if (jerk > l.jerk * (1 + 1e-9)) violate(EventKind::kJerkLimit, j, s.t, jerk, l.jerk, s.move);
    }
    previous = s;
    has_previous = true;
  }
  for (auto it = open.begin(); it != open.end();) it = close(it);
  std::sort(scan.excesses.begin(), scan.excesses.end(),
            [](const LimitExcess& a, const LimitExcess& b) {
              return std::tie(a.t_start, a.kind, a.joint) < std::tie(b.t_start, b.kind, b.joint);
            });
  return scan;
}

}  // namespace cellpath::core
