#include "core/motion/sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {

namespace {

// SampleCount in double, where it cannot overflow: samples at i·period for i·period < T
// (minus a hair), then T itself; at least t = 0 and T when T > 0 (a path that moves has two
// samples however short it is), one sample when T = 0. NaN for a NaN or infinite input.
double SampleCountInDouble(double duration, double period) {
  if (!(duration > 0)) return duration == 0 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
  const double n = std::ceil(duration / period - 1e-9);
  return std::max(1.0, n) + 1;
}

}  // namespace

size_t SampleCount(double duration, double period) {
  const double n = SampleCountInDouble(duration, period);
  // Saturates where a size_t cannot hold the count (CheckSampling refuses such a plan first).
  constexpr double kMax = 1.8e19;  // below 2^64
  if (!(n < kMax)) return std::numeric_limits<size_t>::max();
  return static_cast<size_t>(n);
}

TrajectorySampler::TrajectorySampler(const MotionPlan& plan, double period)
    : plan_(plan), period_(period) {
  previous_.q =
      plan.waypoints.front().reachable ? plan.waypoints.front().anchor.q : plan.context.q_home;
  previous_configuration_ = plan.waypoints.front().anchor.configuration;
}

size_t TrajectorySampler::size() const {
  const double duration = plan_.duration();
  if (std::isinf(duration) && duration > 0) return std::numeric_limits<size_t>::max();
  return SampleCount(duration, period_);
}

double TrajectorySampler::next_time() const {
  const size_t count = size();
  return index_ + 1 >= count ? plan_.duration() : static_cast<double>(index_) * period_;
}

bool TrajectorySampler::Next(JointSample* s) {
  if (index_ >= size()) return false;
  const double t = next_time();
  ++index_;
  // Blends and moves are in the plan's nominal time x (t itself as programmed).
  double x, x_dot, x_ddot;
  plan_.DomainTime(t, &x, &x_dot, &x_ddot);
  // Blends are kept from plan_.first_blend on (an incremental plan releases older ones).
  const int end = plan_.first_blend + static_cast<int>(plan_.blends.size());
  blend_ = std::max(blend_, plan_.first_blend);
  while (blend_ < end && x > plan_.blend(blend_).t_end()) ++blend_;
  if (blend_ < end && x >= plan_.blend(blend_).t_start()) {
    SampleBlend(t, blend_, x, x_dot, x_ddot, s);
  } else {
    SampleLinear(t, x, x_dot, x_ddot, s);
  }
  s->nominal_time = x;
  s->feed_ratio = x_dot;
  const PlanWaypoint& target = plan_.waypoint(s->move + 1);
  s->source_index = target.source_index;
  s->source_line = target.source_line;
  if (!(s->configuration == previous_configuration_)) s->flags |= kSampleConfigurationChange;
  previous_unreachable_ = (s->flags & kSampleUnreachable) != 0;
  previous_ = s->joints;
  previous_configuration_ = s->configuration;
  return true;
}

void TrajectorySampler::SampleLinear(double t, double x, double x_dot, double x_ddot,
                                     JointSample* s) {
  PathState path;
  plan_.EvaluatePathAt(x, x_dot, x_ddot, &move_hint_, &path);
  Isometry3 X_BT = Isometry3::Identity();
  X_BT.linear() = path.R;
  X_BT.translation() = path.p;
  const PlanWaypoint& start = plan_.waypoint(path.move);
  if (previous_unreachable_ && start.reachable) {
    // Back on a reachable stretch: follow the planner's branch from the move's start.
    previous_ = JointState{start.anchor.q, Joints::Zero(), Joints::Zero()};
    previous_configuration_ = start.anchor.configuration;
  }
  const Joints seed = previous_.q + previous_.v * period_;
  s->t = t;
  s->flags = 0;
  s->blend = -1;
  s->move = path.move;
  bool singular = false;
  // The reported TCP is FK of q (from the Jacobian pass), not the command: deviations are
  // measured, not assumed.
  Isometry3 X;
  if (!JointStateFromPath(plan_.context, X_BT, path.V, path.A, previous_.q, seed, &s->joints,
                          &s->configuration, &singular, &X)) {
    s->joints = previous_;
    s->joints.v.setZero();
    s->joints.a.setZero();
    s->configuration = previous_configuration_;
    s->flags |= kSampleUnreachable;
    X = plan_.context.robot->ForwardKinematics(s->joints.q) * plan_.context.X_FT;
  }
  if (singular) s->flags |= kSampleSingular;
  s->p = X.translation();
  s->orientation = Quaternion(X.linear());
  const LinearMove& m = plan_.move(path.move);
  // From the programmed polyline: a joined chord's own deviation is added (an upper bound).
  s->deviation = DistanceToSegment(s->p, m.p1, m.p2) + m.joined_deviation;
  s->feed = path.V.head<3>().norm();
  s->programmed_feed = m.feed;
}

