#include "core/motion/corner_blend.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "absl/strings/str_format.h"
#include "core/motion/ik_walk.h"
#include "core/motion/planner.h"
#include "core/motion/planner_internal.h"

namespace cellpath::core {
namespace {

using planner_internal::Line;
using planner_internal::NoteMove;

constexpr double kDeg = std::numbers::pi / 180.0;
// The FK deviation scan of one blend: the error is a bump over the window whose shape does
// not depend on T_C, so a fixed number of scan points serves every blend; the largest local
// maxima (those within kRefineRatio of the worst) are then refined by golden section.
constexpr int kScanPoints = 16;
constexpr int kRefinedMaxima = 2;
constexpr double kRefineRatio = 0.5;
constexpr int kGoldenIterations = 14;
constexpr int kMaxShrinkSteps = 60;

}  // namespace

double ChordToArc(const Vector3& o, const LinearMove& m) {
  const Vector3 o1 = m.R1.col(2), o2 = m.R2.col(2);
  if (m.axis_angle <= 0.0) return (o - o1).norm();
  const Vector3 p = o - m.normal * m.normal.dot(o);
  const double p_norm = p.norm();
  if (p_norm < 1e-15) return std::sqrt(2.0);  // o is a pole of the circle
  const bool after_start = o1.cross(p).dot(m.normal) >= 0.0;
  const bool before_end =
      m.axis_angle >= std::numbers::pi - 1e-12 || p.cross(o2).dot(m.normal) >= 0.0;
  if (after_start && before_end) return (o - p / p_norm).norm();
  return std::min((o - o1).norm(), (o - o2).norm());
}

CornerBlender::CornerBlender(const MotionPlan& plan, const BranchWalker& walker,
                             std::string_view source)
    : plan_(plan), walker_(walker), source_(source) {}

void CornerBlender::Measure(int k, const CornerBlend& blend, double* deviation,
                            double* angular_deviation) const {
  const LinearMove& before = plan_.move(k - 1);
  const LinearMove& after = plan_.move(k);
  const RobotModel& robot = *plan_.context.robot;
  auto errors = [&](double t, double* d, double* e) {
    Joints q, v, a;
    blend.profile.Evaluate(t - blend.t_start(), &q, &v, &a);
    const Isometry3 X_BT = robot.ForwardKinematics(q) * plan_.context.X_FT;
    const Vector3 p = X_BT.translation();
    const Vector3 O = X_BT.linear().col(2);
    *d = std::min(DistanceToSegment(p, before.p1, before.p2),
                  DistanceToSegment(p, after.p1, after.p2));
    *e = std::min(ChordToArc(O, before), ChordToArc(O, after));
  };
  // Normalized error: the larger of the two ratios to their tolerances. The axis error is
  // searched as a chord (monotone in the angle, no trigonometry) and converted at the end.
  const double chord_tolerance = 2.0 * std::sin(0.5 * blend.angular_tolerance);
  const double t0 = blend.t_start(), T = blend.duration, h = T / kScanPoints;
  std::array<double, kScanPoints + 1> scores, d_scan, e_scan;
  *deviation = 0;
  *angular_deviation = 0;
  double slope_d = 0, slope_e = 0;  // Lipschitz estimates of d(t), e(t) [per s]
  for (int i = 0; i <= kScanPoints; ++i) {
    errors(t0 + h * i, &d_scan[i], &e_scan[i]);
    *deviation = std::max(*deviation, d_scan[i]);
    *angular_deviation = std::max(*angular_deviation, e_scan[i]);
    scores[i] = std::max(d_scan[i] / blend.tolerance, e_scan[i] / chord_tolerance);
    if (i > 0) {
      slope_d = std::max(slope_d, 2.0 * std::abs(d_scan[i] - d_scan[i - 1]) / h);
      slope_e = std::max(slope_e, 2.0 * std::abs(e_scan[i] - e_scan[i - 1]) / h);
    }
  }
  // Golden-section refinement around the largest local maxima of the scan (the error is
  // smooth in t but for kinks where the nearer segment changes, which golden section
  // also finds). What the last bracket may still hide is bounded by the slope estimate
  // times its half-width and added: the result is an upper bound of the maximum.
  std::array<int, kRefinedMaxima> peaks;
  int peak_count = 0;
  for (int i = 0; i <= kScanPoints; ++i) {
    const bool left = i == 0 || scores[i] >= scores[i - 1];
    const bool right = i == kScanPoints || scores[i] >= scores[i + 1];
    if (!left || !right) continue;
    if (peak_count < kRefinedMaxima) {
      peaks[peak_count++] = i;
    } else {
      int smallest = 0;
      for (int j = 1; j < kRefinedMaxima; ++j) {
        if (scores[peaks[j]] < scores[peaks[smallest]]) smallest = j;
      }
      if (scores[i] > scores[peaks[smallest]]) peaks[smallest] = i;
    }
  }
  const double g = (std::sqrt(5.0) - 1) / 2;
  double top = 0;
  for (int p = 0; p < peak_count; ++p) top = std::max(top, scores[peaks[p]]);
  for (int p = 0; p < peak_count; ++p) {
    const int worst = peaks[p];
    if (scores[worst] < kRefineRatio * top) continue;
    double best_d = d_scan[worst], best_e = e_scan[worst];
    auto score = [&](double t) {
      double d, e;
      errors(t, &d, &e);
      best_d = std::max(best_d, d);
      best_e = std::max(best_e, e);
      return std::max(d / blend.tolerance, e / chord_tolerance);
    };
    double lo = t0 + h * std::max(0, worst - 1);
    double hi = t0 + h * std::min(kScanPoints, worst + 1);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = score(x1), f2 = score(x2);
    for (int i = 0; i < kGoldenIterations; ++i) {
      if (f1 > f2) {
        hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = score(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = score(x2);
      }
    }
    *deviation = std::max(*deviation, best_d + slope_d * (hi - lo) / 2);
    *angular_deviation = std::max(*angular_deviation, best_e + slope_e * (hi - lo) / 2);
  }
  *angular_deviation = 2.0 * std::asin(std::min(1.0, 0.5 * *angular_deviation));
}

CornerFrame CornerBlender::Frame(int k) const {
  const LinearMove& before = plan_.move(k - 1);
  const LinearMove& after = plan_.move(k);
  const PlanWaypoint& w = plan_.waypoint(k);
  double tau, tau_dot, tau_ddot;
  plan_.feed.Evaluate(w.time, &tau, &tau_dot, &tau_ddot);
  // Velocities of the unblended path just before and after the corner (Eq. 16's F·t).
  Vector3 p;
  Matrix3 R;
  Twist V1, V2, A;
  before.Motion(1.0, tau_dot / before.duration, 0, &p, &R, &V1, &A);
  after.Motion(0.0, tau_dot / after.duration, 0, &p, &R, &V2, &A);
  CornerFrame frame;
  frame.dv = (V2.head<3>() - V1.head<3>()).norm();
  frame.dw = (V2.tail<3>() - V1.tail<3>()).norm();
  frame.smooth = frame.dv < 1e-12 && frame.dw < 1e-12;
  // A joined chord (dense_stretch.h) used part of the tolerance already: the blend
  // measures against the chords and gets the rest.
  frame.joined = std::max(before.joined_deviation, after.joined_deviation);
  frame.joined_angle = std::max(before.joined_angular_deviation, after.joined_angular_deviation);
  frame.duration_eq17 = std::min(
      CornerDurationForTolerance(frame.dv, plan_.options.tolerance - frame.joined),
      CornerDurationForTolerance(frame.dw, plan_.options.angular_tolerance - frame.joined_angle));
  // Room: a move between two corners gives each half of its time; the first and last
  // moves give all of theirs (the path's ends are inside the ramps, where speed is low).
  const int n_moves = plan_.move_count();
  frame.room_before = (w.time - plan_.waypoint(k - 1).time) * (k == 1 ? 1.0 : 0.5);
  frame.room_after = (plan_.waypoint(k + 1).time - w.time) * (k + 1 == n_moves ? 1.0 : 0.5);
  return frame;
}

bool CornerBlender::PathStateAt(int k, double t, int anchor_waypoint, JointState* state) const {
  double u_failed = 0;
  return walker_.StateAt(k, t, anchor_waypoint, state, &u_failed);
}

void CornerBlender::BlendBetween(int k, const CornerFrame& frame, const BlendEnd& start,
                                 const BlendEnd& end, CornerBlend* out) const {
  CornerBlend& blend = *out;
  blend = CornerBlend{};
  blend.waypoint = k;
  blend.t_center = plan_.waypoint(k).time;
  blend.tolerance = plan_.options.tolerance;
  blend.angular_tolerance = plan_.options.angular_tolerance;
  blend.duration_eq17 = frame.duration_eq17;
  blend.begin = start.time;
  blend.finish = end.time;
  blend.duration = end.time - start.time;
  blend.start = start.state;
  blend.end = end.state;
  blend.knot_start = start.knot;
  blend.knot_end = end.knot;
  AxisState<kDof> a{start.state.q, start.state.v, start.state.a};
  AxisState<kDof> b{end.state.q, end.state.v, end.state.a};
  blend.profile = ThreeSegmentProfile<kDof>(a, b, blend.duration);
  Measure(k, blend, &blend.deviation, &blend.angular_deviation);
  blend.deviation += frame.joined;
  blend.angular_deviation += frame.joined_angle;
  blend.within_tolerance =
      blend.deviation <= blend.tolerance && blend.angular_deviation <= blend.angular_tolerance;
  blend.estimate = MidCornerDeviation(frame.dv, blend.duration);
}

absl::Status CornerBlender::Blend(int k, CornerBlend* out, bool* made,
                                  std::vector<PlanNote>* notes) const {
  const PlanWaypoint& w = plan_.waypoint(k);
  const CornerFrame frame = Frame(k);
  if (frame.smooth) return absl::OkStatus();  // smooth already: no corner

  CornerBlend blend;
  blend.waypoint = k;
  blend.t_center = w.time;
  blend.tolerance = plan_.options.tolerance;
  blend.angular_tolerance = plan_.options.angular_tolerance;
  const double joined = frame.joined;
  const double joined_angle = frame.joined_angle;
  blend.duration_eq17 = frame.duration_eq17;
  double T_C = frame.duration();
  // Outline's check of the time resolution keeps T_C > 0 with distinct ends; a blend of no
  // duration would divide by zero.
  if (!(T_C > 0 && std::isfinite(T_C) && blend.t_center - 0.5 * T_C < blend.t_center &&
        blend.t_center + 0.5 * T_C > blend.t_center)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s: the corner at waypoint %d%s cannot be blended: its moves are too short to resolve "
        "in time (T_C = %g s at t = %g s)",
        source_, w.source_index, Line(w.source_line), T_C, w.time));
  }

