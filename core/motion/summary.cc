#include "core/motion/summary.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellpath::core {

SummaryBuilder::SummaryBuilder(const MotionPlan& plan) {
  TrajectorySummary& summary = summary_;
  // The last sample's time (the plan's duration, which an incremental plan with a feed
  // schedule knows only at its end).
  summary.cycle_time = 0;
  summary.programmed_cycle_time = plan.programmed_duration();
  const auto& joints = plan.context.robot->joints();
  for (int j = 0; j < kDof; ++j) {
    summary.velocity_limit[j] = joints[j].limits.velocity;
    summary.acceleration_limit[j] = joints[j].limits.acceleration;
  }
  AddBlends(plan);
}

void SummaryBuilder::AddBlends(const MotionPlan& plan) {
  std::vector<CornerSummary>& corners = summary_.corners;
  const int end = plan.first_blend + static_cast<int>(plan.blends.size());
  for (int b = summary_.corner_count; b < end; ++b) {
    const CornerBlend& blend = plan.blend(b);
    const PlanWaypoint& w = plan.waypoint(blend.waypoint);
    corners.push_back({w.source_index, w.source_line, blend.duration, blend.duration_eq17,
                       blend.estimate, blend.deviation, blend.angular_deviation, blend.tolerance,
                       blend.angular_tolerance, blend.within_tolerance});
    corner_ends_.push_back(blend.t_end());
    ++summary_.corner_count;
  }
}

void SummaryBuilder::TakeCorners(double t, std::vector<CornerSummary>* out) {
  std::vector<CornerSummary>& corners = summary_.corners;
  size_t n = 0;
  while (n < corner_ends_.size() && corner_ends_[n] < t) ++n;
  for (size_t c = 0; c < n; ++c) {
    summary_.corners_within_tolerance =
        summary_.corners_within_tolerance && corners[c].within_tolerance;
    out->push_back(corners[c]);
  }
  corners.erase(corners.begin(), corners.begin() + static_cast<std::ptrdiff_t>(n));
  corner_ends_.erase(corner_ends_.begin(), corner_ends_.begin() + static_cast<std::ptrdiff_t>(n));
  first_corner_ += static_cast<int>(n);
}

void SummaryBuilder::Add(const JointSample& s) {
  TrajectorySummary& summary = summary_;
  ++summary.samples;
  summary.cycle_time = std::max(summary.cycle_time, s.t);
  if (s.flags & kSampleUnreachable) {
    // No IK solution: the sample holds no pose of the path, so it has no deviation to report;
    // it is counted as unreachable below.
  } else if (s.blend >= 0) {
    CornerSummary& c = summary.corners[static_cast<size_t>(s.blend - first_corner_)];
    c.deviation = std::max(c.deviation, s.deviation);
    c.within_tolerance = c.within_tolerance && c.deviation <= c.tolerance;
  } else {
    summary.straight_deviation = std::max(summary.straight_deviation, s.deviation);
  }
  for (int j = 0; j < kDof; ++j) {
    summary.peak_velocity[j] = std::max(summary.peak_velocity[j], std::abs(s.joints.v[j]));
    summary.peak_acceleration[j] = std::max(summary.peak_acceleration[j], std::abs(s.joints.a[j]));
  }
  if (s.flags & kSampleSingular) ++summary.singular_samples;
  if (s.flags & kSampleUnreachable) ++summary.unreachable_samples;
  if (s.flags & kSampleConfigurationChange) ++summary.configuration_changes;
}

TrajectorySummary Summarize(const MotionPlan& plan, const std::vector<JointSample>& samples) {
  SummaryBuilder builder(plan);
  for (const JointSample& s : samples) builder.Add(s);
  std::vector<CornerSummary> corners;
  builder.TakeCorners(std::numeric_limits<double>::infinity(), &corners);
  TrajectorySummary summary = builder.summary();
  summary.corners = std::move(corners);
  return summary;
}

bool PlanPasses(const TrajectorySummary& summary, std::span<const PlanNote> notes) {
  if (summary.unreachable_samples > 0 || !summary.corners_within_tolerance) return false;
  for (const CornerSummary& c : summary.corners) {
    if (!c.within_tolerance) return false;
  }
  for (const PlanNote& note : notes) {
    if (note.kind == PlanNoteKind::kUnreachable || note.kind == PlanNoteKind::kToleranceNotMet) {
      return false;
    }
  }
  return true;
}

}  // namespace cellpath::core
