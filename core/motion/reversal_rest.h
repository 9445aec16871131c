#pragma once
/// Rests at reversals, with the feed schedule only: a corner where the tip turns back (by more
/// than kRestTurnCosine says) and whose blend would hold the robot's limits only far below the
/// programmed feed becomes an exact stop (PlanWaypoint::stop = kExactStop, no blend), as a CNC
/// control stops at a reversal it cannot blend. A zig-zag's step-over link (a move shorter
/// than kRestLinkShare of the row's, between two corners that together turn back) counts as
/// one reversal: both its corners rest where their blends would crawl. Such a blend (a zig-zag's
/// row end: T_C of a few milliseconds, the joint velocity turned round within it) binds on jerk at
/// a quarter of the feed, and the schedule's slow-down then spans its whole window on each side,
/// traversed at that quarter: on a 10,000-move zig-zag, 0.5 s lost at each of 500 row ends. Coming
/// to rest instead costs the ramps, as at a programmed stop; the path is then the polyline itself
/// (deviation 0 at the corner). A corner that turns less keeps its blend however much it binds:
/// stopping there costs more than passing slowly (Table 3 at 400 mm/s), and so does a
/// reversal whose blend still runs at a third of the feed or more (Table 2a at 400 mm/s on
/// half the paper robot's limits: 1.00 s resting, 0.67 s blended), hence kRestBelowFeed.
///
/// The blend's feed is estimated before it is made, from the joint velocity change Δq' across
/// the corner and the blend's duration T (Eq. 17 within its room): the 3-segment profile's
/// jerk is about 4.5 Δq'/T² and its acceleration 1.5 Δq'/T, against the schedule's geometric
/// shares of each joint's limits (feed_limits.h). Each decision reads corner k's two moves
/// only: the same in a whole plan and in an incremental one.

#include "core/motion/corner_blend.h"

namespace cellpath::core {

/// Turns of more than this angle (the moves' directions more than 143° apart) may rest.
inline constexpr double kRestTurnCosine = -0.8;
/// A blend whose estimated feed is below this fraction of the programmed one rests instead.
inline constexpr double kRestBelowFeed = 0.35;

/// A move shorter than this fraction of the row's before it (or after it) is a step-over link.
inline constexpr double kRestLinkShare = 0.25;

enum class Rest {
  kNone,       ///< blended
  kReversal,   ///< the tip turns back at the corner
  kLinkStart,  ///< a short link starts here, and the move after it turns back
  kLinkEnd,    ///< the link that started at the rest before ends here
};

/// Whether corner k (moves k − 1 and k walked and reachable; move k + 1 in the plan if
/// k + 1 < move_count()) rests instead of being blended. `after_link_start`: corner k − 1
/// rested as a link's start (the decisions run in path order).
Rest RestAt(const CornerBlender& blender, int k, bool after_link_start);

}  // namespace cellpath::core