  for (int iteration = 0;; ++iteration) {
    blend.duration = T_C;
    blend.begin = blend.t_center - 0.5 * T_C;
    blend.finish = blend.t_center + 0.5 * T_C;
    // An unreachable pose inside a move the walk passed (between two of its steps) is a
    // violation like any other: the move is noted unreachable, the corner left unblended
    // (the samples there are flagged unreachable), and the rest is planned.
    double u_failed = 0;
    if (!walker_.StateAt(k - 1, blend.t_start(), k, &blend.start, &u_failed)) {
      NoteMove(plan_, PlanNoteKind::kUnreachable, k - 1, u_failed,
               walker_.UnreachableMessage(k - 1, u_failed), notes);
      return absl::OkStatus();
    }
    if (!walker_.StateAt(k, blend.t_end(), k, &blend.end, &u_failed)) {
      NoteMove(plan_, PlanNoteKind::kUnreachable, k, u_failed,
               walker_.UnreachableMessage(k, u_failed), notes);
      return absl::OkStatus();
    }
    AxisState<kDof> start{blend.start.q, blend.start.v, blend.start.a};
    AxisState<kDof> end{blend.end.q, blend.end.v, blend.end.a};
    blend.profile = ThreeSegmentProfile<kDof>(start, end, T_C);
    Measure(k, blend, &blend.deviation, &blend.angular_deviation);
    // Against the original polyline: at most the chords' deviation more.
    blend.deviation += joined;
    blend.angular_deviation += joined_angle;
    const double ratio = std::max(blend.deviation / blend.tolerance,
                                  blend.angular_deviation / blend.angular_tolerance);
    if (ratio <= 1.0) break;
    if (iteration == kMaxShrinkSteps) {
      blend.within_tolerance = false;
      NoteMove(
          plan_, PlanNoteKind::kToleranceNotMet, k - 1, blend.deviation,
          absl::StrFormat("corner at waypoint %d cannot be blended within tolerance: deviation "
                          "%.4f mm, %.4f deg",
                          w.source_index, blend.deviation * 1e3, blend.angular_deviation / kDeg),
          notes);
      break;
    }
    // The deviation grows about linearly with T_C: aim a little inside the tolerance.
    T_C *= std::clamp(0.97 / ratio, 0.2, 0.97);
    ++blend.shrink_steps;
  }
  blend.estimate = MidCornerDeviation(frame.dv, blend.duration);
  *out = blend;
  *made = true;
  return absl::OkStatus();
}

}  // namespace cellpath::core
