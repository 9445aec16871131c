#pragma once
/// The limits the feed schedule (feed_schedule.h) must hold, read from a plan's nominal path:
/// the joint trajectory the plan follows at its programmed feeds (σ = 1), as a function of
/// the nominal time x. Along it the joints' derivatives q' = dq/dx, q'', q''' are bounded
/// stretch by stretch and turned into bounds on the warp σ = ẋ:
///   velocity      |q'|σ ≤ v_max
///   acceleration  |q''|σ² ≤ 0.75 a_max  and  |q'||σ̇| ≤ 0.25 a_max
///   jerk          |q'''|σ³ ≤ 0.6 j_max,  3|q''|σ|σ̇| ≤ 0.2 j_max  and  |q'||σ̈| ≤ 0.2 j_max
/// (σ ≤ 1), each joint, so their sums hold each limit whatever σ the schedule chooses within
/// the bounds. The ramps also keep the path's own limits (MotionOptions path and angular
/// acceleration and jerk, as the paper's S-curve does), and in a blend σ keeps the tip at or
/// below the faster of the two programmed feeds. At a stop (PlanWaypoint::stop) the schedule
/// comes to rest and holds for the dwell (FeedSchedule::AppendStop).
///
/// Blends are cubic in x (the 3-segment profile): their bounds are exact per third (q'''
/// constant, q'' linear, |q'| at the ends or where q'' = 0). Linear sections follow the IK
/// branch in steps of at most 2 mm or 2° of the move; a step's bounds come from q', q'' at
/// its ends (q''' as their difference), widened by the Taylor remainder, and a step where q''
/// changes much (near a singularity) is halved, up to 64 times finer.

#include <vector>

#include "core/motion/feed_schedule.h"
#include "core/motion/planner.h"

namespace cellpath::core {

/// The shares of each limit described above.
inline constexpr double kGeometricAccelerationShare = 0.75;
inline constexpr double kScheduleAccelerationShare = 0.25;
inline constexpr double kGeometricJerkShare = 0.6;
inline constexpr double kCrossJerkShare = 0.2;  // 3q''σσ̇
inline constexpr double kScheduleJerkShare = 0.2;

/// The window W of the schedule's moving average for a robot and options: long enough that
/// the jerk bound J·W/2 does not undercut the acceleration bound for the robot's joints and
/// the path's limits, within [10 ms, 250 ms].
double ScheduleWindow(const RobotModel& robot, const MotionOptions& options);

/// Appends a plan's limits to a schedule, from the path's start on, corner by corner.
class FeedLimitBuilder {
 public:
  FeedLimitBuilder() = default;
  explicit FeedLimitBuilder(const PlanContext& context, const MotionOptions& options);

  /// Appends the limits of the nominal path up to the end of corner `waypoint`'s blend (the
  /// waypoint itself where it has none), or to the path's end for its last waypoint. The
  /// plan must hold the moves and blends from where the last call stopped; its corners up
  /// to `waypoint` must be blended and its anchors walked.
  void AppendUntil(const MotionPlan& plan, int waypoint, FeedSchedule* schedule);
  /// The waypoint the last call reached (−1 before the first).
  int reached() const { return reached_; }

 private:
  struct PathPoint {
    double x = 0;
    Joints q, dq, ddq;
  };
  void AppendLinear(const MotionPlan& plan, int move, double x_end, const JointState* end_state,
                    FeedSchedule* schedule);
  void AppendBlend(const MotionPlan& plan, const CornerBlend& blend, FeedSchedule* schedule);
  void AppendStep(const MotionPlan& plan, const LinearMove& m, double x_move, const PathPoint& a,
                  const PathPoint& b, int depth, FeedSchedule* schedule);
  bool PointAt(const LinearMove& m, double x_move, double x, const Joints& q_near,
               PathPoint* point) const;
  void AppendBounds(double x_end, const Joints& q1, const Joints& q2, const Joints& q3,
                    double tip_speed, double angular_speed, double feed_cap,
                    FeedSchedule* schedule) const;

  PlanContext context_;
  MotionOptions options_;
  std::array<JointLimits, kDof> limits_{};
  int reached_ = -1;    // waypoint reached
  int next_blend_ = 0;  // global index of the next blend to read
  double x_ = 0;        // nominal time appended up to
  PathPoint last_;      // the path's state at x_ (where it has one)
  bool has_last_ = false;
};

}  // namespace cellpath::core
