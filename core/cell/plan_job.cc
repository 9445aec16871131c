#include "core/cell/plan_job.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/cell/job_world_internal.h"
#include "core/common/input_ranges.h"
#include "core/validate/feed_adaptation.h"

namespace cellpath::core {
namespace {

// An option in SI within its range (core/common/input_ranges.h), reported in `unit`.
absl::Status CheckOption(const std::optional<double>& value, const InputRange& range,
                         const InputUnit& unit, const char* name) {
  if (!value) return absl::OkStatus();
  return CheckInputRange(*value / unit.si_per_unit, range, unit,
                         absl::StrCat("PlanJobOptions.", name));
}

}  // namespace

// The job's state between steps. Samples come from the sampler of an incremental plan
// (planned ahead as samples are taken) or from the samples feed adaptation kept. With an
// incremental planner, each sample is planned before it is taken (the new blends go to the
// summary, the new notes to the validator) and what lies before the block being filled is
// released. The job holds the planner's steps, one block (kValidationBlock samples when
// validating, one chunk otherwise), the sample after it and the samples of a chunk not yet
// full: its memory grows with neither samples nor moves (feed adaptation's whole plan
// aside, which grows with the moves).
struct PlanJob::Impl {
  Impl(const PreparedCell& cell_in, const Toolpath& toolpath_in, const PlanJobOptions& options_in,
       const Interrupt& interrupt_in)
      : cell(cell_in), toolpath(toolpath_in), options(options_in), interrupt(interrupt_in) {}

  absl::Status Start();
  absl::Status Step(PlanJobSink* sink);
  bool NextSample(JointSample* s);
  void QueuePositions();

  const PreparedCell& cell;
  const Toolpath& toolpath;
  const PlanJobOptions options;
  const Interrupt& interrupt;
  PlanJobSummary summary;
  PlanOutline outline;
  bool done = false;

  std::unique_ptr<CollisionWorld> own_world;
  const CollisionWorld* world = nullptr;
  std::optional<AdaptedTrajectory> adapted;  // feed adaptation: the whole plan
  std::unique_ptr<IncrementalPlanner> planner;
  const MotionPlan* plan = nullptr;
  std::optional<TrajectorySampler> sampler;  // of the incremental plan or the adapted one
  std::optional<TrajectoryValidator> validator;
  std::optional<SummaryBuilder> builder;

