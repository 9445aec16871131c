#pragma once
/// One planning job, end to end, as DESIGN.md draws it: a parsed toolpath on a prepared cell
/// → options resolved (cell defaults, the toolpath's directives, the request) → plan (with
/// feed adaptation when asked) → sample at the controller period → validate (limits,
/// singularities, collisions along the motion) → summary, delivered in chunks through a
/// sink while honouring a deadline and a cancel flag. The server's PlanToolpath and the
/// command line run the same pipeline; a samples-only validation job sits beside it
/// (validation_job.h).

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cell/prepared_cell.h"
#include "core/common/interrupt.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/motion/summary.h"
#include "core/toolpath/toolpath.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// What a request may change; unset values keep the toolpath's directives, then the cell's
/// motion defaults. SI units; each number within its range (core/common/input_ranges.h).
struct PlanJobOptions {
  std::optional<double> feed_override;      ///< [m/s], kFeedRange: replaces every feed
  std::optional<double> tolerance;          ///< cornering tolerance of the tip [m]
  std::optional<double> angular_tolerance;  ///< of the tool axis [rad]
  std::optional<double> period;             ///< controller period [s], kPeriodRange
  std::optional<bool> adapt_feed;           ///< unset: the cell's (off)
  /// The paper's plan as programmed (MotionOptions::as_programmed); unset: off.
  std::optional<bool> as_programmed;
  /// Frame of the toolpath's poses, "base" or "workpiece"; unset: Toolpath::frame.
  std::optional<std::string> frame;
  /// The workpiece for this job (placement of the workpiece frame, collision mesh).
  WorkpieceOverride workpiece;
  bool validate = true;  ///< validate the samples (else plan and sample only)
  /// Limits: more waypoints or samples are ResourceExhaustedError.
  size_t max_waypoints = 1'000'000;
  size_t max_samples = 1'000'000;
  /// Samples per chunk handed to the sink, ≥ 1.
  size_t chunk_samples = 1000;
};

/// What a job knows before its first sample (after pass 1 over the toolpath).
struct PlanOutline {
  int input_waypoints = 0;  ///< poses of the input toolpath
  int moves = 0;            ///< linear moves planned (repeated poses dropped, chords joined)
  int repeated_poses = 0;   ///< input poses dropped as repeats of the one before
  /// Samples the job delivers and the duration [s]: exact when `exact`, else lower bounds
  /// (the feed schedule, planned as the job streams, may slow the path down; the summary
  /// has the final figures).
  size_t samples = 0;
  double duration = 0;
  bool exact = true;
};

/// What the job achieved, after the last chunk (trajectory.corners is empty: the corners
/// came with the chunks; trajectory.corner_count counts them).
struct PlanJobSummary {
  MotionOptions options;  ///< as resolved
  std::string frame;      ///< frame the poses were taken in
  TrajectorySummary trajectory;
  bool validated = false;
  ValidationSummary validation;  ///< when validated
  int plans = 1;                 ///< plans made (feed adaptation may make several)
  /// The planner's notes in toolpath order (by PlanNote::waypoint; at one waypoint, the
  /// walk's before the corner's), known only once the whole path is planned.
  std::vector<PlanNote> notes;
  /// Robot self-pairs the collision world does not check (mesh artefacts), by body name.
  std::vector<std::pair<std::string, std::string>> unchecked_pairs;
};

