#include "core/cell/validation_job.h"

#include "absl/strings/str_format.h"
#include "core/cell/job_world_internal.h"

namespace cellpath::core {
namespace {

absl::Status TooManySamples(size_t samples, size_t max_samples) {
  return absl::ResourceExhaustedError(absl::StrFormat(
      "the trajectory has %zu samples, more than the %zu allowed", samples, max_samples));
}

}  // namespace

absl::StatusOr<std::unique_ptr<ValidationJob>> ValidationJob::Start(
    const PreparedCell& cell, bool has_velocities, bool has_accelerations,
    const WorkpieceOverride& workpiece, size_t max_samples, const Interrupt& interrupt) {
  std::unique_ptr<ValidationJob> job(new ValidationJob());
  absl::StatusOr<const CollisionWorld*> world =
      internal::JobWorld(cell, workpiece, &job->own_world_);
  if (!world.ok()) return world.status();
  job->context_ = cell.context();
  job->options_ = cell.validation_options();
  job->max_samples_ = max_samples;
  job->validator_ = std::make_unique<JointTrajectoryValidator>(
      job->context_, has_velocities, has_accelerations, *world, job->options_, &interrupt);
  return job;
}

absl::Status ValidationJob::Add(std::span<const JointSample> samples) {
  if (validator_->sample_count() + samples.size() > max_samples_) {
    return TooManySamples(validator_->sample_count() + samples.size(), max_samples_);
  }
  return validator_->Add(samples);
}

absl::StatusOr<ValidationReport> RunValidationJob(const PreparedCell& cell,
                                                  JointTrajectory* trajectory,
                                                  const WorkpieceOverride& workpiece,
                                                  size_t max_samples, const Interrupt& interrupt) {
  if (trajectory->samples.size() > max_samples) {
    return TooManySamples(trajectory->samples.size(), max_samples);
  }
  std::unique_ptr<CollisionWorld> own_world;
  absl::StatusOr<const CollisionWorld*> world = internal::JobWorld(cell, workpiece, &own_world);
  if (!world.ok()) return world.status();
  return ValidateJointTrajectory(cell.context(), trajectory, *world, cell.validation_options(),
                                 &interrupt);
}

}  // namespace cellpath::core
