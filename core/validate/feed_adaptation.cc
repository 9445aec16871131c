#include "core/validate/feed_adaptation.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/common/interrupt.h"

namespace cellpath::core {

absl::StatusOr<AdaptedTrajectory> PlanWithFeedAdaptation(const PlanContext& context,
                                                         const Toolpath& toolpath,
                                                         const MotionOptions& options,
                                                         int max_iterations, size_t max_samples,
                                                         const Interrupt* interrupt) {
  // Work on explicit per-waypoint feeds so single moves can be slowed.
  Toolpath adapted = toolpath;
  MotionOptions o = options;
  for (Waypoint& w : adapted.waypoints) {
    if (o.feed_override) {
      w.feed = *o.feed_override;
    } else if (!w.feed) {
      w.feed = toolpath.feed.value_or(o.feed);
    }
    if (!w.angular_feed) w.angular_feed = o.angular_feed;
  }
  o.feed_override.reset();
  const auto& joints = context.robot->joints();
  std::vector<double> original(adapted.waypoints.size());
  for (size_t i = 0; i < original.size(); ++i) original[i] = *adapted.waypoints[i].feed;

  AdaptedTrajectory result;
  std::vector<double> first_speed;  // tip speed of each move in the first plan [m/s]
  for (int iteration = 1;; ++iteration) {
    absl::StatusOr<MotionPlan> plan = PlanToolpath(context, adapted, o, interrupt);
    if (!plan.ok()) return plan.status();
    size_t count = 0;
    if (absl::Status s = CheckSampling(*plan, o.period, max_samples, &count); !s.ok()) return s;
    result.plan = std::move(*plan);
    result.sample_count = count;
    result.iterations = iteration;
    if (iteration == 1) {
      for (const LinearMove& m : result.plan.moves) first_speed.push_back(m.length / m.duration);
    }
    // Worst ratio to the limits per move (a blend sample counts for both of its moves).
    // Velocity scales with the feed, acceleration with its square, jerk with its cube. The
    // samples stream through two buffers: a sample's jerk outside blends needs the next one.
    std::vector<double> ratio(result.plan.moves.size(), 0.0);
    TrajectorySampler sampler(result.plan, o.period);
    InterruptPoller poller(interrupt, 256);
    JointSample buffers[2];
    JointSample* current = &buffers[0];
    JointSample* next = &buffers[1];
    if (absl::Status status = poller.Poll("sampling"); !status.ok()) return status;
    bool has_current = sampler.Next(current);
    while (has_current) {
      if (absl::Status status = poller.Poll("sampling"); !status.ok()) return status;
      const bool has_next = sampler.Next(next);
      const JointSample& s = *current;
      if (!(s.flags & kSampleUnreachable)) {
        Joints jerk = Joints::Zero();
        if (s.blend >= 0) {
          double x, x_dot, x_ddot, x_dddot;
          result.plan.DomainTime(s.t, &x, &x_dot, &x_ddot, &x_dddot);
          JointState state;
          result.plan.BlendStateAt(result.plan.blends[s.blend], x, x_dot, x_ddot, x_dddot, &state,
                                   &jerk);
        } else if (has_next && next->blend < 0 && next->move == s.move) {
          jerk = (next->joints.a - s.joints.a) / (next->t - s.t);
        }
        double r = 0;
        for (int j = 0; j < kDof; ++j) {
          const JointLimits& l = joints[j].limits;
          r = std::max(r, std::abs(s.joints.v[j]) / l.velocity);
          r = std::max(r, std::sqrt(std::abs(s.joints.a[j]) / l.acceleration));
          r = std::max(r, std::cbrt(std::abs(jerk[j]) / l.jerk));
        }
        ratio[s.move] = std::max(ratio[s.move], r);
        if (s.blend >= 0) {
          const int corner = result.plan.blends[s.blend].waypoint;  // between corner−1, corner
          const int other = s.move == corner ? corner - 1 : corner;
          ratio[other] = std::max(ratio[other], r);
        }
      }
      std::swap(current, next);
      has_current = has_next;
    }
    bool changed = false;
    for (size_t k = 0; k < ratio.size(); ++k) {
      if (ratio[k] <= 1.0) continue;
      // Slow the whole move: tip feed and angular feed together (either may set its time).
      Waypoint& target = adapted.waypoints[result.plan.waypoints[k + 1].source_index];
      *target.feed = *target.feed / ratio[k] * 0.98;
      *target.angular_feed = *target.angular_feed / ratio[k] * 0.98;
      changed = true;
    }
    if (!changed || iteration >= max_iterations) break;
  }
  // Report every move that was slowed, with the tip feed reached.
  for (size_t k = 0; k < result.plan.moves.size(); ++k) {
    const PlanWaypoint& w = result.plan.waypoints[k + 1];
    const LinearMove& m = result.plan.moves[k];
    const double before = first_speed[k];
    const double after = m.length / m.duration;
    if (m.feed < original[w.source_index] * (1 - 1e-12)) {
      result.plan.notes.push_back(
          {PlanNoteKind::kFeedReduced, w.source_index, w.source_line, static_cast<int>(k), after,
           absl::StrFormat("move %d%s slowed from %.1f to %.1f mm/s tip feed to hold the joint "
                           "limits",
                           w.source_index,
                           w.source_line > 0 ? absl::StrFormat(" (line %d)", w.source_line) : "",
                           before * 1e3, after * 1e3)});
    }
  }
  return result;
}

}  // namespace cellpath::core
