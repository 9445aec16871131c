#pragma once
/// Validation of a joint trajectory without a plan as its samples arrive (a client's upload,
/// a controller log read piece by piece): the samples are checked, differentiated and
/// validated block by block, so the memory held is a block and a few samples whatever the
/// trajectory's length. ValidateJointTrajectory (validation.h) runs it over a whole vector;
/// both give the same events and summary however the samples are cut into pieces.

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/input_ranges.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// Minimum time between two samples of a trajectory without a plan [s]: the finite
/// differences divide by it.
inline constexpr double kMinSampleStep = kMinSampleInterval;

class JointTrajectoryValidator {
 public:
  /// `has_velocities` / `has_accelerations`: whether the samples bring joints.v / joints.a
  /// (else they are differentiated: q̇ from q, q̈ from q̇, by the derivative of the parabola
  /// through each sample and its two neighbours, one-sided at the ends). `world` may be null
  /// (no collision checks), `interrupt` too; they and `context` must outlive the validator.
  JointTrajectoryValidator(const PlanContext& context, bool has_velocities, bool has_accelerations,
                           const CollisionWorld* world, const ValidationOptions& options,
                           const Interrupt* interrupt = nullptr);
  ~JointTrajectoryValidator();
  JointTrajectoryValidator(const JointTrajectoryValidator&) = delete;
  JointTrajectoryValidator& operator=(const JointTrajectoryValidator&) = delete;

  /// Appends samples: t [s] (finite, at least kMinSampleStep after the previous sample),
  /// joints.q [rad] (and joints.v, joints.a when the constructor says they are given), all
  /// finite; source_index and source_line are the sample's origin (−1 / 0: unknown). The
  /// other fields are ignored. Validates every block whose samples and the three after it
  /// have arrived.
  /// @returns InvalidArgumentError naming the sample by its index in the whole trajectory
  ///          (`samples[12].q[3] is not finite`); DeadlineExceededError / CancelledError once
  ///          the interrupt fires; after an error the validator takes nothing more.
  absl::Status Add(std::span<const JointSample> samples);

  /// Appends the events complete so far that nothing later can precede, in order.
  void TakeEvents(std::vector<Event>* events);

  /// After the last sample: validates what is left, appends the remaining events and
  /// returns the summary. @returns InvalidArgumentError for a trajectory without samples,
  /// Add's errors otherwise.
  absl::StatusOr<ValidationSummary> Finish(std::vector<Event>* events);

  /// Samples added so far.
  size_t sample_count() const { return added_; }

  /// Receives each block of samples once validated (their q̇, q̈ when derived, configuration
  /// and flags set), in order; unset: they are dropped.
  void set_validated_samples(std::function<void(std::span<const JointSample>)> callback) {
    validated_ = std::move(callback);
  }

 private:
  // Validates the buffered block [buffer_first_, buffer_first_ + n) with `next` after it
  // (null at the end).
  absl::Status ValidateBlock(size_t n, bool last);
  // q̇ or q̈ of buffer_[i] from the neighbours present (`last`: no sample follows the buffer).
  void Derive(size_t i, Joints JointState::*from, Joints JointState::*to, bool last);

  const PlanContext& context_;
  const bool has_velocities_, has_accelerations_;
  TrajectoryValidator validator_;
  std::function<void(std::span<const JointSample>)> validated_;
  // Samples from index buffer_first_ − kept_ on: the kept_ (≤ 2) before the block being
  // filled (for its first differences), then the block and the ones after it.
  std::vector<JointSample> buffer_;
  size_t kept_ = 0;
  size_t buffer_first_ = 0;  // index in the trajectory of buffer_[kept_]
  size_t added_ = 0;
  // Indices in the trajectory below which q̇, q̈ and the reset (configuration, flags) are
  // done: each is computed exactly once per sample.
  size_t v_done_ = 0, a_done_ = 0, reset_done_ = 0;
  absl::Status failed_;
};

}  // namespace cellpath::core
