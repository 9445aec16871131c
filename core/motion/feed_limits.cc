#include "core/motion/feed_limits.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cellpath::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = 3.14159265358979323846 / 180.0;
// Steps of the linear sections: at most this much tip travel or rotation of the move.
constexpr double kStep = 2e-3;           // [m]
constexpr double kStepAngle = 2 * kDeg;  // [rad]
// A step whose bounds the Taylor remainder widens by more than this fraction is halved, at
// most kMaxDepth times.
constexpr double kRefineFraction = 0.25;
constexpr int kMaxDepth = 6;
// q''' of a linear step is the difference of q'' at its ends: widened by this factor.
constexpr double kJerkMargin = 1.5;
// A blend's tip speed is evaluated at kTipSpeedPoints + 1 points of each third.
constexpr int kTipSpeedPoints = 4;
constexpr double kTipSpeedMargin = 1.002;

}  // namespace

double ScheduleWindow(const RobotModel& robot, const MotionOptions& options) {
  // The moving average's jerk bound 2A/W undercuts A by half where W = A/J: a ramp then
  // takes 2/A + A/J, as long as the S-curve with both limits (1/A + A/J) plus 1/A, and the
  // window (the reach of the erosion) stays short. W = A/J for the largest pair of bounds.
  double W = options.path_acceleration / options.path_jerk;
  W = std::max(W, options.angular_acceleration / options.angular_jerk);
  for (const ChainJoint& j : robot.joints()) {
    const double a = kScheduleAccelerationShare * j.limits.acceleration;
    const double J = kScheduleJerkShare * j.limits.jerk;
    if (a > 0 && J > 0) W = std::max(W, a / J);
  }
  if (!std::isfinite(W)) W = 0.25;
  return std::clamp(W, 0.01, 0.25);
}

FeedLimitBuilder::FeedLimitBuilder(const PlanContext& context, const MotionOptions& options)
    : context_(context), options_(options) {
  for (int j = 0; j < kDof; ++j) limits_[j] = context.robot->joints()[j].limits;
}

void FeedLimitBuilder::AppendBounds(double x_end, const Joints& q1, const Joints& q2,
                                    const Joints& q3, double tip_speed, double angular_speed,
                                    double feed_cap, FeedSchedule* schedule) const {
  FeedLimit l;
  l.x_end = x_end;
  l.cap = 1.0;
  double acceleration = kInf, jerk = kInf;
  const auto bind = [&](double cap, FeedBinding binding, int joint) {
    if (cap < l.cap) {
      l.cap = cap;
      l.binding = binding;
      l.joint = joint;
    }
  };
  for (int j = 0; j < kDof; ++j) {
    const JointLimits& lim = limits_[j];
    if (q1[j] > 0) {
      bind(lim.velocity / q1[j], FeedBinding::kVelocity, j);
      acceleration = std::min(acceleration, kScheduleAccelerationShare * lim.acceleration / q1[j]);
      jerk = std::min(jerk, kScheduleJerkShare * lim.jerk / q1[j]);
    }
    if (q2[j] > 0) {
      bind(std::sqrt(kGeometricAccelerationShare * lim.acceleration / q2[j]),
           FeedBinding::kAcceleration, j);
    }
    if (q3[j] > 0) bind(std::cbrt(kGeometricJerkShare * lim.jerk / q3[j]), FeedBinding::kJerk, j);
  }
  bind(feed_cap, FeedBinding::kFeed, -1);
  // 3|q''|σ|σ̇| with σ ≤ cap here (the schedule keeps σ ≤ the eroded cap ≤ cap).
  for (int j = 0; j < kDof; ++j) {
    if (q2[j] > 0) {
      acceleration =
          std::min(acceleration, kCrossJerkShare * limits_[j].jerk / (3.0 * q2[j] * l.cap));
    }
  }
  if (tip_speed > 0) {
    acceleration = std::min(acceleration, options_.path_acceleration / tip_speed);
    jerk = std::min(jerk, options_.path_jerk / tip_speed);
  }
  if (angular_speed > 0) {
    acceleration = std::min(acceleration, options_.angular_acceleration / angular_speed);
    jerk = std::min(jerk, options_.angular_jerk / angular_speed);
  }
  l.acceleration = acceleration;
  l.jerk = jerk;
  // NaN (a degenerate Jacobian) must not pass as "no limit".
  if (std::isnan(l.cap)) l.cap = 0;
  schedule->Append(l);
}

