#pragma once
/// The planner: a toolpath becomes a MotionPlan, analytic (no sampling yet; see sampler.h).
/// It sequences the steps of the pipeline, each in its own file:
///  1. waypoint_cleaning.h: the waypoints checked and placed in the base frame, repeated
///     poses dropped with a note; with the feed schedule, dense stretches joined into chords
///     (dense_stretch.h); the linear moves between them at the programmed feeds
///     (linear_move.h: Lerp/Slerp, one shared duration; a pure re-orientation runs at the
///     angular feed).
///  2. ik_walk.h: the IK branch walk, each waypoint's joint solution (its anchor) from a
///     start configuration chosen by lookahead; unreachable poses, joint jumps and
///     configuration changes become notes.
///  3. corner_blend.h: each corner blended in joint space (the paper's 3-segment
///     constant-jerk profile over T_C from Eq. 17), its deviation measured by FK and held
///     within the tolerance. With the feed schedule, first, in path order: reversal_rest.h,
///     reversals that would crawl through their blends become exact stops; dense_curve.h,
///     squeezed corners are blended knot to knot into one C2 curve where the tolerance
///     allows it (these corners then need the move after them walked too).
///  4. feed_limits.h, feed_schedule.h: the feed schedule, a look-ahead time warp of the
///     nominal path that holds every joint's velocity, acceleration and jerk limit, the
///     programmed feed as its ceiling; its slow-downs become kFeedReduced notes naming the
///     moves and lines. As programmed (MotionOptions::as_programmed), the paper's S-curve
///     ramps (feed_profile.h) instead.
///
/// Pass 1 cleans the whole toolpath and checks every pose and move, keeping nothing per
/// waypoint: the cleaned waypoint count and the feed profile, which is all that depends on
/// the whole path (its ramps on the fastest move, its length on the total time). Pass 2 runs
/// the steps a stretch at a time: it appends waypoints and moves, walks the anchors whose
/// lookahead is appended, blends the corners whose moves are walked and extends the schedule
/// to the last corner blended (the rests and knots are decided in path order first, the rest
/// of the corners in parallel). PlanToolpath's one stretch is the whole path; an
/// IncrementalPlanner's are 1,024 waypoints, made as far as its samples need, so a long
/// program is planned, sampled and streamed without its plan in memory. Each corner depends
/// on its two moves only, so the corners of a stretch are blended on
/// MotionOptions::planning_threads threads (ranges joined in order: the same plan, bit for
/// bit, on any number of threads).

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/interrupt.h"
#include "core/motion/corner_blend.h"
#include "core/motion/feed_profile.h"
#include "core/motion/feed_schedule.h"
#include "core/motion/jerk_profile.h"
#include "core/motion/linear_move.h"
#include "core/motion/motion_options.h"
#include "core/robot/ik_solver.h"
#include "core/toolpath/toolpath.h"

