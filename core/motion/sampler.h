#pragma once
/// Samples a MotionPlan at the controller period: per sample the joint state (q, q̇, q̈),
/// the TCP pose by forward kinematics of q, the feed and the move. On linear sections q
/// comes from path-following IK of the Cartesian path and q̇ = J⁻¹V, q̈ = J⁻¹(A − J̇q̇)
/// (exact derivatives, no finite differences); in blends from the jerk profile. Sampling
/// allocates nothing per sample.

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/planner.h"

namespace cellpath::core {

/// Flags of a sample.
enum SampleFlag : uint32_t {
  kSampleInBlend = 1u << 0,              ///< inside a corner blend
  kSampleSingular = 1u << 1,             ///< J was numerically singular (damped solve)
  kSampleUnreachable = 1u << 2,          ///< no IK solution: q held from the previous sample
  kSampleConfigurationChange = 1u << 3,  ///< the IK branch differs from the previous sample
  // Set by validation (core/validate):
  kSampleJointLimit = 1u << 4,   ///< a position, velocity, acceleration or jerk limit
  kSampleSingularity = 1u << 5,  ///< near a named singularity or low manipulability
  kSampleCollision = 1u << 6,    ///< bodies touch at or right after this sample
  kSampleClearance = 1u << 7,    ///< bodies closer than the clearance margin
  kSampleDeviation = 1u << 8,    ///< the tip is outside the cornering tolerance
};

struct JointSample {
  double t = 0;  ///< [s]
  JointState joints;
  Vector3 p = Vector3::Zero();                      ///< TCP position by FK of q, base frame [m]
  Quaternion orientation = Quaternion::Identity();  ///< TCP orientation by FK of q
  double feed = 0;                                  ///< TCP speed ‖J_v q̇‖ [m/s]
  /// The plan's nominal time x at t [s] (t itself as programmed) and ẋ, the fraction of the
  /// programmed feed the feed schedule runs at (1 as programmed).
  double nominal_time = 0;
  double feed_ratio = 1;
  /// The programmed feed of the move (in a blend, the faster of its two moves) [m/s].
  double programmed_feed = 0;
  /// Deviation of the FK tip from the commanded polyline [m]: from the current move's
  /// segment on linear sections, from the nearer of the corner's two segments in a blend.
  double deviation = 0;
  int move = 0;          ///< the move's index in the whole path (MotionPlan::move)
  int blend = -1;        ///< the blend's index in the whole path (MotionPlan::blend), −1 outside
  int source_index = 0;  ///< the move's target waypoint in the input toolpath
  int source_line = 0;   ///< its line in the toolpath file, 0 when unknown
  Configuration configuration;
  uint32_t flags = 0;
};

/// Samples of a trajectory of `duration` [s] at `period` [s]: t = 0, period, … and the end;
/// at least two (t = 0 and the end) when duration > 0. Computed in double; saturates at
/// SIZE_MAX where a size_t cannot hold it (CheckSampling refuses such a plan).
size_t SampleCount(double duration, double period);

class TrajectorySampler {
 public:
  /// @param period [s], > 0 (validated by SampleTrajectory). `plan` may be an
  /// IncrementalPlanner's, made before it released anything; each sample must then be
  /// covered (IncrementalPlanner::PlanUntil(next_time())) before Next.
  TrajectorySampler(const MotionPlan& plan, double period);

  /// Number of samples: t = 0, period, …, and the end time exactly. With a feed schedule
  /// still being planned (an IncrementalPlanner's) the duration is not known yet: SIZE_MAX
  /// until it is.
  size_t size() const;

  /// The next sample; false after the last.
  bool Next(JointSample* sample);
  /// The time of the sample Next makes [s] (the end time after the last).
  double next_time() const;
  /// True once every sample was taken.
  bool done() const { return index_ >= size(); }

 private:
  void SampleLinear(double t, double x, double x_dot, double x_ddot, JointSample* s);
  void SampleBlend(double t, int b, double x, double x_dot, double x_ddot, JointSample* s);

  const MotionPlan& plan_;
  double period_;
  size_t index_ = 0;
  int move_hint_ = 0, blend_ = 0;
  JointState previous_;
  bool previous_unreachable_ = false;
  Configuration previous_configuration_;
};

/// What SampleTrajectory checks before it samples, for callers that sample chunk by chunk
/// with a TrajectorySampler: InvalidArgumentError if period is outside kPeriodRange
/// (core/common/input_ranges.h) or the plan's duration is not finite and > 0,
/// ResourceExhaustedError when the plan has more than max_samples samples at that period
/// (counted in double, so that no count wraps); *count gets the number.
absl::Status CheckSampling(const MotionPlan& plan, double period, size_t max_samples,
                           size_t* count);

/// Samples the whole plan. InvalidArgumentError as CheckSampling; ResourceExhaustedError above
/// max_samples; DeadlineExceededError / CancelledError once `interrupt` (may be null, checked
/// every 256 samples) fires.
absl::StatusOr<std::vector<JointSample>> SampleTrajectory(const MotionPlan& plan, double period,
                                                          size_t max_samples = 50'000'000,
                                                          const Interrupt* interrupt = nullptr);

}  // namespace cellpath::core
