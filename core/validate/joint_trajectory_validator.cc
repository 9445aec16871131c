#include "core/validate/joint_trajectory_validator.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {

JointTrajectoryValidator::JointTrajectoryValidator(const PlanContext& context, bool has_velocities,
                                                   bool has_accelerations,
                                                   const CollisionWorld* world,
                                                   const ValidationOptions& options,
                                                   const Interrupt* interrupt)
    : context_(context),
      has_velocities_(has_velocities),
      has_accelerations_(has_accelerations),
      validator_(context, nullptr, world, options, interrupt) {
  buffer_.reserve(kValidationBlock + 8);
}

JointTrajectoryValidator::~JointTrajectoryValidator() = default;

absl::Status JointTrajectoryValidator::Add(std::span<const JointSample> samples) {
  if (!failed_.ok()) return failed_;
  for (const JointSample& in : samples) {
    const size_t index = added_;
    if (!std::isfinite(in.t)) {
      return failed_ =
                 absl::InvalidArgumentError(absl::StrFormat("samples[%zu].t is not finite", index));
    }
    if (absl::Status status =
            CheckInputRange(in.t, kSampleTimeRange, kUnitS, absl::StrFormat("samples[%zu].t", index));
        !status.ok()) {
      return failed_ = status;
    }
    if (!buffer_.empty()) {
      const double previous = buffer_.back().t;
      if (!(in.t > previous)) {
        return failed_ = absl::InvalidArgumentError(absl::StrFormat(
                   "samples[%zu].t must be after samples[%zu].t, got %g s after %g s", index,
                   index - 1, in.t, previous));
      }
      if (in.t - previous < kMinSampleStep) {
        return failed_ = absl::InvalidArgumentError(absl::StrFormat(
                   "samples[%zu].t is only %g s after samples[%zu].t (at least %g s)", index,
                   in.t - previous, index - 1, kMinSampleStep));
      }
    }
    struct Column {
      const Joints* values;
      const char* name;
      InputRange range;
      InputUnit unit;
    };
    const Column columns[] = {{&in.joints.q, "q", kJointSamplePositionRange, kUnitRad},
                              {&in.joints.v, "v", kJointSampleVelocityRange, kUnitRadPerS},
                              {&in.joints.a, "a", kJointSampleAccelerationRange, kUnitRadPerS2}};
    for (const Column& c : columns) {
      if (c.values == &in.joints.v && !has_velocities_) continue;
      if (c.values == &in.joints.a && !has_accelerations_) continue;
      for (int j = 0; j < kDof; ++j) {
        if (!std::isfinite((*c.values)[j])) {
          return failed_ = absl::InvalidArgumentError(
                     absl::StrFormat("samples[%zu].%s[%d] is not finite", index, c.name, j));
        }
        if (absl::Status status =
                CheckInputRange((*c.values)[j], c.range, c.unit,
                                absl::StrFormat("samples[%zu].%s[%d]", index, c.name, j));
            !status.ok()) {
          return failed_ = status;
        }
      }
    }
    JointSample& s = buffer_.emplace_back();
    s.t = in.t;
    s.joints.q = in.joints.q;
    s.joints.v = has_velocities_ ? in.joints.v : Joints::Zero();
    s.joints.a = has_accelerations_ ? in.joints.a : Joints::Zero();
    s.source_index = in.source_index;
    s.source_line = in.source_line;
    ++added_;
    // A block is final once the three samples after it are here: q̈ of the sample after
    // the block (which its sweep and jerk reach) needs q̇ of the next one, which needs q of
    // the one after that.
    if (buffer_.size() >= kept_ + kValidationBlock + 3) {
      if (absl::Status status = ValidateBlock(kValidationBlock, false); !status.ok()) {
        return failed_ = status;
      }
    }
  }
  return absl::OkStatus();
}

void JointTrajectoryValidator::Derive(size_t i, Joints JointState::*from, Joints JointState::*to,
                                      bool ended) {
  const size_t g = buffer_first_ - kept_ + i;
  const bool at_end = ended && i + 1 == buffer_.size();
  JointSample& s = buffer_[i];
  if (g == 0 && at_end) {
    s.joints.*to = Joints::Zero();  // a single sample
  } else if (g == 0) {
    const JointSample& b = buffer_[i + 1];
    s.joints.*to = (b.joints.*from - s.joints.*from) / (b.t - s.t);
  } else if (at_end) {
    const JointSample& a = buffer_[i - 1];
    s.joints.*to = (s.joints.*from - a.joints.*from) / (s.t - a.t);
  } else {
    const JointSample& a = buffer_[i - 1];
    const JointSample& b = buffer_[i + 1];
    const double h1 = s.t - a.t, h2 = b.t - s.t;
    s.joints.*to = -h2 / (h1 * (h1 + h2)) * a.joints.*from +
                   (h2 - h1) / (h1 * h2) * s.joints.*from + h1 / (h2 * (h1 + h2)) * b.joints.*from;
  }
}

