#include "core/motion/reversal_rest.h"

#include <algorithm>
#include <cmath>

#include "core/motion/feed_limits.h"
#include "core/motion/planner.h"

namespace cellpath::core {
namespace {

Vector3 Direction(const LinearMove& m) { return m.p2 - m.p1; }

bool TurnsBack(const Vector3& in, const Vector3& out) {
  return in.dot(out) < kRestTurnCosine * in.norm() * out.norm();
}

// The feed at which corner k's blend would hold the joint limits, as a fraction of the
// programmed one (estimated, see the header).
double BlendFeed(const CornerBlender& blender, int k) {
  const MotionPlan& plan = blender.plan();
  const CornerFrame frame = blender.Frame(k);
  const double T = frame.duration();
  if (!(T > 0)) return 1.0;
  const double t = plan.waypoint(k).time;
  JointState in, out;
  if (!blender.PathStateAt(k - 1, t, k, &in) || !blender.PathStateAt(k, t, k, &out)) return 1.0;
  double feed = 1.0;
  for (int j = 0; j < kDof; ++j) {
    const double change = std::abs(out.v[j] - in.v[j]);
    if (!(change > 0)) continue;
    const JointLimits& limits = plan.context.robot->joints()[j].limits;
    feed = std::min(feed, std::cbrt(kGeometricJerkShare * limits.jerk * T * T / (4.5 * change)));
    feed = std::min(
        feed, std::sqrt(kGeometricAccelerationShare * limits.acceleration * T / (1.5 * change)));
  }
  return feed;
}

}  // namespace

Rest RestAt(const CornerBlender& blender, int k, bool after_link_start) {
  const MotionPlan& plan = blender.plan();
  const LinearMove& before = plan.move(k - 1);
  const LinearMove& after = plan.move(k);
  if (!before.reachable || !after.reachable || !(before.length > 0 && after.length > 0)) {
    return Rest::kNone;
  }
  Rest rest = Rest::kNone;
  if (TurnsBack(Direction(before), Direction(after))) {
    rest = Rest::kReversal;
  } else if (after_link_start && before.length < kRestLinkShare * after.length) {
    rest = Rest::kLinkEnd;
  } else if (after.length < kRestLinkShare * before.length && k + 1 < plan.move_count()) {
    const LinearMove& next = plan.move(k + 1);
    if (next.reachable && TurnsBack(Direction(before), Direction(next))) rest = Rest::kLinkStart;
  }
  if (rest == Rest::kNone || BlendFeed(blender, k) >= kRestBelowFeed) return Rest::kNone;
  return rest;
}

}  // namespace cellpath::core