bool FeedLimitBuilder::PointAt(const LinearMove& m, double x_move, double x, const Joints& q_near,
                               PathPoint* point) const {
  const double u = std::clamp((x - x_move) / m.duration, 0.0, 1.0);
  Vector3 p;
  Matrix3 R;
  Twist V, A;
  m.Motion(u, 1.0 / m.duration, 0.0, &p, &R, &V, &A);
  Isometry3 X_BT = Isometry3::Identity();
  X_BT.linear() = R;
  X_BT.translation() = p;
  IkSolution solution;
  if (!context_.ik->SolveNearest(X_BT * context_.X_FT.inverse(), q_near, &solution)) return false;
  JointState state;
  state.q = solution.q;
  JointDerivatives(context_, V, A, &state);
  point->x = x;
  point->q = state.q;
  point->dq = state.v;
  point->ddq = state.a;
  return true;
}

void FeedLimitBuilder::AppendStep(const MotionPlan& plan, const LinearMove& m, double x_move,
                                  const PathPoint& a, const PathPoint& b, int depth,
                                  FeedSchedule* schedule) {
  const double h = b.x - a.x;
  if (!(h > 0)) return;
  Joints q1, q2, q3;
  double widening = 0;
  for (int j = 0; j < kDof; ++j) {
    q3[j] = kJerkMargin * std::abs(b.ddq[j] - a.ddq[j]) / h;
    const double base2 = std::max(std::abs(a.ddq[j]), std::abs(b.ddq[j]));
    const double base1 = std::max(std::abs(a.dq[j]), std::abs(b.dq[j]));
    const double w2 = 0.25 * h * q3[j], w1 = 0.125 * h * h * q3[j];
    q2[j] = base2 + w2;
    q1[j] = base1 + w1;
    if (base2 > 0) widening = std::max(widening, w2 / base2);
    if (base1 > 0) widening = std::max(widening, w1 / base1);
  }
  if (depth < kMaxDepth && widening > kRefineFraction) {
    PathPoint mid;
    if (PointAt(m, x_move, a.x + 0.5 * h, a.q, &mid) && (mid.q - a.q).cwiseAbs().maxCoeff() < 0.5) {
      AppendStep(plan, m, x_move, a, mid, depth + 1, schedule);
      AppendStep(plan, m, x_move, mid, b, depth + 1, schedule);
      return;
    }
  }
  AppendBounds(b.x, q1, q2, q3, m.length / m.duration, m.rotation_angle / m.duration, 1.0,
               schedule);
}

void FeedLimitBuilder::AppendLinear(const MotionPlan& plan, int move, double x_end,
                                    const JointState* end_state, FeedSchedule* schedule) {
  if (!(x_end > x_)) return;
  const LinearMove& m = plan.move(move);
  const PlanWaypoint& start = plan.waypoint(move);
  const double x_move = start.time;
  const double tip = m.length / m.duration, angular = m.rotation_angle / m.duration;
  const Joints zero = Joints::Zero();
  const auto unconstrained = [&](double x) {
    AppendBounds(x, zero, zero, zero, tip, angular, 1.0, schedule);
  };
  if (!m.reachable || !start.reachable) {
    // Held in place by the sampler (unreachable): only the path's own limits.
    unconstrained(x_end);
    x_ = x_end;
    has_last_ = false;
    return;
  }
  PathPoint a;
  if (has_last_) {
    a = last_;
  } else if (!PointAt(m, x_move, x_, start.anchor.q, &a)) {
    unconstrained(x_end);
    x_ = x_end;
    has_last_ = false;
    return;
  }
  const double fraction = (x_end - x_) / m.duration;
  const double steps_per_move = std::max(m.length / kStep, m.rotation_angle / kStepAngle);
  const int steps = std::max(1, static_cast<int>(std::ceil(fraction * steps_per_move)));
  for (int i = 1; i <= steps; ++i) {
    PathPoint b;
    const double x = i == steps ? x_end : x_ + (x_end - x_) * i / steps;
    bool ok;
    if (i == steps && end_state != nullptr) {
      b.x = x_end;
      b.q = end_state->q;
      b.dq = end_state->v;
      b.ddq = end_state->a;
      ok = true;
    } else {
      ok = PointAt(m, x_move, x, a.q, &b);
    }
    if (!ok) {
      // The walk passed this pose; a pose without a solution between its steps is noted by
      // the planner and held by the sampler: the rest of the section is unconstrained.
      unconstrained(x_end);
      x_ = x_end;
      has_last_ = false;
      return;
    }
    AppendStep(plan, m, x_move, a, b, 0, schedule);
    a = b;
  }
  x_ = x_end;
  last_ = a;
  has_last_ = true;
}