absl::Status JointTrajectoryValidator::ValidateBlock(size_t n, bool ended) {
  const size_t base = buffer_first_ - kept_;  // trajectory index of buffer_[0]
  const size_t end = base + buffer_.size();   // one past the last sample here
  const size_t block_end = buffer_first_ + n;
  // q̇ up to the sample after `next` and q̈ up to `next` (everything once the stream ended);
  // each once, in order, so that q̈ differentiates the q̇ of its neighbours.
  const size_t v_end = ended ? end : block_end + 2;
  const size_t a_end = ended ? end : block_end + 1;
  if (!has_velocities_) {
    for (; v_done_ < v_end; ++v_done_)
      Derive(v_done_ - base, &JointState::q, &JointState::v, ended);
  }
  if (!has_accelerations_) {
    for (; a_done_ < a_end; ++a_done_)
      Derive(a_done_ - base, &JointState::v, &JointState::a, ended);
  }
  for (; reset_done_ < std::min(a_end, end); ++reset_done_) {
    JointSample& s = buffer_[reset_done_ - base];
    s.flags = 0;
    s.blend = -1;
    s.move = 0;
    s.deviation = 0;
    s.configuration = context_.ik->ConfigurationOf(s.joints.q);
  }
  JointSample* next = block_end < end ? &buffer_[block_end - base] : nullptr;
  const std::span<JointSample> block(buffer_.data() + kept_, n);
  if (absl::Status status = validator_.Validate(block, next); !status.ok()) return status;
  if (validated_) validated_(block);
  // Keep the block's last two samples for the next block's first differences.
  const size_t keep = std::min<size_t>(2, kept_ + n);
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(kept_ + n - keep));
  kept_ = keep;
  buffer_first_ = block_end;
  return absl::OkStatus();
}

void JointTrajectoryValidator::TakeEvents(std::vector<Event>* events) {
  validator_.TakeEvents(events);
}

absl::StatusOr<ValidationSummary> JointTrajectoryValidator::Finish(std::vector<Event>* events) {
  if (!failed_.ok()) return failed_;
  if (added_ == 0) return absl::InvalidArgumentError("the trajectory has no samples");
  while (buffer_.size() > kept_) {
    const size_t n = std::min(kValidationBlock, buffer_.size() - kept_);
    if (absl::Status status = ValidateBlock(n, true); !status.ok()) return failed_ = status;
    validator_.TakeEvents(events);
  }
  failed_ = absl::FailedPreconditionError("the validator has finished");
  return validator_.Finish(events);
}

absl::StatusOr<ValidationReport> ValidateJointTrajectory(const PlanContext& context,
                                                         JointTrajectory* trajectory,
                                                         const CollisionWorld* world,
                                                         const ValidationOptions& options,
                                                         const Interrupt* interrupt) {
  if (context.robot == nullptr || context.ik == nullptr) {
    return absl::InvalidArgumentError("the validation context has no robot or IK solver");
  }
  std::vector<JointSample>& samples = trajectory->samples;
  if (samples.empty()) return absl::InvalidArgumentError("the trajectory has no samples");
  if (!trajectory->origins.empty() && trajectory->origins.size() != samples.size()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("the trajectory has %zu samples but %zu sample origins", samples.size(),
                        trajectory->origins.size()));
  }
  JointTrajectoryValidator validator(context, trajectory->has_velocities,
                                     trajectory->has_accelerations, world, options, interrupt);
  size_t written = 0;  // validated samples copied back
  validator.set_validated_samples([&](std::span<const JointSample> block) {
    for (const JointSample& s : block) samples[written++] = s;
  });
  ValidationReport report;
  // Fed in pieces with their origins; the validated samples are written back behind the
  // piece being read (at most a block and three samples behind the piece).
  constexpr size_t kPiece = 4096;
  std::vector<JointSample> piece;
  piece.reserve(kPiece);
  for (size_t first = 0; first < samples.size(); first += kPiece) {
    piece.assign(
        samples.begin() + static_cast<std::ptrdiff_t>(first),
        samples.begin() + static_cast<std::ptrdiff_t>(std::min(first + kPiece, samples.size())));
    for (size_t i = 0; i < piece.size(); ++i) {
      const bool known = !trajectory->origins.empty();
      piece[i].source_index = known ? trajectory->origins[first + i].move : -1;
      piece[i].source_line = known ? trajectory->origins[first + i].source_line : 0;
    }
    if (absl::Status status = validator.Add(piece); !status.ok()) return status;
    validator.TakeEvents(&report.events);
  }
  absl::StatusOr<ValidationSummary> summary = validator.Finish(&report.events);
  if (!summary.ok()) return summary.status();
  report.summary = *summary;
  return report;
}

}  // namespace cellpath::core
