#pragma once
/// Validation of a planned, sampled trajectory: joint limits (position with a margin,
/// velocity, acceleration, jerk), singularities (wrist, shoulder, elbow by name, and the
/// smallest singular value of the Jacobian), reachability, configuration changes, corner
/// deviations and, given a CollisionWorld, collisions and clearance along the motion with
/// nothing missed between samples. Violations are results: events with the move, the source
/// line, the joint or the two bodies, the worst value and its limit.

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/sampler.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {

enum class EventKind {
  kCollision,            ///< two bodies touch (error)
  kClearance,            ///< two bodies closer than the clearance margin (warning)
  kPositionLimit,        ///< beyond a joint's range (error) or inside its margin (warning)
  kVelocityLimit,        ///< |q̇| above the joint's limit (error)
  kAccelerationLimit,    ///< |q̈| above the joint's limit (error)
  kJerkLimit,            ///< |q⃛| above the joint's limit (error)
  kWristSingularity,     ///< axes 4 and 6 within the threshold of parallel (error)
  kShoulderSingularity,  ///< wrist centre within the threshold of axis 1 (error)
  kElbowSingularity,     ///< arm within the threshold of stretched or folded (error)
  kLowManipulability,    ///< smallest singular value of J below the threshold (error)
  kUnreachable,          ///< no IK solution within limits (error)
  /// The IK branch changes along a move: a warning when continuous (through a singularity,
  /// which is its own event), an error when a joint jumps (the robot would leave the path).
  kConfigurationChange,
  kDeviation,    ///< a corner leaves its tolerance (error)
  kFeedReduced,  ///< feed adaptation slowed a move down to hold the joint limits (warning)
};
inline constexpr int kEventKindCount = 14;

/// Stable lower-case name of an event kind ("collision", "velocity_limit", ...).
const char* EventKindName(EventKind kind);

enum class Severity { kError, kWarning };

struct Event {
  EventKind kind = EventKind::kCollision;
  Severity severity = Severity::kError;
  double t_start = 0, t_end = 0;  ///< [s]
  int move = 0;                   ///< index in the input toolpath of the move's target waypoint
  int source_line = 0;            ///< its line in the toolpath file (0: unknown)
  int joint = -1;                 ///< joint events: 0..5 chain, kDof + k mimic joint k; else −1
  std::string body_a, body_b;     ///< for collision and clearance
  double value = 0;               ///< worst value (SI: rad, rad/s, m, …; distances for bodies)
  double limit = 0;               ///< the limit it is compared with (same unit)
  Vector3 p_a = Vector3::Zero(), p_b = Vector3::Zero();  ///< witness points, world [m]
  std::string message;  ///< one sentence in the API's units (mm, deg)
};

struct ValidationOptions {
  /// [rad] per joint: warn this close to a position limit (0: no warning).
  std::array<double, kDof> position_margins{};
  double wrist_singularity = 5 * 0.017453292519943295;  ///< [rad]
  double shoulder_singularity = 0.05;                   ///< [m]
  double elbow_singularity = 5 * 0.017453292519943295;  ///< [rad]
  double min_singular_value = 0.01;  ///< of J with angular rows × 1 m (dimensionless)
  double clearance = 0.005;          ///< [m] clearance margin
  /// [m] the minimum clearance is measured exactly within these, stated as a bound beyond
  /// (ValidationSummary::clearance and self_clearance; see ClearanceHorizons).
  ClearanceHorizons clearance_horizons;
  /// Threads that sweep a block's motion for collisions, in [1, kMaxValidationThreads] (the
  /// calling thread is one; ValidateTrajectory refuses others, TrajectoryValidator takes the
  /// nearest bound). The motion is cut into pieces of at most kSweepPiece samples whatever the
  /// count, and their results are merged in order, so the report is the same on any number.
  int threads = 2;
};

/// The longest stretch of samples one collision sweep covers (consecutive pieces share a
/// sample): the unit the threads of ValidationOptions::threads share out.
inline constexpr size_t kSweepPiece = 256;
inline constexpr int kMaxValidationThreads = 16;

/// The minimum clearance of a group of pairs over the validated samples.
struct ClearanceSummary {
  /// The closest pair measured at the samples and its distance [m], 0 for a contact (also
  /// between samples); infinity when none was measured. Exact when `exact` (to 1% and
  /// 0.1 mm, the same for a plan and for its samples validated as a trajectory); otherwise
  /// only at_least is known.
  double distance = std::numeric_limits<double>::infinity();
  std::string body_a, body_b;
  bool exact = false;
  /// Every pair of the group is at least this far apart at every sample [m] (infinity:
  /// nothing checked).
  double at_least = std::numeric_limits<double>::infinity();
  double horizon = 0;  ///< [m] within which it is measured exactly
};

struct ValidationSummary {
  bool pass = true;  ///< no error events
  double cycle_time = 0;
  /// Largest tip deviation from the polyline over the reachable samples [m].
  double max_deviation = 0;
  /// Samples without an IK solution and the largest tip deviation among them [m]: where IK
  /// fails the robot does not follow the path, so these are stated apart from max_deviation
  /// rather than hidden (0 / 0 when every sample is reachable or without a plan).
  int unreachable_samples = 0;
  double max_unreachable_deviation = 0;
  double max_angular_deviation = 0;  ///< tool-axis deviation in blends [rad]
  /// The closest pair measured (either group's) and its distance, or 0 for a contact;
  /// infinity without collision checks. Exact only as `clearance` and `self_clearance` say.
  double min_clearance = 0;
  std::string clearance_body_a, clearance_body_b;
  /// The minimum clearance of the pairs with a body of the cell (workpiece, fixtures,
  /// environment), and of the robot's own pairs (link–link, link–tool).
  ClearanceSummary clearance, self_clearance;
  /// Worst ratio to each joint's limit: position as the fraction of the half range used
  /// (|q − mid| / half range; > 1 is outside), velocity, acceleration, jerk.
  std::array<double, kDof> position_ratio{}, velocity_ratio{}, acceleration_ratio{}, jerk_ratio{};
  std::array<int, kEventKindCount> counts{};
  int errors = 0, warnings = 0;
  size_t exact_collision_queries = 0, skipped_by_bound = 0, subdivisions = 0;
};

struct ValidationReport {
  std::vector<Event> events;  ///< in TrajectoryValidator's order (by start time first)
  ValidationSummary summary;
};

/// Where a sample of a joint trajectory without a plan came from, for the events' move and
/// line (e.g. as PlanToolpath reported them): −1 / 0 when unknown.
struct SampleOrigin {
  int move = -1;        ///< index in the input toolpath of the move's target waypoint
  int source_line = 0;  ///< its line in the toolpath file
};

/// Samples per validation block. Validation runs block by block (TrajectoryValidator), and
/// the collision sweep starts afresh at each block's first sample, so the whole-vector
/// functions below and a streaming job give the same events and summary.
inline constexpr size_t kValidationBlock = 1024;

/// Validates a trajectory block by block, so that a job that streams its samples keeps one
/// block in memory however long the trajectory is. ValidateTrajectory and
/// ValidateJointTrajectory run it over their whole vector. Events are handed out in order
/// (start time, then kind, errors first, joint, bodies, end) as soon as they are complete
/// and nothing found later can come before them.
class TrajectoryValidator {
 public:
  /// `plan` null: samples without a plan, whose moves and lines are their source_index and
  /// source_line (−1 / 0: unknown). `world` may be null (no
  /// collision checks), `interrupt` too. All must outlive the validator.
  TrajectoryValidator(const PlanContext& context, const MotionPlan* plan,
                      const CollisionWorld* world, const ValidationOptions& options,
                      const Interrupt* interrupt = nullptr);
  ~TrajectoryValidator();
  TrajectoryValidator(const TrajectoryValidator&) = delete;
  TrajectoryValidator& operator=(const TrajectoryValidator&) = delete;

  /// Validates `block`, the kValidationBlock samples after the previous block's (fewer in
  /// the last one; times strictly increasing, which the caller checks), and sets their
  /// flags. `next` is the sample after the block, null after the last: the jerk and the
  /// collision sweep of the block's last sample reach it, and a contact at its time flags it
  /// too. DeadlineExceededError / CancelledError once the interrupt (checked every 64
  /// samples and during the sweep) fires.
  absl::Status Validate(std::span<JointSample> block, JointSample* next);

  /// With an IncrementalPlanner's plan: after each PlanUntil, the notes it added (and,
  /// read from the plan, the blends it made), before their samples are validated. The
  /// constructor takes those of the plan as it is then.
  void AddPlanned(std::span<const PlanNote> notes);

  /// Appends the events complete so far that no later block can precede, in order.
  void TakeEvents(std::vector<Event>* events);

  /// After the last block: appends the remaining events and returns the summary (its counts
  /// cover every event, taken before or now).
  ValidationSummary Finish(std::vector<Event>* events);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Validates `samples` of `plan` (as SampleTrajectory made them) and sets their status
/// flags. `world` may be null (no collision checks). InvalidArgumentError when the samples
/// are empty or not sorted in time; DeadlineExceededError / CancelledError once `interrupt`
/// (may be null; checked every 64 samples and during the collision sweep) fires.
absl::StatusOr<ValidationReport> ValidateTrajectory(const MotionPlan& plan,
                                                    std::vector<JointSample>* samples,
                                                    const CollisionWorld* world,
                                                    const ValidationOptions& options,
                                                    const Interrupt* interrupt = nullptr);

/// A joint trajectory without the plan that made it: a controller's log, another planner's
/// output, or samples a client sends back. Only t and joints.q of each sample are required.
struct JointTrajectory {
  std::vector<JointSample> samples;   ///< t [s] strictly increasing, joints.q [rad]
  bool has_velocities = false;        ///< joints.v [rad/s] given; else differentiated from q
  bool has_accelerations = false;     ///< joints.a [rad/s²] given; else differentiated
  std::vector<SampleOrigin> origins;  ///< empty, or one per sample
};

/// Validates a joint trajectory as ValidateTrajectory validates a planned one, with what can
/// be known without a plan: joint position (with the margins), velocity, acceleration and
/// jerk limits (q̇ and q̈ by second-order finite differences on the sample times when not
/// given, jerk as the change of q̈ to the next sample), the named singularities and low
/// manipulability, configuration changes between consecutive samples (a warning, or an error
/// when a joint steps by more than 0.5 rad from one sample to the next), and, given `world`,
/// collisions and clearance along the motion with the joints moving linearly between samples
/// (CollisionChecker::CheckMotion, nothing missed between samples; not across a joint jump).
/// There is no commanded path, so no deviation, corner or unreachable events. Sets the
/// samples' configuration and status flags (and q̇, q̈ when derived).
/// `context` gives the robot, the IK solver (configurations, named singularities) and X_FT.
/// @returns InvalidArgumentError naming the sample (`samples[12].q[3] is not finite`) for
///          an empty trajectory, non-finite values, times not strictly increasing, or
///          origins of the wrong length; DeadlineExceededError / CancelledError as above.
absl::StatusOr<ValidationReport> ValidateJointTrajectory(const PlanContext& context,
                                                         JointTrajectory* trajectory,
                                                         const CollisionWorld* world,
                                                         const ValidationOptions& options,
                                                         const Interrupt* interrupt = nullptr);

/// The planned joint positions at time t, exactly (blend profile or path IK), following the
/// branch of `q_near` (a joint state close in time). False when t is in an unreachable stretch.
/// `move_hint`: a move near t (the search for t's move starts there).
bool PlannedJointsAt(const MotionPlan& plan, double t, const Joints& q_near, Joints* q,
                     int move_hint = 0);

}  // namespace cellpath::core
