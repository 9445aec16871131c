#include "core/cell/plan_job.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/validate/feed_adaptation.h"

namespace cellpath::core {
namespace {

// The collision world of a job: the cell's, or one of its own with the workpiece replaced.
absl::StatusOr<const CollisionWorld*> JobWorld(const PreparedCell& cell,
                                               const WorkpieceOverride& workpiece,
                                               std::unique_ptr<CollisionWorld>* own) {
  if (workpiece.empty()) return &cell.world();
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world = cell.WorldWithWorkpiece(workpiece);
  if (!world.ok()) return world.status();
  *own = std::move(*world);
  return own->get();
}

absl::Status CheckPositive(const std::optional<double>& value, const char* name, double scale,
                           const char* unit) {
  if (value && !(*value > 0 && std::isfinite(*value))) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s must be > 0, got %g %s", name, *value * scale, unit));
  }
  return absl::OkStatus();
}

}  // namespace

namespace {

// Hands a job's samples to the sink chunk by chunk, validating them block by block first
// when `validator` is set. The samples come from `next_sample` (the sampler, or the samples
// feed adaptation kept). The job holds one block (kValidationBlock samples when validating,
// one chunk otherwise), the sample after it and the samples of a chunk not yet full, so its
// memory does not grow with the samples (the plan's does, with the moves).
absl::Status StreamSamples(const MotionPlan& plan, size_t count,
                           const std::function<bool(JointSample*)>& next_sample,
                           TrajectoryValidator* validator, const PlanJobOptions& options,
                           const Interrupt& interrupt, PlanJobSummary* summary, PlanJobSink* sink) {
  if (absl::Status s = sink->OnPlanned(plan, count, *summary); !s.ok()) return s;
  SummaryBuilder builder(plan);
  const size_t chunk_size = options.chunk_samples;
  const size_t block_size = validator != nullptr ? kValidationBlock : chunk_size;
  std::vector<JointSample> pending;  // samples not handed out yet; the block at the end
  pending.reserve(block_size + chunk_size);
  std::vector<Event> events;  // validated, not handed out from next_event on
  size_t next_event = 0, first = 0;
  JointSample next;
  bool has_next = next_sample(&next);
  while (has_next) {
    if (absl::Status s = interrupt.Check("sampling"); !s.ok()) return s;
    const size_t begin = pending.size();
    pending.resize(begin + block_size);
    pending[begin] = next;
    size_t n = 1;
    while (n < block_size && next_sample(&pending[begin + n])) ++n;
    pending.resize(begin + n);
    has_next = n == block_size && next_sample(&next);
    const std::span<JointSample> block(pending.data() + begin, n);
    if (validator != nullptr) {
      if (absl::Status s = validator->Validate(block, has_next ? &next : nullptr); !s.ok()) {
        return s;
      }
      if (has_next) {
        validator->TakeEvents(&events);
      } else {
        summary->validation = validator->Finish(&events);
      }
    }
    for (const JointSample& sample : block) builder.Add(sample);
    // Full chunks; after the last block, the rest. Each is followed by the events that start
    // up to its last sample and are complete (all of them after the last chunk).
    size_t offset = 0;
    while (pending.size() - offset >= chunk_size || (!has_next && offset < pending.size())) {
      const size_t size = std::min(chunk_size, pending.size() - offset);
      const std::span<const JointSample> chunk(pending.data() + offset, size);
      if (absl::Status s = sink->OnSamples(plan, first, chunk); !s.ok()) return s;
      first += size;
      offset += size;
      const bool last = !has_next && offset == pending.size();
      size_t end = next_event;
      while (end < events.size() && (last || events[end].t_start <= chunk.back().t)) ++end;
      if (absl::Status s =
              sink->OnEvents(std::span<const Event>(events.data() + next_event, end - next_event));
          !s.ok()) {
        return s;
      }
      next_event = end;
    }
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(offset));
    events.erase(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(next_event));
    next_event = 0;
  }
  summary->trajectory = builder.summary();
  return sink->OnSummary(*summary);
}

}  // namespace