void FeedLimitBuilder::AppendBlend(const MotionPlan& plan, const CornerBlend& blend,
                                   FeedSchedule* schedule) {
  const LinearMove& before = plan.move(blend.waypoint - 1);
  const LinearMove& after = plan.move(blend.waypoint);
  const double tip = std::max(before.length / before.duration, after.length / after.duration);
  const double angular =
      std::max(before.rotation_angle / before.duration, after.rotation_angle / after.duration);
  const double feed = std::max(before.feed, after.feed);
  const RobotModel& robot = *context_.robot;
  const double third = blend.duration / 3.0;
  Joints q, v0, a0, jerk, v1, a1, unused;
  for (int i = 0; i < 3; ++i) {
    blend.profile.Evaluate(third * i, &q, &v0, &a0, &jerk);
    // The state at the third's end, from its own cubic (the next third's jerk is not this).
    Joints q_end;
    blend.profile.Evaluate(i == 2 ? blend.duration : third * (i + 1), &q_end, &v1, &a1, &unused);
    if (i < 2) {
      // Evaluate at a boundary picks the next third; its start state is this third's end.
      v1 = v0 + a0 * third + jerk * (0.5 * third * third);
      a1 = a0 + jerk * third;
    }
    Joints b1, b2, b3;
    for (int j = 0; j < kDof; ++j) {
      double peak = std::max(std::abs(v0[j]), std::abs(v1[j]));
      if (jerk[j] != 0) {
        const double h = -a0[j] / jerk[j];
        if (h > 0 && h < third) {
          peak = std::max(peak, std::abs(v0[j] + a0[j] * h + 0.5 * jerk[j] * h * h));
        }
      }
      b1[j] = peak;
      b2[j] = std::max(std::abs(a0[j]), std::abs(a1[j]));
      b3[j] = std::abs(jerk[j]);
    }
    // The tip's speed at the third's ends and middle against the faster programmed feed,
    // with a margin for what lies between (the speed is smooth over a third).
    double feed_cap = 1.0;
    if (feed > 0 && tip > 0) {
      // The speed at kTipSpeedPoints + 1 even points, its largest value plus what a peak
      // between two of them may hide: h²/8 of the speed's second derivative, estimated (with
      // a factor 2) from the second differences; and a margin.
      std::array<double, kTipSpeedPoints + 1> s{};
      double speed = 0, bend = 0;
      for (int m = 0; m <= kTipSpeedPoints; ++m) {
        Joints q_m = q, v_m = v0, a_m;
        if (m == kTipSpeedPoints) {
          q_m = q_end;
          v_m = v1;
        } else if (m > 0) {
          blend.profile.Evaluate(third * (i + static_cast<double>(m) / kTipSpeedPoints), &q_m, &v_m,
                                 &a_m);
        }
        const Jacobian J = robot.TcpJacobian(q_m, context_.X_FT);
        s[m] = (J.topRows<3>() * v_m).norm();
        speed = std::max(speed, s[m]);
        if (m > 1) bend = std::max(bend, std::abs(s[m] - 2.0 * s[m - 1] + s[m - 2]));
      }
      speed = (speed + 0.25 * bend) * kTipSpeedMargin;
      if (speed > feed) feed_cap = feed / speed;
    }
    const double x = i == 2 ? blend.t_end() : blend.t_start() + third * (i + 1);
    AppendBounds(x, b1, b2, b3, tip, angular, feed_cap, schedule);
  }
  x_ = blend.t_end();
  last_.x = x_;
  last_.q = blend.end.q;
  last_.dq = blend.end.v;
  last_.ddq = blend.end.a;
  has_last_ = true;
}

void FeedLimitBuilder::AppendUntil(const MotionPlan& plan, int waypoint, FeedSchedule* schedule) {
  const int n = plan.waypoint_count;
  const int made = plan.first_blend + static_cast<int>(plan.blends.size());
  for (int k = reached_ + 1; k <= waypoint && k < n; ++k) {
    if (k == 0) {
      x_ = 0;
      has_last_ = false;
      reached_ = 0;
      // A dwell before the first move.
      if (plan.waypoint(0).stop != StopKind::kNone) schedule->AppendStop(plan.waypoint(0).dwell);
      continue;
    }
    const PlanWaypoint& w = plan.waypoint(k);
    next_blend_ = std::max(next_blend_, plan.first_blend);
    while (next_blend_ < made && plan.blend(next_blend_).waypoint < k) ++next_blend_;
    const CornerBlend* blend = nullptr;
    if (next_blend_ < made && plan.blend(next_blend_).waypoint == k) {
      blend = &plan.blend(next_blend_);
    }
    if (blend != nullptr && k < n - 1) {
      AppendLinear(plan, k - 1, blend->t_start(), &blend->start, schedule);
      AppendBlend(plan, *blend, schedule);
      ++next_blend_;
    } else {
      AppendLinear(plan, k - 1, w.time, nullptr, schedule);
      x_ = w.time;
    }
    if (w.stop != StopKind::kNone) {
      // At rest here: the next move starts from its own state (q' jumps at the corner).
      schedule->AppendStop(w.dwell);
      has_last_ = false;
    }
    reached_ = k;
  }
}

}  // namespace cellpath::core