namespace cellpath::core {

/// The robot, its solver and the tool a plan is made for. All must outlive the plan.
struct PlanContext {
  const RobotModel* robot = nullptr;
  const IkSolver* ik = nullptr;
  Isometry3 X_FT = Isometry3::Identity();  ///< TCP on the flange
  /// The toolpath frame in the robot base frame (identity: poses are in the base frame).
  Isometry3 X_BP = Isometry3::Identity();
  /// The reference of the start configuration [rad]: of the IK solutions of the first pose,
  /// the nearest to q_home among those that follow the path ahead best (most moves before an
  /// unreachable pose or a joint jump, then fewest configuration changes; see ik_walk.h),
  /// which is the nearest one whenever that one follows the lookahead cleanly.
  Joints q_home = Joints::Zero();
};

/// What a note is about.
enum class PlanNoteKind {
  kDroppedPose,          ///< a waypoint repeating the previous pose was dropped
  kUnreachable,          ///< part of a move (or a waypoint) has no IK solution within limits
  kConfigurationChange,  ///< the IK branch changes along a move (continuously)
  kJointJump,            ///< a joint jumps along a move (a discontinuous branch change)
  kToleranceNotMet,      ///< a corner could not be blended within tolerance
  /// The feed schedule slowed a stretch down to hold a limit (value: the fraction of the
  /// programmed feed where the limit binds; slowdown and last_move say where, why and what it
  /// cost), or feed
  /// adaptation lowered a move's feed (value: the feed reached).
  kFeedReduced,
  /// What the program's reader told (Toolpath::notes: a tool change, a stop, a code read as
  /// doing nothing); value 1 for a warning, 0 for information.
  kProgram,
};

/// Something the planner found that the user must know. Violations are results, not
/// errors: the rest of the program is still planned where it can be.
struct PlanNote {
  PlanNote() = default;
  PlanNote(PlanNoteKind kind_, int waypoint_, int source_line_, int move_, double value_,
           std::string message_)
      : kind(kind_),
        waypoint(waypoint_),
        source_line(source_line_),
        move(move_),
        value(value_),
        message(std::move(message_)) {}
  PlanNoteKind kind = PlanNoteKind::kDroppedPose;
  int waypoint = 0;  ///< index in the input toolpath (the move's target)
  int source_line = 0;
  int move = -1;     ///< index into MotionPlan::moves, −1 when about a waypoint only
  double value = 0;  ///< jump [rad], deviation [m], or the unreachable move fraction
  std::string message;
  /// kFeedReduced by the schedule: the stretch (moves `move` … `last_move`).
  FeedSlowdown slowdown;
  int last_move = -1;
};

/// Notes in toolpath order: by PlanNote::waypoint, stably. At one waypoint the walk's notes
/// come before the corner's whatever the planning steps, so an IncrementalPlanner's notes
/// and PlanToolpath's are the same list in this order.
std::vector<PlanNote> InToolpathOrder(std::vector<PlanNote> notes);

/// A waypoint of the cleaned toolpath, in the robot base frame.
struct PlanWaypoint {
  Vector3 p;
  Matrix3 R;
  int source_line = 0;
  int source_index = 0;  ///< index in the input toolpath
  double tau = 0;        ///< nominal time [s]
  double time = 0;       ///< real time of the unblended path [s]
  /// The joint solution the path follows here (unblended); at the first waypoint and where
  /// tracking restarts, the start configuration chosen by lookahead (see ik_walk.h).
  IkSolution anchor;
  bool reachable = true;  ///< false: no IK solution within limits here (anchor unset)
  /// Dense-stretch smoothing: waypoints the move to this one replaces, and how far their
  /// tips [m] and tool axes [rad] are from it at most (core/motion/dense_stretch.h).
  int joined = 0;
  double joined_deviation = 0, joined_angular_deviation = 0;
  /// The tool comes to rest here (no corner blend) and stays `dwell` seconds
  /// (Waypoint::stop, with the dwells of the repeated poses dropped after it added up).
  StopKind stop = StopKind::kNone;
  double dwell = 0;  ///< [s]
};

/// Cartesian state of the unblended path at one instant (base frame).
struct PathState {
  Vector3 p;
  Matrix3 R;
  Twist V, A;    ///< TCP twist (ṗ, ω) and its derivative
  int move = 0;  ///< index into MotionPlan::moves
  double u = 0;  ///< progress in that move
};

/// A plan, whole (PlanToolpath: every waypoint, move and blend) or the stretch an
/// IncrementalPlanner keeps. Indices are the whole path's: waypoints[j] is cleaned waypoint
/// first_waypoint + j, moves[j] is move first_waypoint + j (waypoint i → i + 1), blends[j] is
/// blend first_blend + j; the accessors take those indices.
struct MotionPlan {
  PlanContext context;
  MotionOptions options;
  std::vector<PlanWaypoint> waypoints;  ///< cleaned; moves[j] goes waypoints[j] → [j + 1]
  std::vector<LinearMove> moves;
  /// The nominal timeline of the path (waypoint and blend times are in it). As programmed
  /// (MotionOptions::as_programmed): the paper's S-curve ramps, real time itself. Else the
  /// identity (τ = x, the programmed feed everywhere), which `schedule` warps into real time.
  FeedProfile feed;
  /// The feed schedule from real time t to the nominal time x (unused as programmed). An
  /// IncrementalPlanner's holds the stretch its samples still need.
  FeedSchedule schedule;
  bool scheduled = false;           ///< !options.as_programmed
  std::vector<CornerBlend> blends;  ///< sorted by time, disjoint
  /// PlanToolpath: dropped poses, then the walk's notes, then the corners'; an
  /// IncrementalPlanner appends each step's in that order.
  std::vector<PlanNote> notes;
  int first_waypoint = 0;  ///< index of waypoints[0] and moves[0] in the whole path
  int first_blend = 0;     ///< index of blends[0] among the whole path's blends
  int waypoint_count = 0;  ///< cleaned waypoints of the whole path
  int dropped_poses = 0;   ///< input poses dropped as repeats of the one before (pass 1)
  double dwell = 0;        ///< the dwells' total over the whole path [s] (pass 1)
  int move_count() const { return waypoint_count - 1; }
  /// Real duration [s]: +∞ while an IncrementalPlanner's schedule is not finished.
  double duration() const { return scheduled ? schedule.duration() : feed.duration(); }
  /// The duration at the programmed feeds, without ramps or slow-downs (the nominal time of
  /// the whole path) [s]: the moves' time, not the dwells'.
  double nominal_duration() const { return feed.nominal_duration(); }
  /// The programmed cycle time: nominal_duration() plus the dwells [s], a lower bound of
  /// duration() that pass 1 already knows.
  double programmed_duration() const { return feed.nominal_duration() + dwell; }
  /// The real duration as far as pass 1 knows it: duration() as programmed, else a lower
  /// bound (programmed_duration() plus the schedule's window).
  double duration_lower_bound() const {
    return scheduled ? programmed_duration() + schedule.window() : feed.duration();
  }