absl::Status RunPlanJob(const PreparedCell& cell, const Toolpath& toolpath,
                        const PlanJobOptions& options, const Interrupt& interrupt,
                        PlanJobSink* sink) {
  const Cell& c = cell.cell();
  if (toolpath.waypoints.size() > options.max_waypoints) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("%s: the toolpath has %zu poses, more than the %zu allowed",
                        toolpath.source, toolpath.waypoints.size(), options.max_waypoints));
  }
  for (const absl::Status& s : {
           CheckPositive(options.feed_override, "feed_override", 1e3, "mm/s"),
           CheckPositive(options.tolerance, "tolerance", 1e3, "mm"),
           CheckPositive(options.angular_tolerance, "angular_tolerance", 180 / std::numbers::pi,
                         "deg"),
           CheckPositive(options.period, "period", 1.0, "s"),
       }) {
    if (!s.ok()) return s;
  }
  if (options.chunk_samples == 0) {
    return absl::InvalidArgumentError("chunk_samples must be >= 1, got 0");
  }

  PlanJobSummary summary;
  MotionOptions& motion = summary.options;
  motion = c.motion;
  if (toolpath.feed) motion.feed = *toolpath.feed;
  if (toolpath.tolerance) motion.tolerance = *toolpath.tolerance;
  if (toolpath.angular_tolerance) motion.angular_tolerance = *toolpath.angular_tolerance;
  if (options.feed_override) motion.feed_override = *options.feed_override;
  if (options.tolerance) motion.tolerance = *options.tolerance;
  if (options.angular_tolerance) motion.angular_tolerance = *options.angular_tolerance;
  if (options.period) motion.period = *options.period;
  if (options.adapt_feed) motion.adapt_feed = *options.adapt_feed;

  PlanContext context = cell.context();
  summary.frame = options.frame.value_or(toolpath.frame);
  if (summary.frame == "workpiece") {
    absl::StatusOr<Isometry3> X_BP = cell.WorkpieceInBase(options.workpiece.X_WP);
    if (!X_BP.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat(toolpath.source, ": the toolpath is in the workpiece frame, but ",
                       X_BP.status().message()));
    }
    context.X_BP = *X_BP;
  } else if (summary.frame != "base") {
    return absl::InvalidArgumentError(absl::StrCat(
        toolpath.source, ": frame must be 'base' or 'workpiece', got '", summary.frame, "'"));
  }

  MotionPlan plan;
  std::vector<JointSample> adapted_samples;  // feed adaptation keeps the samples it validated
  size_t count = 0;
  if (motion.adapt_feed) {
    absl::StatusOr<AdaptedTrajectory> adapted = PlanWithFeedAdaptation(
        context, toolpath, motion, /*max_iterations=*/12, options.max_samples, &interrupt);
    if (!adapted.ok()) return adapted.status();
    plan = std::move(adapted->plan);
    adapted_samples = std::move(adapted->samples);
    count = adapted_samples.size();
    summary.plans = adapted->iterations;
  } else {
    absl::StatusOr<MotionPlan> planned = PlanToolpath(context, toolpath, motion, &interrupt);
    if (!planned.ok()) return planned.status();
    plan = std::move(*planned);
    if (absl::Status s = CheckSampling(plan, motion.period, options.max_samples, &count); !s.ok()) {
      return s;
    }
  }

  std::unique_ptr<CollisionWorld> own_world;
  std::optional<TrajectoryValidator> validator;
  if (options.validate) {
    absl::StatusOr<const CollisionWorld*> world = JobWorld(cell, options.workpiece, &own_world);
    if (!world.ok()) return world.status();
    validator.emplace(plan.context, &plan, nullptr, *world, cell.validation_options(), &interrupt);
    summary.validated = true;
    summary.unchecked_pairs = cell.UncheckedPairs();  // a job's own world has the same
  }
  std::function<bool(JointSample*)> next_sample;
  std::optional<TrajectorySampler> sampler;
  size_t next_adapted = 0;
  if (motion.adapt_feed) {
    next_sample = [&](JointSample* s) {
      if (next_adapted == adapted_samples.size()) return false;
      *s = adapted_samples[next_adapted++];
      return true;
    };
  } else {
    sampler.emplace(plan, motion.period);
    next_sample = [&](JointSample* s) { return sampler->Next(s); };
  }
  return StreamSamples(plan, count, next_sample, validator ? &*validator : nullptr, options,
                       interrupt, &summary, sink);
}

absl::StatusOr<ValidationReport> RunValidationJob(const PreparedCell& cell,
                                                  JointTrajectory* trajectory,
                                                  const WorkpieceOverride& workpiece,
                                                  size_t max_samples, const Interrupt& interrupt) {
  if (trajectory->samples.size() > max_samples) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("the trajectory has %zu samples, more than the %zu allowed",
                        trajectory->samples.size(), max_samples));
  }
  std::unique_ptr<CollisionWorld> own_world;
  absl::StatusOr<const CollisionWorld*> world = JobWorld(cell, workpiece, &own_world);
  if (!world.ok()) return world.status();
  return ValidateJointTrajectory(cell.context(), trajectory, *world, cell.validation_options(),
                                 &interrupt);
}

}  // namespace cellpath::core
