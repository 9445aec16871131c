#pragma once
/// What a planned, sampled trajectory achieved: cycle time, each corner's T_C and measured
/// deviation against its tolerance, the deviation on straight sections, and each joint's
/// peak speed and acceleration against its limits.

#include <array>
#include <deque>
#include <span>
#include <vector>

#include "core/motion/sampler.h"

namespace cellpath::core {

struct CornerSummary {
  int waypoint = 0;  ///< index in the input toolpath
  int source_line = 0;
  double duration = 0;           ///< T_C [s]
  double duration_eq17 = 0;      ///< T_C of Eq. 17 [s]
  double estimate = 0;           ///< Eq. 16 for T_C [m]
  double deviation = 0;          ///< max FK tip deviation: the planner's scan and the samples [m]
  double angular_deviation = 0;  ///< [rad]
  double tolerance = 0, angular_tolerance = 0;
  bool within_tolerance = true;
};

struct TrajectorySummary {
  double cycle_time = 0;  ///< [s]
  /// At the programmed feeds, without ramps or slow-downs (MotionPlan::nominal_duration) [s].
  double programmed_cycle_time = 0;
  size_t samples = 0;
  /// The corners (Summarize: all of them; SummaryBuilder: those not taken yet).
  std::vector<CornerSummary> corners;
  int corner_count = 0;                  ///< every corner, taken or not
  bool corners_within_tolerance = true;  ///< of the corners taken (Summarize: all)
  double straight_deviation = 0;  ///< max tip deviation outside blends [m], reachable samples
  std::array<double, kDof> peak_velocity{}, velocity_limit{};          ///< [rad/s]
  std::array<double, kDof> peak_acceleration{}, acceleration_limit{};  ///< [rad/s²]
  int singular_samples = 0, unreachable_samples = 0, configuration_changes = 0;
};

/// The summary of `plan` sampled as `samples` (SummaryBuilder over all of them).
TrajectorySummary Summarize(const MotionPlan& plan, const std::vector<JointSample>& samples);

/// The verdict of a plan that is not validated (`cellpath plan`): every pose reachable and
/// every corner within its tolerance. Reachability is judged by the planner's notes (its IK
/// walk of every move, which no sampling can miss) as well as the samples: an unreachable
/// stretch shorter than a period, or a plan sampled too coarsely, still fails. `summary`
/// with every corner taken; `notes` all of the plan's.
bool PlanPasses(const TrajectorySummary& summary, std::span<const PlanNote> notes);

/// Summarize for samples that arrive in pieces (a job streaming its trajectory without
/// keeping it): Add every sample once, in any grouping, then summary(). A streaming job also
/// takes the corners out as they become final (TakeCorners), so it holds only the corners
/// whose blends its samples have not passed yet.
class SummaryBuilder {
 public:
  /// With the corners of plan's blends (all of a whole plan's).
  explicit SummaryBuilder(const MotionPlan& plan);
  /// Adds the corners of the blends made since (an IncrementalPlanner's plan, after each
  /// PlanUntil; before the samples of those blends are added).
  void AddBlends(const MotionPlan& plan);
  void Add(const JointSample& sample);
  /// Moves the corners whose blends end before nominal time x (every sample of them added:
  /// x is the last sample's JointSample::nominal_time) to *out, in path order; x = +∞: all
  /// of them.
  void TakeCorners(double x, std::vector<CornerSummary>* out);
  const TrajectorySummary& summary() const { return summary_; }

 private:
  TrajectorySummary summary_;
  std::deque<double> corner_ends_;  // t_end of each corner in summary_.corners
  int first_corner_ = 0;            // blend index of summary_.corners[0]
};

}  // namespace cellpath::core
