#pragma once
/// A samples-only validation job on a prepared cell: joint samples without a plan (a
/// ValidateTrajectory upload, a controller log) validated with the cell's thresholds and its
/// collision world, or one with the workpiece replaced. The streaming job validates block by
/// block as the samples arrive (its memory does not grow with them); RunValidationJob
/// validates a whole vector.

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cell/prepared_cell.h"
#include "core/common/interrupt.h"
#include "core/validate/joint_trajectory_validator.h"
#include "core/validate/validation.h"

namespace cellpath::core {

class ValidationJob {
 public:
  /// A job for samples that bring velocities / accelerations or not (else differentiated),
  /// at most `max_samples` of them. The cell and the interrupt must outlive the job.
  /// @returns PreparedCell::WorldWithWorkpiece's errors.
  static absl::StatusOr<std::unique_ptr<ValidationJob>> Start(
      const PreparedCell& cell, bool has_velocities, bool has_accelerations,
      const WorkpieceOverride& workpiece, size_t max_samples, const Interrupt& interrupt);
  ValidationJob(const ValidationJob&) = delete;
  ValidationJob& operator=(const ValidationJob&) = delete;

  /// JointTrajectoryValidator::Add; ResourceExhaustedError beyond max_samples.
  absl::Status Add(std::span<const JointSample> samples);
  /// Appends the events complete so far, in order.
  void TakeEvents(std::vector<Event>* events) { validator_->TakeEvents(events); }
  /// JointTrajectoryValidator::Finish.
  absl::StatusOr<ValidationSummary> Finish(std::vector<Event>* events) {
    return validator_->Finish(events);
  }
  size_t sample_count() const { return validator_->sample_count(); }

 private:
  ValidationJob() = default;

  PlanContext context_;
  ValidationOptions options_;
  std::unique_ptr<CollisionWorld> own_world_;
  std::unique_ptr<JointTrajectoryValidator> validator_;
  size_t max_samples_ = 0;
};

/// Validates a joint trajectory (ValidateJointTrajectory) on `cell` with its validation
/// thresholds and its collision world (or one with the workpiece replaced).
/// @returns the errors of ValidateJointTrajectory and PreparedCell::WorldWithWorkpiece;
///          ResourceExhaustedError above max_samples.
absl::StatusOr<ValidationReport> RunValidationJob(const PreparedCell& cell,
                                                  JointTrajectory* trajectory,
                                                  const WorkpieceOverride& workpiece,
                                                  size_t max_samples, const Interrupt& interrupt);

}  // namespace cellpath::core
