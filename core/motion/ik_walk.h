#pragma once
/// The IK branch walk, the planner's second step: the path is followed with IK in sub-steps
/// (at most 2 mm of tip travel or 2° of rotation between two solutions), so each waypoint
/// gets the joint solution the unblended path passes through (PlanWaypoint::anchor). A joint
/// step above 10° between walk points, once subdivided, is a joint jump; a change of IK
/// branch is a configuration change; a pose without an IK solution within limits marks its
/// move unreachable. Each is a note, and the walk restarts after an unreachable stretch.
///
/// The start configuration is chosen by lookahead, not just nearest: of the IK solutions of
/// the first waypoint (and of the waypoint where tracking restarts after an unreachable
/// stretch), taken in order of joint-space distance to the reference (PlanContext::q_home at
/// the start, the last good configuration at a restart; equal distances in SolveAll's
/// order), each is followed with IK over the next 25 moves (or to the end of the path, if
/// nearer) and scored lexicographically: (1) moves followed before the first pose without an
/// IK solution within limits or the first joint jump (> 10° between walk points after
/// subdivision), more is better; (2) configuration changes along those moves, fewer is
/// better; (3) distance to the reference, nearer is better. The first candidate that follows
/// the whole lookahead with neither a jump nor a configuration change is taken at once, so a
/// path that is clean from the nearest solution keeps it. Deterministic; it allocates
/// nothing. Cost: at most (IK solutions, ≤ IkSolutions::kCapacity = 64, about 11 on the KR6
/// R900) × 25 move walks per start or restart, a constant per (re)start, independent of the
/// path's length (one start on a path with no unreachable pose). A jump or change that only
/// lies beyond the lookahead is not seen, and one that no start avoids is still reported.

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/common/interrupt.h"
#include "core/motion/linear_move.h"
#include "core/motion/planner.h"
#include "core/robot/ik_solver.h"

namespace cellpath::core {

/// Walks the anchors of a MotionPlan's waypoints as they are appended.
class BranchWalker {
 public:
  /// How many moves the choice of a start (or restart) configuration looks ahead: each IK
  /// solution of the start waypoint is walked over the next kLookaheadMoves moves (or to the
  /// end of the path, if nearer) and scored. 25 moves cover a whole short program and, on a
  /// dense CAM path, a stretch long enough for a wrist or A6 to run into its limit, while the
  /// cost stays a constant per start: at most IkSolutions::kCapacity candidates × 25 move
  /// walks.
  static constexpr int kLookaheadMoves = 25;

  /// `plan` (its context, moves and waypoints) and `interrupt` (may be null) must outlive the
  /// walker; the first start is chosen with q_home as the reference.
  BranchWalker(MotionPlan* plan, const Joints& q_home, const Interrupt* interrupt);

  /// Walks the path with IK over waypoints [walked(), last) (whole-path indices), setting
  /// their anchors and `reachable`, tracking the branch from the start configuration. A move
  /// whose walk fails is marked unreachable (LinearMove::reachable) with a note; tracking
  /// restarts at the next waypoint that has a solution. Needs the moves of each waypoint's
  /// lookahead (kLookaheadMoves, or to the end of the path). Notes go to plan->notes.
  /// DeadlineExceededError / CancelledError once the interrupt fires.
  absl::Status WalkAnchors(int last);
  /// Anchors [0, walked()) are walked.
  int walked() const { return walked_; }

  /// Joint state of the unblended trajectory at time t inside move k, following the branch
  /// from the anchor at waypoint `anchor_waypoint` (k or k + 1). False when the path from the
  /// anchor meets a pose without an IK solution within limits (at progress *u_failed) that
  /// the walk stepped over: the caller reports the move unreachable. Reads the plan only
  /// (safe on several threads at once).
  bool StateAt(int k, double t, int anchor_waypoint, JointState* state, double* u_failed) const;

  /// Why the walk of move k stopped: no IK solution at progress u.
  std::string UnreachableMessage(int k, double u) const;

 private:
  // What a walk along a move met besides the poses it solved.
  struct FollowReport {
    bool jump = false;              // a joint step above kMaxJointStep (after subdivision)
    int configuration_changes = 0;  // continuous IK branch changes
  };
  // How well the path can be followed from one start configuration.
  struct StartScore {
    int moves = 0;                  // moves followed before an unreachable pose or a jump
    int configuration_changes = 0;  // along those moves
  };

  bool Follow(int k, double u_from, const IkSolution& from, double u_to, IkSolution* to,
              std::vector<PlanNote>* notes, FollowReport* report = nullptr,
              double* u_failed = nullptr) const;
  bool SolveAt(const LinearMove& m, double u, const Joints& q_previous, IkSolution* solution) const;
  StartScore Lookahead(int i, const IkSolution& start, int horizon) const;
  bool ChooseStart(int i, const Joints& reference, IkSolution* solution) const;

  MotionPlan* plan_;
  const Interrupt* interrupt_;
  int walked_ = 0;    // anchors [0, walked_) walked
  Joints reference_;  // the last good configuration of the walk
};

}  // namespace cellpath::core
