#pragma once
/// Dense-curve smoothing, between dense-stretch joining (dense_stretch.h) and the corner
/// blends (corner_blend.h), with the feed schedule only. Where corners follow each other
/// closer than their blends need (each blend squeezed to the middle of its moves), the paper's
/// blends start and end at the unblended path's acceleration, near zero on a chord: each of
/// them ramps the acceleration a curve needs up and down again within half a chord, so a
/// dense curve (a helix in 0.1 mm chords) turns into a train of jerk spikes that the schedule
/// must slow down for. Here such a stretch becomes one C2 curve instead: at the middle of
/// each move between two squeezed corners sits a smooth knot, whose joint position and
/// velocity are the unblended path's there (on the chord, at its direction and feed) and
/// whose acceleration is the central difference of the joint velocities at the middles of
/// the moves before and after it (the curve's, not the chord's). Each corner is blended from
/// knot to knot by the same 3-segment constant-jerk profile, so its jerk is what the curve's
/// bending changes, not what each corner starts and stops.
///
/// The tolerance stays a guarantee, by FK as every blend's (CornerBlender::Measure): knot k
/// (in move k) is made smooth only if corner k, from knot k − 1 (as already decided) to knot
/// k, and corner k + 1, from knot k to the unblended path, are both within tolerance; corner
/// k + 1 then keeps that blend unless knot k + 1 is made smooth too. The knots are decided in
/// path order, each from the decision before it and the moves k − 1 … k + 1: the plan is the
/// same whatever steps an incremental planner takes. A knot's blends start or end exactly at
/// the knot with its state, so the joint trajectory stays C2 (continuous acceleration) and
/// the schedule's bounds (feed_limits.h) hold as for any blend. Isolated corners, stops,
/// unreachable moves and the paper's tables are not touched.

#include "core/motion/corner_blend.h"

namespace cellpath::core {

/// The knot decisions in path order: one per move between two corners.
class DenseCurve {
 public:
  /// Decides the knot in move k (k ≥ 1, after the knot in move k − 1) and makes corner k's
  /// blend when a knot touches it (*made true: *corner is final). *made false: corner k is
  /// blended the paper's way (CornerBlender::Blend). Needs moves k − 1 … k + 1 walked (moves
  /// up to k + 1 reachable for a knot). `blender` reads the plan only.
  void Decide(const CornerBlender& blender, int k, int move_count, CornerBlend* corner, bool* made);

 private:
  bool Candidate(const CornerBlender& blender, int k, int move_count, CornerFrame* frame_k,
                 CornerFrame* frame_next) const;

  bool previous_knot_ = false;  // the knot in move k − 1 is smooth
  BlendEnd previous_;           // its state
  CornerBlend pending_;         // corner k from it to the unblended path
};

}  // namespace cellpath::core