  size_t notes_seen = 0;  // the validator and builder have these
  // The polyline's points planned and not handed out yet: waypoints [next_position −
  // positions.size(), next_position).
  std::deque<Vector3> positions;
  int next_position = 0;
  double release = 0;  // time of the first sample of the block being filled
  size_t sampled = 0;  // samples taken from the sampler
  absl::Status planning;
  std::vector<JointSample> pending;  // samples not handed out yet; the block at the end
  std::vector<Event> events;         // validated, not handed out from next_event on
  size_t next_event = 0, first = 0;
  std::vector<Vector3> chunk_positions;
  std::vector<CornerSummary> chunk_corners;
  JointSample next;
  bool has_next = false;
};

void PlanJob::Impl::QueuePositions() {
  const int end = plan->first_waypoint + static_cast<int>(plan->waypoints.size());
  for (; next_position < end; ++next_position) positions.push_back(plan->waypoint(next_position).p);
}

bool PlanJob::Impl::NextSample(JointSample* s) {
  if (planner != nullptr && !sampler->done() && !(sampler->next_time() < planner->covered())) {
    planner->Release(release);
    planning = planner->PlanUntil(sampler->next_time());
    if (!planning.ok()) return false;
    if (validator) {
      validator->AddPlanned(std::span<const PlanNote>(plan->notes.data() + notes_seen,
                                                      plan->notes.size() - notes_seen));
    }
    notes_seen = plan->notes.size();
    builder->AddBlends(*plan);
    QueuePositions();
  }
  if (sampler->done()) return false;
  if (++sampled > options.max_samples) {
    planning = absl::ResourceExhaustedError(absl::StrFormat(
        "the trajectory has more than the %zu samples allowed (period %g s; it lasts more than "
        "%g s)",
        options.max_samples, plan->options.period, sampler->next_time()));
    return false;
  }
  return sampler->Next(s);
}

absl::Status PlanJob::Impl::Start() {
  const Cell& c = cell.cell();
  if (toolpath.waypoints.size() > options.max_waypoints) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("%s: the toolpath has %zu poses, more than the %zu allowed",
                        toolpath.source, toolpath.waypoints.size(), options.max_waypoints));
  }
  for (const absl::Status& s : {
           CheckOption(options.feed_override, kFeedRange, kUnitMmPerS, "feed_override"),
           CheckOption(options.tolerance, kToleranceRange, kUnitMm, "tolerance"),
           CheckOption(options.angular_tolerance, kAngularToleranceRange, kUnitDeg,
                       "angular_tolerance"),
           CheckOption(options.period, kPeriodRange, kUnitS, "period"),
       }) {
    if (!s.ok()) return s;
  }
  if (options.chunk_samples == 0) {
    return absl::InvalidArgumentError("chunk_samples must be >= 1, got 0");
  }

  MotionOptions& motion = summary.options;
  motion = c.motion;
  if (toolpath.feed) motion.feed = *toolpath.feed;
  if (toolpath.tolerance) motion.tolerance = *toolpath.tolerance;
  if (toolpath.as_programmed) motion.as_programmed = *toolpath.as_programmed;
  if (toolpath.angular_tolerance) motion.angular_tolerance = *toolpath.angular_tolerance;
  if (options.feed_override) motion.feed_override = *options.feed_override;
  if (options.tolerance) motion.tolerance = *options.tolerance;
  if (options.angular_tolerance) motion.angular_tolerance = *options.angular_tolerance;
  if (options.period) motion.period = *options.period;
  if (options.adapt_feed) motion.adapt_feed = *options.adapt_feed;
  if (options.as_programmed) motion.as_programmed = *options.as_programmed;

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

  if (options.validate) {
    absl::StatusOr<const CollisionWorld*> w =
        internal::JobWorld(cell, options.workpiece, &own_world);
    if (!w.ok()) return w.status();
    world = *w;
    summary.validated = true;
    summary.unchecked_pairs = cell.UncheckedPairs();  // a job's own world has the same
  }
  outline.input_waypoints = static_cast<int>(toolpath.waypoints.size());

  if (motion.adapt_feed) {
    // Feed adaptation re-plans the whole path until the limits hold: its memory grows with
    // the moves (the plan), not with the samples, which are made again from the plan.
    absl::StatusOr<AdaptedTrajectory> result = PlanWithFeedAdaptation(
        context, toolpath, motion, /*max_iterations=*/12, options.max_samples, &interrupt);
    if (!result.ok()) return result.status();
    adapted.emplace(std::move(*result));
    plan = &adapted->plan;
    summary.plans = adapted->iterations;
    outline.moves = plan->move_count();
    outline.repeated_poses = plan->dropped_poses;
    outline.samples = adapted->sample_count;
    outline.duration = plan->duration();
    sampler.emplace(*plan, motion.period);
  } else {
    absl::StatusOr<std::unique_ptr<IncrementalPlanner>> created =
        IncrementalPlanner::Create(context, toolpath, motion, &interrupt);
    if (!created.ok()) return created.status();
    planner = std::move(*created);
    plan = &planner->plan();
    // With the feed schedule the duration is known at the end; pass 1 knows a lower bound,
    // which is checked against the limit now (the samples are counted as they come too).
    if (absl::Status s = CheckSampling(*plan, motion.period, options.max_samples, &outline.samples);
        !s.ok()) {
      return s;
    }
    outline.moves = plan->move_count();
    outline.repeated_poses = plan->dropped_poses;
    outline.duration = plan->duration_lower_bound();
    outline.exact = !plan->scheduled;
    // The first step: the start configuration the sampler begins from.
    if (absl::Status s = planner->PlanUntil(0.0); !s.ok()) return s;
    sampler.emplace(*plan, motion.period);
  }
  if (world != nullptr) {
    validator.emplace(plan->context, plan, world, cell.validation_options(), &interrupt);
  }
  builder.emplace(*plan);
  notes_seen = plan->notes.size();
  QueuePositions();
  const size_t block_size = validator ? kValidationBlock : options.chunk_samples;
  pending.reserve(block_size + options.chunk_samples);
  has_next = NextSample(&next);
  return planning;
}

