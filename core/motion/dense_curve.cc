#include "core/motion/dense_curve.h"

#include <algorithm>
#include <cmath>

#include "core/motion/planner.h"

namespace cellpath::core {

bool DenseCurve::Candidate(const CornerBlender& blender, int k, int move_count,
                           CornerFrame* frame_k, CornerFrame* frame_next) const {
  // Corners k and k + 1 both exist (knot k is in move k, between them).
  if (k < 1 || k + 1 > move_count - 1) return false;
  const MotionPlan& plan = blender.plan();
  for (int m = k - 1; m <= k + 1; ++m) {
    if (!plan.move(m).reachable) return false;
  }
  for (int w = k - 1; w <= k + 2; ++w) {
    if (!plan.waypoint(w).reachable) return false;
  }
  // The tool comes to rest at a stop: no curve through it.
  if (plan.waypoint(k).stop != StopKind::kNone || plan.waypoint(k + 1).stop != StopKind::kNone) {
    return false;
  }
  *frame_k = blender.Frame(k);
  *frame_next = blender.Frame(k + 1);
  return !frame_k->smooth && !frame_next->smooth && frame_k->squeezed() && frame_next->squeezed();
}

void DenseCurve::Decide(const CornerBlender& blender, int k, int move_count, CornerBlend* corner,
                        bool* made) {
  *made = false;
  const MotionPlan& plan = blender.plan();
  CornerFrame frame_k, frame_next;
  bool smooth = Candidate(blender, k, move_count, &frame_k, &frame_next);
  BlendEnd knot, start, end;
  CornerBlend blend_k, blend_next;
  if (smooth) {
    const double t_k = plan.waypoint(k).time, t_next = plan.waypoint(k + 1).time;
    const double mid_before = 0.5 * (plan.waypoint(k - 1).time + t_k);
    const double mid = 0.5 * (t_k + t_next);
    const double mid_after = 0.5 * (t_next + plan.waypoint(k + 2).time);
    JointState before, after;
    knot.time = mid;
    knot.knot = true;
    smooth = blender.PathStateAt(k, mid, k, &knot.state) &&
             blender.PathStateAt(k - 1, mid_before, k, &before) &&
             blender.PathStateAt(k + 1, mid_after, k + 1, &after);
    if (smooth) {
      // The curve's acceleration at the knot: the derivative at the knot of the parabola
      // through the joint velocities at the middles of the moves before, at and after it
      // (second order on uneven chords too).
      const double h_l = mid - mid_before, h_r = mid_after - mid;
      knot.state.a =
          ((knot.state.v - before.v) * (h_r / h_l) + (after.v - knot.state.v) * (h_l / h_r)) /
          (h_l + h_r);
      // Corner k from the knot before (or its own blend's start on the unblended path).
      if (previous_knot_) {
        start = previous_;
      } else {
        start.time = t_k - std::min(0.5 * frame_k.duration_eq17, frame_k.room_before);
        smooth = blender.PathStateAt(k - 1, start.time, k, &start.state);
      }
    }
    if (smooth) {
      // Corner k + 1 from the knot to its own blend's end on the unblended path.
      end.time = t_next + std::min(0.5 * frame_next.duration_eq17, frame_next.room_after);
      smooth = end.time > mid && start.time < mid &&
               blender.PathStateAt(k + 1, end.time, k + 1, &end.state);
    }
    if (smooth) {
      blender.BlendBetween(k, frame_k, start, knot, &blend_k);
      smooth = blend_k.within_tolerance;
    }
    if (smooth) {
      blender.BlendBetween(k + 1, frame_next, knot, end, &blend_next);
      smooth = blend_next.within_tolerance;
    }
  }
  if (smooth) {
    *corner = blend_k;
    *made = true;
    previous_knot_ = true;
    previous_ = knot;
    pending_ = blend_next;
    return;
  }
  if (previous_knot_) {
    // Corner k from the knot before to the unblended path, as checked when that knot was made.
    *corner = pending_;
    *made = true;
  }
  previous_knot_ = false;
}

}  // namespace cellpath::core