  /// The nominal time x at real time t and its derivatives ẋ, ẍ, x⃛ (x = t, 1, 0, 0 as
  /// programmed). t must be covered by the plan.
  void DomainTime(double t, double* x, double* x_dot, double* x_ddot,
                  double* x_dddot = nullptr) const {
    if (!scheduled) {
      *x = t;
      *x_dot = 1.0;
      *x_ddot = 0.0;
      if (x_dddot != nullptr) *x_dddot = 0.0;
      return;
    }
    schedule.Evaluate(t, x, x_dot, x_ddot, x_dddot);
  }

  const PlanWaypoint& waypoint(int i) const {
    return waypoints[static_cast<size_t>(i - first_waypoint)];
  }
  const LinearMove& move(int k) const { return moves[static_cast<size_t>(k - first_waypoint)]; }
  const CornerBlend& blend(int b) const { return blends[static_cast<size_t>(b - first_blend)]; }

  /// The unblended Cartesian path at real time t (within the moves kept). `move_hint` (a
  /// move index) speeds up monotone calls; PathState::move is the whole path's index.
  void EvaluatePath(double t, int* move_hint, PathState* state) const;
  /// The same at nominal time x with ẋ, ẍ given (DomainTime).
  void EvaluatePathAt(double x, double x_dot, double x_ddot, int* move_hint,
                      PathState* state) const;
  /// A blend's joint state at real time t (its nominal time x, ẋ, ẍ, x⃛ from DomainTime):
  /// q, q̇ = q'ẋ, q̈ = q''ẋ² + q'ẍ and, when `jerk` is given, q⃛ = q'''ẋ³ + 3q''ẋẍ + q'x⃛.
  void BlendStateAt(const CornerBlend& blend, double x, double x_dot, double x_ddot, double x_dddot,
                    JointState* state, Joints* jerk = nullptr) const;
};

/// Plans a toolpath. Errors: InvalidArgumentError for bad options, non-finite poses or fewer
/// than two distinct poses (naming the value and the line). Poses without an IK solution
/// within limits are not errors: their moves are marked unreachable (LinearMove::reachable,
/// a kUnreachable note with the line) and the rest is planned; tracking restarts after such
/// a stretch in a configuration chosen by lookahead from the last good one. `interrupt` (may
/// be null) is checked between waypoints and corners: DeadlineExceededError / CancelledError
/// once it fires.
absl::StatusOr<MotionPlan> PlanToolpath(const PlanContext& context, const Toolpath& toolpath,
                                        const MotionOptions& options,
                                        const Interrupt* interrupt = nullptr);

/// PlanToolpath made stretch by stretch, for a job that samples and streams a long program
/// without holding its plan. Create runs pass 1 over the whole toolpath: every error
/// PlanToolpath returns for bad options, poses or moves, the cleaned waypoint count and the
/// feed profile (its ramps depend on the whole path's fastest move and length). PlanUntil(t)
/// then appends waypoints and moves, walks the anchors that have their lookahead and blends
/// the corners whose moves are walked, a step (1,024 waypoints) at a time, until samples
/// before t are final; Release(t) drops what no sample at t or later needs. Each waypoint,
/// anchor, blend and note is computed from exactly what PlanToolpath computes it from, so
/// the stretch kept is the whole plan's, bit for bit (the notes come step by step). Memory:
/// the steps kept, not the path. The toolpath must outlive the planner.
class IncrementalPlanner {
 public:
  /// Pass 1. Errors as PlanToolpath's.
  static absl::StatusOr<std::unique_ptr<IncrementalPlanner>> Create(
      const PlanContext& context, const Toolpath& toolpath, const MotionOptions& options,
      const Interrupt* interrupt = nullptr);
  ~IncrementalPlanner();
  IncrementalPlanner(const IncrementalPlanner&) = delete;
  IncrementalPlanner& operator=(const IncrementalPlanner&) = delete;