/// Receives a job's results in order: OnPlanned once, then OnSamples chunk by chunk, each
/// followed by OnEvents with the events complete by then that start up to that chunk's last
/// sample (an event still growing comes with a later chunk; none when not validating), then
/// OnSummary. Without feed adaptation the job plans as it samples (IncrementalPlanner): a
/// step of waypoints ahead of the samples, releasing the stretch behind them, and it
/// samples and validates block by block (kValidationBlock samples) while it delivers, so
/// it holds a few planning steps, a block and a chunk, not the plan or the trajectory. Feed
/// adaptation plans the whole path (several times) and holds that plan, not its samples. A
/// non-OK status from the sink (the client went away) stops the job and is returned by
/// RunPlanJob.
class PlanJobSink {
 public:
  virtual ~PlanJobSink() = default;
  /// Pass 1 is done: what follows; `summary` has the options, frame and whether the job
  /// validates (the rest is filled at the end).
  virtual absl::Status OnPlanned(const PlanOutline& outline, const PlanJobSummary& summary) = 0;
  /// Samples [first, first + samples.size()) of the trajectory (each names its move's
  /// source). With them: the tip positions (base frame [m]) of the next cleaned waypoints,
  /// up to the target of the last sample's move, so that the chunks together carry the
  /// commanded polyline; and the corners whose blends end before the last sample, final
  /// (TrajectorySummary::corners). The last chunk brings the rest of both.
  virtual absl::Status OnSamples(size_t first, std::span<const JointSample> samples,
                                 std::span<const Vector3> waypoint_positions,
                                 std::span<const CornerSummary> corners) = 0;
  /// Events complete and not yet delivered, in TrajectoryValidator's order; may be empty.
  virtual absl::Status OnEvents(std::span<const Event> events) = 0;
  virtual absl::Status OnSummary(const PlanJobSummary& summary) = 0;
};

/// The pipeline above as a job that runs a step at a time, so that a caller (the server)
/// can run each step on a worker thread of its choice and stop between steps while its
/// client is not reading, holding memory but no thread: Start does pass 1 (or, with feed
/// adaptation, the whole adaptation); each Step samples, validates and delivers the next
/// block (kValidationBlock samples when validating, a chunk otherwise) through a sink, and
/// the last one delivers the summary. The cell, the toolpath and the interrupt must outlive
/// the job.
class PlanJob {
 public:
  /// Options resolve as the command line does: cell.motion, then the toolpath's feed,
  /// tolerance and angular tolerance, then `options`. A toolpath in the workpiece frame is
  /// placed by options.workpiece.X_WP or the cell's workpiece. Collisions are checked
  /// against the cell's world, or a world with the workpiece replaced when
  /// options.workpiece is set.
  /// @returns InvalidArgumentError for bad options or a toolpath the planner rejects (naming
  ///          the value and the line); FailedPreconditionError for the workpiece frame on a
  ///          cell without a workpiece; ResourceExhaustedError above max_waypoints or
  ///          max_samples; DeadlineExceededError / CancelledError once `interrupt` fires.
  static absl::StatusOr<std::unique_ptr<PlanJob>> Start(const PreparedCell& cell,
                                                        const Toolpath& toolpath,
                                                        const PlanJobOptions& options,
                                                        const Interrupt& interrupt);
  ~PlanJob();
  PlanJob(const PlanJob&) = delete;
  PlanJob& operator=(const PlanJob&) = delete;

  /// What the job delivers (known after Start).
  const PlanOutline& outline() const;
  /// The options as resolved, the frame and whether the job validates; the rest is filled
  /// by the last Step.
  const PlanJobSummary& summary() const;

  /// Plans, samples, validates and hands the next block to `sink` (OnSamples chunk by chunk,
  /// each followed by OnEvents); the last step also calls OnSummary. Call it only while
  /// !done(). @returns the planner's errors, DeadlineExceededError / CancelledError once
  /// the interrupt fires (checked during planning, sampling and validation), or a sink's
  /// error as the sink returned it; after an error the job is done.
  absl::Status Step(PlanJobSink* sink);
  /// True once the summary was delivered (or a step failed).
  bool done() const;

 private:
  struct Impl;
  explicit PlanJob(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Runs a PlanJob to its end: Start, OnPlanned, then Step until done.
/// @returns OK after OnSummary; PlanJob::Start's and PlanJob::Step's errors.
absl::Status RunPlanJob(const PreparedCell& cell, const Toolpath& toolpath,
                        const PlanJobOptions& options, const Interrupt& interrupt,
                        PlanJobSink* sink);

}  // namespace cellpath::core