absl::Status PlanJob::Impl::Step(PlanJobSink* sink) {
  if (has_next) {
    if (absl::Status s = interrupt.Check("sampling"); !s.ok()) return s;
    const size_t chunk_size = options.chunk_samples;
    const size_t block_size = validator ? kValidationBlock : chunk_size;
    release = next.t;
    const size_t begin = pending.size();
    pending.resize(begin + block_size);
    pending[begin] = next;
    size_t n = 1;
    while (n < block_size && NextSample(&pending[begin + n])) ++n;
    if (!planning.ok()) return planning;
    pending.resize(begin + n);
    has_next = n == block_size && NextSample(&next);
    if (!planning.ok()) return planning;
    const std::span<JointSample> block(pending.data() + begin, n);
    if (validator) {
      if (absl::Status s = validator->Validate(block, has_next ? &next : nullptr); !s.ok()) {
        return s;
      }
      if (has_next) {
        validator->TakeEvents(&events);
      } else {
        summary.validation = validator->Finish(&events);
      }
    }
    for (const JointSample& sample : block) builder->Add(sample);
    // Full chunks; after the last block, the rest. Each is followed by the events that start
    // up to its last sample and are complete (all of them after the last chunk).
    size_t offset = 0;
    while (pending.size() - offset >= chunk_size || (!has_next && offset < pending.size())) {
      const size_t size = std::min(chunk_size, pending.size() - offset);
      const std::span<const JointSample> chunk(pending.data() + offset, size);
      const bool last = !has_next && offset + size == pending.size();
      // The waypoints up to the last sample's target (queued from next_position −
      // positions.size() on), the corners passed.
      const int reached =
          chunk.back().move + 2 - (next_position - static_cast<int>(positions.size()));
      const size_t point_count =
          last ? positions.size()
               : std::min(positions.size(), static_cast<size_t>(std::max(0, reached)));
      chunk_positions.assign(positions.begin(),
                             positions.begin() + static_cast<std::ptrdiff_t>(point_count));
      positions.erase(positions.begin(),
                      positions.begin() + static_cast<std::ptrdiff_t>(point_count));
      chunk_corners.clear();
      builder->TakeCorners(
          last ? std::numeric_limits<double>::infinity() : chunk.back().nominal_time,
          &chunk_corners);
      if (absl::Status s = sink->OnSamples(first, chunk, chunk_positions, chunk_corners); !s.ok()) {
        return s;
      }
      first += size;
      offset += size;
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
    if (has_next) return absl::OkStatus();
  }
  summary.trajectory = builder->summary();
  summary.notes = InToolpathOrder(plan->notes);
  // A machine declaration that puts most of the program out of reach is more likely wrong
  // than the program: say so beside the unreachable notes.
  const TrajectorySummary& t = summary.trajectory;
  if (toolpath.machine_axes && t.samples > 0 &&
      2 * static_cast<size_t>(t.unreachable_samples) > t.samples) {
    summary.notes.push_back(
        {PlanNoteKind::kProgram, -1, 0, -1, 1.0,
         absl::StrFormat("%d of %zu samples are out of reach with the declared rotary axes "
                         "(--rotary-axes, PlanOptions.machine): check the axes' letters, "
                         "directions and carriers against the machine the program was posted "
                         "for",
                         t.unreachable_samples, t.samples)});
  }
  done = true;
  return sink->OnSummary(summary);
}

PlanJob::PlanJob(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PlanJob::~PlanJob() = default;

absl::StatusOr<std::unique_ptr<PlanJob>> PlanJob::Start(const PreparedCell& cell,
                                                        const Toolpath& toolpath,
                                                        const PlanJobOptions& options,
                                                        const Interrupt& interrupt) {
  auto impl = std::make_unique<Impl>(cell, toolpath, options, interrupt);
  if (absl::Status s = impl->Start(); !s.ok()) return s;
  return std::unique_ptr<PlanJob>(new PlanJob(std::move(impl)));
}

const PlanOutline& PlanJob::outline() const { return impl_->outline; }
const PlanJobSummary& PlanJob::summary() const { return impl_->summary; }
bool PlanJob::done() const { return impl_->done; }

absl::Status PlanJob::Step(PlanJobSink* sink) {
  if (impl_->done) return absl::FailedPreconditionError("the plan job is done");
  absl::Status status = impl_->Step(sink);
  if (!status.ok()) impl_->done = true;
  return status;
}

absl::Status RunPlanJob(const PreparedCell& cell, const Toolpath& toolpath,
                        const PlanJobOptions& options, const Interrupt& interrupt,
                        PlanJobSink* sink) {
  absl::StatusOr<std::unique_ptr<PlanJob>> job = PlanJob::Start(cell, toolpath, options, interrupt);
  if (!job.ok()) return job.status();
  if (absl::Status s = sink->OnPlanned((*job)->outline(), (*job)->summary()); !s.ok()) return s;
  while (!(*job)->done()) {
    if (absl::Status s = (*job)->Step(sink); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace cellpath::core
