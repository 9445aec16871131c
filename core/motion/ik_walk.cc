#include "core/motion/ik_walk.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/motion/planner_internal.h"

namespace cellpath::core {
namespace {

using planner_internal::Line;
using planner_internal::NoteMove;

constexpr double kDeg = std::numbers::pi / 180.0;
// Sub-step of the path walk that tracks the IK branch: at most this much tip travel or
// rotation between two IK solutions.
constexpr double kWalkStep = 2e-3;         // [m]
constexpr double kWalkAngle = 2.0 * kDeg;  // [rad]
// A joint step above this between two walk points is subdivided before it counts as a jump.
constexpr double kMaxJointStep = 10.0 * kDeg;

Isometry3 MakePose(const Vector3& p, const Matrix3& R) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

std::string ConfigurationName(const Configuration& c) {
  return absl::StrCat(c.shoulder >= 0 ? "front" : "back", "/", c.elbow >= 0 ? "up" : "down", "/",
                      c.wrist >= 0 ? "noflip" : "flip");
}

// Walk sub-steps a move needs so the IK branch is tracked.
int WalkSteps(const LinearMove& m) {
  const double steps = std::max(m.length / kWalkStep, m.rotation_angle / kWalkAngle);
  return std::max(1, static_cast<int>(std::ceil(steps)));
}

}  // namespace

BranchWalker::BranchWalker(MotionPlan* plan, const Joints& q_home, const Interrupt* interrupt)
    : plan_(plan), interrupt_(interrupt), reference_(q_home) {}

// IK along move `k` from progress u_from (solution `from`) to u_to, in sub-steps that track
// the branch. With `notes`, jumps and configuration changes become notes there; `report`
// (optional) counts them. Returns false at the first pose without an IK solution within
// limits (its progress in *u_failed, when given; *to untouched). Allocates nothing unless it
// records a note.
bool BranchWalker::Follow(int k, double u_from, const IkSolution& from, double u_to, IkSolution* to,
                          std::vector<PlanNote>* notes, FollowReport* report,
                          double* u_failed) const {
  const LinearMove& m = plan_->move(k);
  const int steps =
      std::max(1, static_cast<int>(std::ceil(std::abs(u_to - u_from) * WalkSteps(m))));
  IkSolution current = from;
  for (int i = 1; i <= steps; ++i) {
    const double u = u_from + (u_to - u_from) * i / steps;
    IkSolution next;
    if (!SolveAt(m, u, current.q, &next)) {
      if (u_failed != nullptr) *u_failed = u;
      return false;
    }
    // Subdivide a large joint step before calling it a jump.
    const double step = (next.q - current.q).cwiseAbs().maxCoeff();
    if (step > kMaxJointStep) {
      const double u_prev = u_from + (u_to - u_from) * (i - 1) / steps;
      IkSolution refined = current;
      bool ok = true;
      for (int j = 1; j <= 16 && ok; ++j) {
        IkSolution sub;
        ok = SolveAt(m, u_prev + (u - u_prev) * j / 16, refined.q, &sub);
        if (ok) refined = sub;
      }
      if (ok) next = refined;
      const double refined_step = (next.q - current.q).cwiseAbs().maxCoeff();
      if (refined_step > kMaxJointStep) {
        if (report != nullptr) report->jump = true;
        if (notes != nullptr) {
          NoteMove(
              *plan_, PlanNoteKind::kJointJump, k, refined_step,
              absl::StrFormat(
                  "joint jump of %.1f deg within move %d (near a singularity or a joint limit)",
                  refined_step / kDeg, k + 1),
              notes);
        }
      }
    }
    if (!(next.configuration == current.configuration)) {
      if (report != nullptr) ++report->configuration_changes;
      if (notes != nullptr) {
        NoteMove(
            *plan_, PlanNoteKind::kConfigurationChange, k, u,
            absl::StrCat("configuration changes from ", ConfigurationName(current.configuration),
                         " to ", ConfigurationName(next.configuration), " in move ", k + 1),
            notes);
      }
    }
    current = next;
  }
  *to = current;
  return true;
}

std::string BranchWalker::UnreachableMessage(int k, double u) const {
  const PlanWaypoint& w = plan_->waypoint(k + 1);
  return absl::StrFormat(
      "move %d to waypoint %d%s: pose at %.1f%% of the move has no IK solution within "
      "joint limits",
      k + 1, w.source_index, Line(w.source_line), 100.0 * u);
}

bool BranchWalker::SolveAt(const LinearMove& m, double u, const Joints& q_previous,
                           IkSolution* solution) const {
  Vector3 p;
  Matrix3 R;
  m.Pose(u, &p, &R);
  const Isometry3 X_BF = MakePose(p, R) * plan_->context.X_FT.inverse();
  return plan_->context.ik->SolveNearest(X_BF, q_previous, solution);
}

// Walks up to `horizon` moves from waypoint i in configuration `start` (recording nothing),
// stopping after the first move that meets an unreachable pose or a joint jump.
BranchWalker::StartScore BranchWalker::Lookahead(int i, const IkSolution& start,
                                                 int horizon) const {
  StartScore score;
  IkSolution current = start;
  for (int k = i; k < i + horizon; ++k) {
    FollowReport report;
    IkSolution next;
    if (!Follow(k, 0.0, current, 1.0, &next, /*notes=*/nullptr, &report) || report.jump) break;
    ++score.moves;
    score.configuration_changes += report.configuration_changes;
    current = next;
  }
  return score;
}

// The start (or restart) configuration at waypoint i, chosen by lookahead (ik_walk.h):
// the IK solutions of the waypoint in order of joint-space distance to
// `reference` (ties by SolveAll's order), each walked over the next kLookaheadMoves moves and
// scored lexicographically by (1) moves followed before the first unreachable pose or joint
// jump, more is better, (2) configuration changes along them, fewer is better, (3) distance.
// The first candidate that follows the whole lookahead with neither is taken at once.
// Returns false when the waypoint has no IK solution within limits.
bool BranchWalker::ChooseStart(int i, const Joints& reference, IkSolution* solution) const {
  const PlanContext& c = plan_->context;
  const PlanWaypoint& w = plan_->waypoint(i);
  IkSolutions solutions;
  c.ik->SolveAll(MakePose(w.p, w.R) * c.X_FT.inverse(), &solutions);
  if (solutions.count == 0) return false;
  std::array<std::pair<double, int>, IkSolutions::kCapacity> order;
  for (int j = 0; j < solutions.count; ++j) {
    // A NaN distance would break std::sort's ordering (and its bounds): it sorts last.
    const double d = (solutions.solutions[j].q - reference).squaredNorm();
    order[j] = {std::isnan(d) ? std::numeric_limits<double>::infinity() : d, j};
  }
  std::sort(order.begin(), order.begin() + solutions.count);
  const int horizon = std::min(kLookaheadMoves, plan_->move_count() - i);
  int best = order[0].second;
  StartScore best_score{-1, 0};
  for (int j = 0; j < solutions.count; ++j) {
    const int candidate = order[j].second;
    const StartScore score = Lookahead(i, solutions.solutions[candidate], horizon);
    if (score.moves > best_score.moves ||
        (score.moves == best_score.moves &&
         score.configuration_changes < best_score.configuration_changes)) {
      best = candidate;
      best_score = score;
    }
    if (score.moves == horizon && score.configuration_changes == 0) break;
  }
  *solution = solutions.solutions[best];
  return true;
}

absl::Status BranchWalker::WalkAnchors(int last) {
  MotionPlan& plan = *plan_;
  for (int i = walked_; i < last; ++i) {
    if (interrupt_ != nullptr) {
      if (absl::Status s = interrupt_->Check("planning"); !s.ok()) return s;
    }
    PlanWaypoint& w = plan.waypoints[static_cast<size_t>(i - plan.first_waypoint)];
    if (i > 0 && plan.waypoint(i - 1).reachable) {
      const int k = i - 1;
      double u_failed = 0;
      if (Follow(k, 0.0, plan.waypoint(k).anchor, 1.0, &w.anchor, &plan.notes, nullptr,
                 &u_failed)) {
        reference_ = w.anchor.q;
        walked_ = i + 1;
        continue;
      }
      plan.moves[static_cast<size_t>(k - plan.first_waypoint)].reachable = false;
      NoteMove(plan, PlanNoteKind::kUnreachable, k, 0.0, UnreachableMessage(k, u_failed),
               &plan.notes);
    } else if (i > 0) {
      plan.moves[static_cast<size_t>(i - 1 - plan.first_waypoint)].reachable = false;
    }
    w.reachable = ChooseStart(i, reference_, &w.anchor);
    if (w.reachable) {
      reference_ = w.anchor.q;
    } else {
      plan.notes.push_back({PlanNoteKind::kUnreachable, w.source_index, w.source_line,
                            i > 0 ? i - 1 : -1, 1.0,
                            absl::StrCat("waypoint ", w.source_index, Line(w.source_line),
                                         " has no IK solution within joint limits")});
    }
    walked_ = i + 1;
  }
  return absl::OkStatus();
}

bool BranchWalker::StateAt(int k, double t, int anchor_waypoint, JointState* state,
                           double* u_failed) const {
  double tau, tau_dot, tau_ddot;
  plan_->feed.Evaluate(t, &tau, &tau_dot, &tau_ddot);
  const LinearMove& m = plan_->move(k);
  const double u = std::clamp((tau - plan_->waypoint(k).tau) / m.duration, 0.0, 1.0);
  PathState path;
  m.Motion(u, tau_dot / m.duration, tau_ddot / m.duration, &path.p, &path.R, &path.V, &path.A);
  const double u_anchor = anchor_waypoint == k ? 0.0 : 1.0;
  IkSolution solution;
  if (!Follow(k, u_anchor, plan_->waypoint(anchor_waypoint).anchor, u, &solution,
              /*notes=*/nullptr, nullptr, u_failed)) {
    return false;
  }
  state->q = solution.q;
  JointDerivatives(plan_->context, path.V, path.A, state);
  return true;
}

}  // namespace cellpath::core