void TrajectorySampler::SampleBlend(double t, int b, double x, double x_dot, double x_ddot,
                                    JointSample* s) {
  const CornerBlend& blend = plan_.blend(b);
  s->t = t;
  s->flags = kSampleInBlend;
  s->blend = b;
  s->move = x < blend.t_center ? blend.waypoint - 1 : blend.waypoint;
  plan_.BlendStateAt(blend, x, x_dot, x_ddot, 0.0, &s->joints);
  // One kinematics pass gives the TCP pose and the Jacobian (the bias is not needed).
  Isometry3 X;
  Jacobian J;
  Twist bias;
  plan_.context.robot->Kinematics(s->joints.q, s->joints.v, plan_.context.X_FT, &X, &J, &bias);
  s->p = X.translation();
  s->orientation = Quaternion(X.linear());
  s->feed = (J.topRows<3>() * s->joints.v).norm();
  s->configuration = plan_.context.ik->ConfigurationOf(s->joints.q);
  const LinearMove& before = plan_.move(blend.waypoint - 1);
  const LinearMove& after = plan_.move(blend.waypoint);
  s->deviation = std::min(DistanceToSegment(s->p, before.p1, before.p2),
                          DistanceToSegment(s->p, after.p1, after.p2)) +
                 std::max(before.joined_deviation, after.joined_deviation);
  s->programmed_feed = std::max(before.feed, after.feed);
}

absl::Status CheckSampling(const MotionPlan& plan, double period, size_t max_samples,
                           size_t* count) {
  if (absl::Status s = CheckInputRange(period, kPeriodRange, kUnitS, "period"); !s.ok()) return s;
  // A feed schedule still being planned knows a lower bound of its duration only.
  const double duration =
      plan.scheduled && !plan.schedule.finished() ? plan.duration_lower_bound() : plan.duration();
  if (!(std::isfinite(duration) && duration > 0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("the plan's duration must be finite and > 0, got %g s", duration));
  }
  // Compared in double, before any conversion to an integer: a count near or past 2^64
  // would wrap (a 1e302 s plan became one sample).
  const double n = SampleCountInDouble(duration, period);
  if (!(n <= static_cast<double>(max_samples))) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the trajectory has %.0f samples (%g s at period %g s), more than the %zu allowed", n,
        duration, period, max_samples));
  }
  *count = static_cast<size_t>(n);
  return absl::OkStatus();
}

absl::StatusOr<std::vector<JointSample>> SampleTrajectory(const MotionPlan& plan, double period,
                                                          size_t max_samples,
                                                          const Interrupt* interrupt) {
  size_t count = 0;
  if (absl::Status s = CheckSampling(plan, period, max_samples, &count); !s.ok()) return s;
  TrajectorySampler sampler(plan, period);
  std::vector<JointSample> samples(count);
  InterruptPoller poller(interrupt, 256);
  for (JointSample& s : samples) {
    if (absl::Status status = poller.Poll("sampling"); !status.ok()) return status;
    sampler.Next(&s);
  }
  return samples;
}

}  // namespace cellpath::core
