#pragma once
/// Corner blending, the planner's third step: kinematic local corner smoothing (the paper's
/// Sec. 3). Each sharp corner's unblended trajectory on [t − T_C/2, t + T_C/2] is replaced
/// per joint by a 3-segment constant-jerk profile (jerk_profile.h) between the joint states
/// (q, q̇, q̈) of the unblended path at its ends.
///
/// A corner where the velocity does not change (collinear points with the same feed and
/// orientation) is smooth already and gets no blend; a feed change on a straight line and a
/// 180° reversal are blended.
///
/// Beyond the paper:
///  - T_C starts from Eq. 17 (its angular form where the tool axis turns), less what a
///    joined chord (dense_stretch.h) used of the tolerance already.
///  - T_C is limited so that neighbouring blends never overlap and stay inside the path: a
///    move between two corners gives each half of its time, the first and last moves all of
///    theirs. Each corner therefore depends on its two moves only, so corners can be blended
///    on several threads with the same result.
///  - The tolerance is a guarantee: each blend's deviation from the commanded polyline is
///    measured by forward kinematics of its joint trajectory (tip distance to the two
///    segments, tool-axis angle to their arcs), and T_C shrinks until it holds (a
///    kToleranceNotMet note after 60 shrinks).

#include <algorithm>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "core/geometry/pose.h"
#include "core/motion/jerk_profile.h"
#include "core/motion/linear_move.h"
#include "core/robot/robot_model.h"

namespace cellpath::core {

struct MotionPlan;
struct PlanNote;
class BranchWalker;

/// Joint position [rad], velocity [rad/s] and acceleration [rad/s²].
struct JointState {
  Joints q = Joints::Zero(), v = Joints::Zero(), a = Joints::Zero();
};

/// One smoothed corner: the unblended trajectory on [t_start(), t_end()] (t_center ± T_C/2,
/// or from knot to knot in a dense curve, dense_curve.h) is replaced per joint by a 3-segment
/// constant-jerk profile.
struct CornerBlend {
  int waypoint = 0;              ///< index of the corner waypoint in the (cleaned) toolpath
  double t_center = 0;           ///< [s] time the unblended path reaches the corner
  double duration = 0;           ///< T_C = t_end() − t_start() [s]
  double begin = 0, finish = 0;  ///< [s] its start and end time
  double duration_eq17 = 0;      ///< T_C from Eq. 17 (tip and axis), before any limit [s]
  double estimate = 0;           ///< Eq. 16 deviation for the final T_C [m]
  double deviation = 0;          ///< measured max tip deviation from the polyline, by FK [m]
  double angular_deviation = 0;  ///< measured max tool-axis deviation [rad]
  double tolerance = 0;          ///< [m]
  double angular_tolerance = 0;  ///< [rad]
  bool within_tolerance = true;
  int shrink_steps = 0;  ///< how often T_C was shrunk below Eq. 17 to meet the tolerance
  /// Its ends' joint states: the unblended path's, or a smooth knot's (dense_curve.h).
  JointState start, end;
  bool knot_start = false, knot_end = false;  ///< which ends are smooth knots
  ThreeSegmentProfile<kDof> profile;
  double t_start() const { return begin; }
  double t_end() const { return finish; }
};

/// One end of a blend: a time on the unblended path and the joint state the blend meets
/// there (the path's own, or a smooth knot's).
struct BlendEnd {
  double time = 0;  ///< [s]
  JointState state;
  bool knot = false;
};

/// What a corner's blend starts from: the velocity change, Eq. 17's T_C (less the joined
/// chords' share of the tolerance) and the room its moves give.
struct CornerFrame {
  double dv = 0, dw = 0;                   ///< tip [m/s] and angular [rad/s] velocity change
  double duration_eq17 = 0;                ///< [s]
  double room_before = 0, room_after = 0;  ///< [s] of the moves before and after it
  double joined = 0, joined_angle = 0;     ///< [m], [rad] used by joined chords
  bool smooth = false;                     ///< no corner: the velocity does not change
  /// The longest blend centred on the corner that its moves give room for [s].
  double room() const { return 2.0 * std::min(room_before, room_after); }
  /// T_C before any shrinking for the tolerance: Eq. 17's within the room [s].
  double duration() const { return std::min(duration_eq17, room()); }
  /// Eq. 17's blend needs more than its room: squeezed between its neighbours.
  bool squeezed() const { return duration_eq17 >= room(); }
};

/// Blends the corners of a plan whose moves are walked. Reads the plan only: one blender
/// serves several threads at once.
class CornerBlender {
 public:
  /// `plan` and `walker` (for the unblended joint states) must outlive the blender; `source`
  /// names the toolpath in messages.
  CornerBlender(const MotionPlan& plan, const BranchWalker& walker, std::string_view source);

  /// Blends the corner at waypoint k (whole-path index; its moves k − 1 and k reachable)
  /// into *out; *made false for a corner that is smooth already. Notes (an unreachable pose
  /// the walk stepped over, a tolerance not met) go to *notes. InvalidArgumentError when the
  /// moves are too short to resolve the blend in time.
  absl::Status Blend(int k, CornerBlend* out, bool* made, std::vector<PlanNote>* notes) const;

  /// Corner k's frame (its moves k − 1 and k must be in the plan).
  CornerFrame Frame(int k) const;
  /// Corner k blended between two given ends, measured by FK (no shrinking): *out is within
  /// the tolerance when out->within_tolerance.
  void BlendBetween(int k, const CornerFrame& frame, const BlendEnd& start, const BlendEnd& end,
                    CornerBlend* out) const;
  /// The unblended joint state at time t in move k from the anchor at `anchor_waypoint`;
  /// false where the walk meets an unreachable pose.
  bool PathStateAt(int k, double t, int anchor_waypoint, JointState* state) const;
  const MotionPlan& plan() const { return plan_; }

  /// Worst tip distance [m] and tool-axis angle [rad] of `blend` from the two commanded
  /// segments and arcs around corner waypoint k, by FK: a scan, its largest maxima refined by
  /// golden section, plus a slope bound on what the last bracket may hide (an upper bound).
  void Measure(int k, const CornerBlend& blend, double* deviation, double* angular_deviation) const;

 private:
  const MotionPlan& plan_;
  const BranchWalker& walker_;
  std::string_view source_;
};

/// The chord from unit vector o to the nearest point of the move's tool-axis arc (the arc
/// O1 → O2 about the move's normal): 2·sin(angle/2), monotone in the angle of AngleToArc.
double ChordToArc(const Vector3& o, const LinearMove& m);

}  // namespace cellpath::core
