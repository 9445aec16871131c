#pragma once
/// One linear move of the decoupled approach (paper §2): the tip moves on the straight line
/// P1→P2 (Lerp, Eq. 2), the tool axis on the great circle O1→O2 (Slerp, Eq. 3), and the
/// spin about the tool axis progresses with them (γ synchronized, Eq. 7), all driven by
/// one progress u ∈ [0, 1] so the duration is shared (Eq. 4, 5).
///
/// The orientation is R(u) = Rot(n, φ·u) · R1 · Rz(ψ·u): n ⟂ O1, O2 is the normal of the
/// great circle, φ the angle O1→O2, ψ the spin that lands exactly on R2. Its tool axis is
/// exactly Eq. 3 at constant angular rate, and it has no gimbal lock: unlike α(t), β(t) from
/// Eq. 6 it stays smooth when the tool axis passes ±x (β = ±90°). At the ends it is the
/// commanded pose; in between the spin is linear in u as γ is in Eq. 7. A spin of more than
/// half a turn is kept as written when the waypoints carry the paper's γ.

#include "absl/status/statusor.h"
#include "core/robot/robot_model.h"
#include "core/toolpath/toolpath.h"

namespace cellpath::core {

struct LinearMove {
  Vector3 p1 = Vector3::Zero(), p2 = Vector3::Zero();  ///< tip at start / end [m]
  Matrix3 R1 = Matrix3::Identity(), R2 = Matrix3::Identity();
  double length = 0;                    ///< L = ‖P2 − P1‖ [m]
  Vector3 direction = Vector3::Zero();  ///< t = (P2 − P1)/L, zero when L = 0
  Vector3 normal = Vector3::UnitZ();    ///< n, unit normal of the tool-axis great circle
  double axis_angle = 0;                ///< φ [rad], angle O1→O2
  double spin = 0;                      ///< ψ [rad]
  double rotation_angle = 0;            ///< geodesic angle R1→R2 [rad]
  double feed = 0;                      ///< commanded tip feed F [m/s]
  double duration = 0;                  ///< nominal duration D = max(L/F, θ/Ω) [s] (Eq. 4)
  int waypoint = 0;                     ///< index of the target waypoint in the toolpath
  /// Set by the planner: the IK walk found solutions within limits along the whole move.
  bool reachable = true;
  /// Set by the planner where the move joins a dense stretch (core/motion/dense_stretch.h):
  /// the largest distance of the replaced waypoints' tips from it [m] and of their tool axes
  /// from its tool-axis arc [rad]. The move is within these of the polyline it replaces.
  double joined_deviation = 0, joined_angular_deviation = 0;

  /// Tip position and orientation at progress u.
  void Pose(double u, Vector3* p, Matrix3* R) const;

  /// Pose, twist V = (ṗ, ω) and its derivative A = (p̈, ω̇) in the path frame, for progress
  /// u with time derivatives u̇, ü.
  void Motion(double u, double u_dot, double u_ddot, Vector3* p, Matrix3* R, Twist* V,
              Twist* A) const;

  /// Tool axis O(u) (exactly Eq. 3).
  Vector3 Axis(double u) const;
};

/// Builds the move from waypoint `from` to waypoint `to` (index `to_index`).
/// @param feed tip feed F [m/s] in kFeedRange; angular_feed Ω [rad/s] in kAngularFeedRange
///        (core/common/input_ranges.h; else InvalidArgumentError naming the waypoint): the
///        duration is max(L/F, θ/Ω), so a pure re-orientation (L = 0) runs at Ω instead of
///        dividing by 0.
/// Callers drop waypoints that repeat the previous pose; a zero move here is an error.
absl::StatusOr<LinearMove> MakeLinearMove(const Waypoint& from, const Waypoint& to, int to_index,
                                          double feed, double angular_feed);

}  // namespace cellpath::core