  /// The stretch kept: waypoints, moves and blends from the first a sample at the last
  /// Release time needs to a step ahead of covered(); the feed profile and counts of the
  /// whole path; every note so far.
  const MotionPlan& plan() const;
  /// Plans until covered() > t or the path is planned to its end. Errors as PlanToolpath's
  /// (DeadlineExceededError / CancelledError once the interrupt fires).
  absl::Status PlanUntil(double t);
  /// Samples (and sweeps between samples) at times before this are final [s]; +∞ once the
  /// whole path is planned.
  double covered() const;
  /// Drops what no sample at t or later needs (never what planning still needs).
  void Release(double t);
  /// Blends made so far: plan().blends holds those from plan().first_blend.
  int blends_made() const;

 private:
  IncrementalPlanner();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// q̇ = J⁻¹V and q̈ = J⁻¹(A − J̇q̇) at state->q for the TCP twist V and its derivative A
/// (base frame); optionally the TCP pose by FK. Returns false when J is numerically
/// singular and a damped least-squares solve was used instead.
bool JointDerivatives(const PlanContext& context, const Twist& V, const Twist& A, JointState* state,
                      Isometry3* X_BT = nullptr);

/// The joint state that realizes a Cartesian TCP state: IK nearest to q_previous (seeded at
/// q_seed), q̇ = J⁻¹V, q̈ = J⁻¹(A − J̇q̇). Returns false when no IK solution exists.
/// `singular` (optional) is set when J is (numerically) singular and a damped solve was used;
/// `X_BT_fk` (optional) receives the TCP pose by FK of the solution (computed anyway).
bool JointStateFromPath(const PlanContext& context, const Isometry3& X_BT, const Twist& V,
                        const Twist& A, const Joints& q_previous, const Joints& q_seed,
                        JointState* state, Configuration* configuration, bool* singular = nullptr,
                        Isometry3* X_BT_fk = nullptr);

}  // namespace cellpath::core
