#pragma once
/// A plan's joint limits checked between samples: the plan is analytic, so it is evaluated
/// at a fine step of its own (not the controller period) and each joint's velocity,
/// acceleration and jerk compared with its limits. Velocity and acceleration are exact at
/// each point (q̇ = J⁻¹V, q̈ from the profile or J⁻¹(A − J̇q̇)); the jerk is exact in blends
/// and, on linear sections, the change of q̈ over one step, which is the mean of the jerk
/// over the step (q̈ is continuous): a step of 0.25 ms resolves every jerk phase the planner
/// makes. Not across a change of IK branch (a joint jump, reported as its own event). Excesses are
/// intervals of the plan's time, merged per joint and quantity across gaps shorter than
/// `merge_gap`, so their number depends on neither the controller period nor the scan step once the
/// step resolves them. Also the tip's speed against the programmed feed and the largest tip
/// deviation from the polyline.

#include <array>
#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/planner.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// An interval where a joint exceeds a limit.
struct LimitExcess {
  EventKind kind = EventKind::kJerkLimit;  ///< velocity, acceleration or jerk limit
  int joint = 0;
  double t_start = 0, t_end = 0;  ///< [s]
  double t_peak = 0;              ///< where it is worst [s]
  double peak = 0, limit = 0;     ///< [rad/s, rad/s², rad/s³]
  int move = 0;                   ///< the move at t_start (MotionPlan::move index)
};

struct LimitScanOptions {
  double step = 0.25e-3;    ///< [s]
  double merge_gap = 0.05;  ///< [s]
  size_t max_points = 200'000'000;
};

struct LimitScan {
  std::vector<LimitExcess> excesses;  ///< by start time
  /// Worst ratio to each joint's limit over the scan.
  std::array<double, kDof> velocity_ratio{}, acceleration_ratio{}, jerk_ratio{};
  /// Worst tip speed over the programmed feed (the faster of a blend's two moves).
  double feed_ratio = 0;
  double max_deviation = 0;  ///< tip from the polyline [m], reachable points
  size_t points = 0;
  int count(EventKind kind) const;
};

/// Scans a whole plan (PlanToolpath's). ResourceExhaustedError beyond options.max_points.
absl::StatusOr<LimitScan> ScanPlanLimits(const MotionPlan& plan,
                                         const LimitScanOptions& options = {});

}  // namespace cellpath::core
