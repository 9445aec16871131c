#pragma once
/// The time-optimal reference: an independent lower bound on the cycle time of a joint path
/// under joint velocity and acceleration limits (jerk ignored), so that the cycle time of
/// every planned trajectory can be given as a ratio to it. Time-optimal path
/// parameterization by reachability analysis (TOPP-RA: H. Pham, Q.-C. Pham, "A New Approach
/// to Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE T-RO 34(3),
/// 2018): a backward pass of controllable sets over the grid, then the greedy forward pass.
/// It shares no code with core/motion's feed schedule: it is the yardstick, not a planner.
///
/// The path is given on a grid s_0 < … < s_N of any parameter s by dq/ds and d²q/ds². The
/// reference does not discretize in s itself, whose speed along the path may vary without
/// bound (s = t of a trajectory that starts at rest has dq/ds → 0 there, and TOPP-RA's
/// first-order scheme in such an s is off by tens of per cent). It works in the joint-space
/// arc length σ (‖dq/dσ‖ = 1): the chords q(s_i+1) − q(s_i) come from dq and ddq by the cubic
/// Hermite rule, the tangent t = dq/dσ and curvature k = d²q/dσ² at each grid point from
/// the chords on either side (finite differences, second order). With w = ‖q̇‖ = dσ/dt,
/// x = w², u = dw/dt: q̇ = t·w, q̈ = t·u + k·x. On each chord u is constant (x linear in σ)
/// and the chord takes 2h / (w_i + w_i+1); the acceleration limits hold at each chord's
/// midpoint, the velocity limits, the cap and the maximum velocity curve at the grid points.
/// On a straight line in joint space this is exact whatever the parameterization, up to
/// where the switch from accelerating to braking falls between grid points; on a curve it
/// converges to the continuous optimum as the grid is refined (second order: a circle on 500
/// points is 1.2e-4 short of it, on 2,500 points 5e-6), from below on the paths tested. A
/// corner or reversal of the path in joint space (dq → 0 at a point where the direction
/// turns) is a large curvature at that grid point and makes the reference (nearly) stop
/// there, as the robot must. Chords shorter than 1e-12 of the longest join their points
/// into one: a stretch where q stands still costs no time. Where a joint reverses within a
/// chord its constraint is relaxed to a box (see the .cc), so the greedy forward pass is the
/// optimum of the discretized problem and a larger limit never gives a longer duration.
///
/// A trajectory that holds the limits at its samples gives, through PathFromSamples, a path
/// that admits ds/dt = 1 at every sample up to the discretization's error, so its reference
/// is not longer than that trajectory beyond that error: a time-optimal (bang-bang) line
/// sampled at 4 ms comes out 1e-5 to 3e-5 longer than itself (the switches fall between
/// samples), 6e-4 at 16 ms.
///
/// Cost: O(N) time (42 ms for 100,000 points on the development VM), a few arrays of N
/// doubles and N chords (6 doubles each); nothing is allocated per grid point.

#include <array>
#include <limits>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/sampler.h"
#include "core/robot/robot_model.h"

namespace cellpath::bench {

/// A point of a joint path q(s), s any increasing parameter (e.g. the time of a planned
/// trajectory).
struct PathPoint {
  double s = 0;
  core::Joints dq = core::Joints::Zero();   ///< dq/ds [rad per unit of s]
  core::Joints ddq = core::Joints::Zero();  ///< d²q/ds² [rad per unit of s²]
  /// Extra cap on ds/dt [unit of s per s], ≥ 0, +∞ for none (e.g. programmed feed / tip
  /// speed at ds/dt = 1).
  double max_sdot = std::numeric_limits<double>::infinity();
};

struct ReferenceResult {
  /// [s] minimum time from rest to rest; +∞ when !feasible.
  double duration = 0;
  /// ds/dt at each grid point of the optimum [unit of s per s]. Where dq = 0 the motion does
  /// not set ds/dt (q̇ = 0 for every finite ds/dt): 0 where the optimum is at rest there (the
  /// ends, a reversal), +∞ where it passes (a stretch where q stands still).
  std::vector<double> sdot;
  /// [s] time at each grid point of the optimum (t[0] = 0, t[N] = duration when feasible).
  std::vector<double> t;
  /// False when an interior grid point admits no ds/dt > 0 (max_sdot = 0 there; at the ends
  /// the path is at rest anyway), or the duration is infinite (two neighbouring grid points
  /// where w = ‖q̇‖ must be 0: dq = 0 with a finite max_sdot at both): the path has to stop
  /// for good, which is no reference for a cycle time. duration is then +∞; sdot and t are
  /// still the optimum's up to there.
  bool feasible = true;
};

/// Time-optimal path parameterization of `path` under |q̇_j| ≤ max_velocity[j],
/// |q̈_j| ≤ max_acceleration[j] for every joint and ds/dt ≤ max_sdot, from rest to rest
/// (q̇ = 0 at both ends), by TOPP-RA in the joint-space arc length (see the top of this
/// file). Jerk is ignored, so on the same path the result is a lower bound for any
/// jerk-limited schedule. A joint whose limit is +∞ is not bounded by it.
///
/// @param path at least 3 points, s finite and strictly increasing, dq and ddq finite,
///        max_sdot ≥ 0 (+∞ allowed); q must move over at least 2 of its intervals (or not at
///        all: the duration is then 0).
/// @param max_velocity [rad/s] per joint, > 0 (+∞: no limit).
/// @param max_acceleration [rad/s²] per joint, > 0 (+∞: no limit).
/// @returns the optimum; InvalidArgumentError naming the field (e.g. `path[3].s`,
///          `max_velocity[2]`) and the value when an input is out of range.
absl::StatusOr<ReferenceResult> TimeOptimalDuration(
    std::span<const PathPoint> path, const std::array<double, core::kDof>& max_velocity,
    const std::array<double, core::kDof>& max_acceleration);

/// The path of a sampled trajectory: s = the sample's t, dq/ds = q̇, d²q/ds² = q̈, and
/// max_sdot = feed_cap[i] / samples[i].feed where samples[i].feed > 1e-9 m/s (+∞
/// elsewhere, and everywhere when feed_cap is empty). With s = t, ds/dt = 1 is the sampled
/// trajectory itself, so TimeOptimalDuration's sdot is the speed-up it allows.
/// @param samples at least 3, t finite and strictly increasing, q̇ and q̈ finite; with a
///        feed_cap, feed finite and ≥ 0.
/// @param feed_cap [m/s] the programmed feed of each sample's move, one per sample, ≥ 0
///        (+∞: no cap); or empty for no cap.
/// @returns the path; InvalidArgumentError naming the field (`samples[4].t`,
///          `feed_cap[7]`, or the size of feed_cap) and the value otherwise.
absl::StatusOr<std::vector<PathPoint>> PathFromSamples(std::span<const core::JointSample> samples,
                                                       std::span<const double> feed_cap);

}  // namespace cellpath::bench
