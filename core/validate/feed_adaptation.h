#pragma once
/// Feed adaptation: where the paper's profile would exceed a joint's velocity or
/// acceleration (or jerk) limit, lower the feed of the moves concerned (a time scaling along the
/// path: the geometry, the corners' tolerance and the tool's path stay; only the speed
/// changes) and plan again, until every sample holds the limits. Each slow-down is a
/// kFeedReduced note on the plan (a warning event after validation) with the feed reached.

#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"

namespace cellpath::core {

struct AdaptedTrajectory {
  MotionPlan plan;
  size_t sample_count = 0;  ///< samples of `plan` at the period (TrajectorySampler makes them)
  int iterations = 0;       ///< plans made
};

/// Plans, samples at options.period, and lowers feeds where joint velocity or acceleration
/// limits are exceeded (by the worst ratio: square root for accelerations, cube root for
/// jerks), up to `max_iterations` plans; a move's tip feed and angular feed are lowered
/// together. What is still over after the last plan stays a violation that validation
/// reports. Each plan's samples are looked at as they are made, two at a time, and dropped:
/// the memory is the plans' (moves and blends), not the samples' (a TrajectorySampler on
/// the result's plan makes them again, the same). Errors as PlanToolpath and
/// SampleTrajectory (`max_samples`, `interrupt` as there).
absl::StatusOr<AdaptedTrajectory> PlanWithFeedAdaptation(
    const PlanContext& context, const Toolpath& toolpath, const MotionOptions& options,
    int max_iterations = 12, size_t max_samples = 50'000'000, const Interrupt* interrupt = nullptr);

}  // namespace cellpath::core
