#pragma once
// Plan, sample and validate a toolpath, as the validation tests need it.

#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/validate/validation.h"

namespace cellpath::core::testing {

struct Planned {
  MotionPlan plan;
  std::vector<JointSample> samples;
  ValidationReport report;
};

/// PlanToolpath, SampleTrajectory at options.period and ValidateTrajectory against `world`
/// (may be null); a failing step fails the calling test and leaves the rest empty.
inline Planned PlanSampleValidate(const PlanContext& context, const Toolpath& toolpath,
                                  const MotionOptions& options, const CollisionWorld* world,
                                  const ValidationOptions& validation) {
  Planned p;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(context, toolpath, options);
  EXPECT_TRUE(plan.ok()) << plan.status();
  if (!plan.ok()) return p;
  p.plan = std::move(*plan);
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(p.plan, options.period);
  EXPECT_TRUE(samples.ok()) << samples.status();
  if (!samples.ok()) return p;
  p.samples = std::move(*samples);
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(p.plan, &p.samples, world, validation);
  EXPECT_TRUE(report.ok()) << report.status();
  if (report.ok()) p.report = std::move(*report);
  return p;
}

}  // namespace cellpath::core::testing
