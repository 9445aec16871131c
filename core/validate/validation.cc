#include "core/validate/validation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <thread>
#include <tuple>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/common/input_ranges.h"
#include "core/validate/singularity.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

const char* const kEventKindNames[kEventKindCount] = {
    "collision",          "clearance",          "position_limit",    "velocity_limit",
    "acceleration_limit", "jerk_limit",         "wrist_singularity", "shoulder_singularity",
    "elbow_singularity",  "low_manipulability", "unreachable",       "configuration_change",
    "deviation",          "feed_reduced"};
static_assert(sizeof(kEventKindNames) / sizeof(kEventKindNames[0]) == kEventKindCount);

void Describe(const RobotModel& robot, Event* e) {
  if (!e->message.empty()) return;
  // Chain joints 0..5, then mimic joints kDof + k (RobotModel::FrameJointName).
  const std::string joint =
      e->joint >= 0 && e->joint < robot.frame_count() ? robot.FrameJointName(e->joint) : "";
  const std::string line = e->source_line > 0 ? absl::StrFormat(" (line %d)", e->source_line) : "";
  const std::string where =
      e->move >= 0
          ? absl::StrFormat("move %d%s, t %.3f-%.3f s", e->move, line, e->t_start, e->t_end)
          : absl::StrFormat("t %.3f-%.3f s%s", e->t_start, e->t_end, line);
  switch (e->kind) {
    case EventKind::kCollision:
      e->message = absl::StrFormat("%s touches %s at %s", e->body_a, e->body_b, where);
      break;
    case EventKind::kClearance:
      e->message = absl::StrFormat("%s comes within %.3f mm of %s (margin %.3f mm) at %s",
                                   e->body_a, e->value * 1e3, e->body_b, e->limit * 1e3, where);
      break;
    case EventKind::kPositionLimit:
      e->message = absl::StrFormat("%s at %.3f deg, limit %.3f deg, at %s", joint, e->value * kDeg,
                                   e->limit * kDeg, where);
      break;
    case EventKind::kVelocityLimit:
      e->message = absl::StrFormat("%s speed %.2f deg/s exceeds %.2f deg/s at %s", joint,
                                   e->value * kDeg, e->limit * kDeg, where);
      break;
    case EventKind::kAccelerationLimit:
      e->message = absl::StrFormat("%s acceleration %.1f deg/s^2 exceeds %.1f deg/s^2 at %s", joint,
                                   e->value * kDeg, e->limit * kDeg, where);
      break;
    case EventKind::kJerkLimit:
      e->message = absl::StrFormat("%s jerk %.0f deg/s^3 exceeds %.0f deg/s^3 at %s", joint,
                                   e->value * kDeg, e->limit * kDeg, where);
      break;
    case EventKind::kWristSingularity:
      e->message = absl::StrFormat(
          "wrist singularity: axes 4 and 6 %.2f deg from parallel (threshold %.2f deg) at %s",
          e->value * kDeg, e->limit * kDeg, where);
      break;
    case EventKind::kShoulderSingularity:
      e->message = absl::StrFormat(
          "shoulder singularity: wrist centre %.1f mm from axis 1 (threshold %.1f mm) at %s",
          e->value * 1e3, e->limit * 1e3, where);
      break;
    case EventKind::kElbowSingularity:
      e->message = absl::StrFormat(
          "elbow singularity: arm %.2f deg from stretched or folded (threshold %.2f deg) at %s",
          e->value * kDeg, e->limit * kDeg, where);
      break;
    case EventKind::kLowManipulability:
      e->message = absl::StrFormat("smallest singular value of the Jacobian %.4f below %.4f at %s",
                                   e->value, e->limit, where);
      break;
    case EventKind::kDeviation:
      e->message = absl::StrFormat("tip deviates %.4f mm from the path (tolerance %.4f mm) at %s",
                                   e->value * 1e3, e->limit * 1e3, where);
      break;
    case EventKind::kConfigurationChange:
      // Only samples without a plan come here (the planner's notes carry a message).
      e->message =
          e->severity == Severity::kError
              ? absl::StrFormat("joint jump of %.1f deg between two samples at %s", e->value * kDeg,
                                where)
              : absl::StrFormat("the configuration (shoulder/elbow/wrist) changes at %s", where);
      break;
    case EventKind::kUnreachable:
      // The planner's notes carry their own message; this is a sample whose pose the
      // planner's walk found reachable but the sampler's IK did not.
      e->message = absl::StrFormat("no IK solution within joint limits at %s", where);
      break;
    default:
      e->message = where;
  }
}

// The order of events: by start time, then kind, errors before warnings, joint, bodies,
// end, move and message. A total order, so that the list does not depend on which block
// found which event first.
bool EventBefore(const Event& a, const Event& b) {
  return std::tie(a.t_start, a.kind, a.severity, a.joint, a.body_a, a.body_b, a.t_end, a.move,
                  a.message) < std::tie(b.t_start, b.kind, b.severity, b.joint, b.body_a, b.body_b,
                                        b.t_end, b.move, b.message);
}

// A joint's velocity, acceleration or jerk excess is one event across gaps shorter than this
// [s], so that the number of events does not depend on the sampling period (a dense path
// breaks a limit at every corner: one event per stretch, not per sample run).
constexpr double kLimitMergeGap = 0.05;

bool MergedAcrossGaps(EventKind kind) {
  return kind == EventKind::kVelocityLimit || kind == EventKind::kAccelerationLimit ||
         kind == EventKind::kJerkLimit;
}

// Merges per-sample violations into events: one open event per key (kind, joint, pair),
// extended while consecutive samples violate (joint velocity, acceleration and jerk: while
// they violate again within kLimitMergeGap), keeping the worst value. Samples are named by
// their index in the trajectory; the builder keeps what it needs of them (time, move), so
// the samples themselves may be gone by the time an event closes.
class EventBuilder {
 public:
  // `plan` null: samples without a plan, whose moves and lines are their own source_index
  // and source_line (−1 / 0: unknown).
  EventBuilder(const RobotModel& robot, const MotionPlan* plan, const std::vector<BodyInfo>* bodies)
      : robot_(robot), plan_(plan), bodies_(bodies) {}

  // Records that sample `index` (`s`) violates; `smaller_is_worse` for distances and margins.
  void Violation(size_t index, const JointSample& s, EventKind kind, Severity severity, int joint,
                 int body_a, int body_b, double value, double limit, bool smaller_is_worse,
                 const Vector3& p_a = Vector3::Zero(), const Vector3& p_b = Vector3::Zero()) {
    const Key key{static_cast<int>(kind), joint, body_a, body_b};
    auto it = open_.find(key);
    if (it != open_.end() &&
        (it->second.last_sample + 1 >= index ||
         (MergedAcrossGaps(kind) && s.t - it->second.event.t_end <= kLimitMergeGap))) {
      Open& o = it->second;
      o.last_sample = std::max(o.last_sample, index);
      o.event.t_end = std::max(o.event.t_end, s.t);
      const bool worse = smaller_is_worse ? value < o.event.value : value > o.event.value;
      if (worse) {
        o.event.value = value;
        o.event.p_a = p_a;
        o.event.p_b = p_b;
      }
      // A later, more severe stretch upgrades the event.
      if (severity == Severity::kError) o.event.severity = Severity::kError;
      return;
    }
    if (it != open_.end()) Close(it);
    Open o;
    o.event.kind = kind;
    o.event.severity = severity;
    o.event.t_start = o.event.t_end = s.t;
    o.event.joint = joint;
    o.event.value = value;
    o.event.limit = limit;
    o.event.p_a = p_a;
    o.event.p_b = p_b;
    o.body_a = body_a;
    o.body_b = body_b;
    o.last_sample = index;
    // The move and line are those where the violation starts (taken now: the plan may not
    // keep them until the event closes).
    if (plan_ != nullptr) {
      const PlanWaypoint& w = plan_->waypoint(plan_->move(s.move).waypoint);
      o.event.move = w.source_index;
      o.event.source_line = w.source_line;
    } else {
      o.event.move = s.source_index;
      o.event.source_line = s.source_line;
    }
    open_[key] = o;
  }

  // An event complete as it is (the planner's notes).
  void Add(Event event) { done_.push_back(std::move(event)); }

  // Closes the open events that no violation at sample `next_index` (at time next_t) or
  // later can extend.
  void CloseBefore(size_t next_index, double next_t) {
    for (auto it = open_.begin(); it != open_.end();) {
      const Open& o = it->second;
      const bool mergeable = MergedAcrossGaps(static_cast<EventKind>(std::get<0>(it->first)));
      if (o.last_sample + 1 < next_index &&
          !(mergeable && next_t - o.event.t_end <= kLimitMergeGap)) {
        it = Close(it);
      } else {
        ++it;
      }
    }
  }

  // Earliest start of the open events (infinity when none).
  double OpenStart() const {
    double start = std::numeric_limits<double>::infinity();
    for (const auto& [key, o] : open_) start = std::min(start, o.event.t_start);
    return start;
  }

  // Appends the closed events that start before `bound`, described and in order.
  void Emit(double bound, std::vector<Event>* out) {
    const auto ready = std::stable_partition(done_.begin(), done_.end(),
                                             [&](const Event& e) { return e.t_start < bound; });
    const size_t first = out->size();
    for (auto it = done_.begin(); it != ready; ++it) {
      Describe(robot_, &*it);
      out->push_back(std::move(*it));
    }
    done_.erase(done_.begin(), ready);
    std::sort(out->begin() + static_cast<std::ptrdiff_t>(first), out->end(), EventBefore);
  }

  // Closes every event and appends all that are left.
  void Finish(std::vector<Event>* out) {
    while (!open_.empty()) Close(open_.begin());
    Emit(std::numeric_limits<double>::infinity(), out);
  }

 private:
  using Key = std::tuple<int, int, int, int>;
  struct Open {
    Event event;
    int body_a = -1, body_b = -1;
    size_t last_sample = 0;
  };

  std::map<Key, Open>::iterator Close(std::map<Key, Open>::iterator it) {
    Open& o = it->second;
    if (bodies_ != nullptr && o.body_a >= 0) {
      o.event.body_a = (*bodies_)[o.body_a].name;
      o.event.body_b = (*bodies_)[o.body_b].name;
    }
    done_.push_back(std::move(o.event));
    return open_.erase(it);
  }

  const RobotModel& robot_;
  const MotionPlan* plan_;
  const std::vector<BodyInfo>* bodies_;
  std::map<Key, Open> open_;
  std::vector<Event> done_;
};

struct MotionContext {
  const MotionPlan* plan;
  std::span<const JointSample> samples;  // the block being swept
};

Joints StateAtTime(const void* context, double t) {
  const auto* c = static_cast<const MotionContext*>(context);
  const std::span<const JointSample> samples = c->samples;
  // The sample at or before t seeds the IK branch.
  auto it = std::upper_bound(samples.begin(), samples.end(), t,
                             [](double value, const JointSample& s) { return value < s.t; });
  const JointSample& near = it == samples.begin() ? samples.front() : *(it - 1);
  Joints q;
  if (!PlannedJointsAt(*c->plan, t, near.joints.q, &q, near.move)) q = near.joints.q;
  return q;
}

}  // namespace

const char* EventKindName(EventKind kind) { return kEventKindNames[static_cast<int>(kind)]; }

bool PlannedJointsAt(const MotionPlan& plan, double t, const Joints& q_near, Joints* q,
                     int move_hint) {
  // Blends are sorted and disjoint in the plan's nominal time: the last one starting at or
  // before x is the only candidate.
  double x, x_dot, x_ddot;
  plan.DomainTime(t, &x, &x_dot, &x_ddot);
  auto after =
      std::upper_bound(plan.blends.begin(), plan.blends.end(), x,
                       [](double time, const CornerBlend& b) { return time < b.t_start(); });
  if (after != plan.blends.begin() && x <= (after - 1)->t_end()) {
    const CornerBlend& b = *(after - 1);
    Joints v, a;
    b.profile.Evaluate(x - b.t_start(), q, &v, &a);
    return true;
  }
  PathState path;
  plan.EvaluatePathAt(x, x_dot, x_ddot, &move_hint, &path);
  Isometry3 X_BT = Isometry3::Identity();
  X_BT.linear() = path.R;
  X_BT.translation() = path.p;
  IkSolution solution;
  if (!plan.context.ik->SolveNearest(X_BT * plan.context.X_FT.inverse(), q_near, &solution)) {
    return false;
  }
  *q = solution.q;
  return true;
}

namespace {

// A joint step above this between consecutive samples is a jump [rad]: no motion to sweep.
constexpr double kJumpBetweenSamples = 0.5;

absl::Status CheckSampleTimes(const std::vector<JointSample>& samples) {
  if (samples.empty()) return absl::InvalidArgumentError("the trajectory has no samples");
  for (size_t i = 1; i < samples.size(); ++i) {
    if (!(samples[i].t > samples[i - 1].t)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("samples[%zu].t must be after samples[%zu].t, got %g s after %g s", i,
                          i - 1, samples[i].t, samples[i - 1].t));
    }
  }
  return absl::OkStatus();
}

}  // namespace

struct TrajectoryValidator::Impl {
  Impl(const PlanContext& context_in, const MotionPlan* plan_in, const CollisionWorld* world_in,
       const ValidationOptions& options_in, const Interrupt* interrupt_in)
      : context(context_in),
        plan(plan_in),
        world(world_in),
        options(options_in),
        interrupt(interrupt_in),
        events(*context_in.robot, plan_in, world_in != nullptr ? &world_in->bodies() : nullptr),
        poller(interrupt_in, 64) {
    summary.min_clearance = std::numeric_limits<double>::infinity();
    if (world != nullptr) {
      const int threads = std::clamp(options.threads, 1, kMaxValidationThreads);
      for (int i = 0; i < threads; ++i)
        checkers.push_back(std::make_unique<CollisionChecker>(*world));
      states.reserve(kValidationBlock + 1);
    }
    if (plan != nullptr) AddPlanned(plan->notes);
  }

  // The blends made since the last call (their deviations) and `new_notes`, merged by move
  // into the notes not closed yet.
  void AddPlanned(std::span<const PlanNote> new_notes) {
    const int end = plan->first_blend + static_cast<int>(plan->blends.size());
    for (int b = std::max(blends_seen, plan->first_blend); b < end; ++b) {
      summary.max_deviation = std::max(summary.max_deviation, plan->blend(b).deviation);
      summary.max_angular_deviation =
          std::max(summary.max_angular_deviation, plan->blend(b).angular_deviation);
    }
    blends_seen = std::max(blends_seen, end);
    const auto by_move = [](const NoteEvent& a, const NoteEvent& b) { return a.move < b.move; };
    const size_t old = notes.size();
    for (const PlanNote& note : new_notes) {
      // Dropped poses and the program's own notes are the plan's notes, not findings.
      if (note.kind == PlanNoteKind::kDroppedPose || note.kind == PlanNoteKind::kProgram) continue;
      notes.push_back(NoteEvent(note, *plan));
    }
    const auto first_new = notes.begin() + static_cast<std::ptrdiff_t>(old);
    std::stable_sort(first_new, notes.end(), by_move);
    std::inplace_merge(notes.begin() + static_cast<std::ptrdiff_t>(first_open_note), first_new,
                       notes.end(), by_move);
  }

  // A planner's note as an event, its time span the samples of its move (the unreachable
  // ones for an unreachable stretch); when no sample falls there, the move's start.
  struct NoteEvent {
    NoteEvent(const PlanNote& note, const MotionPlan& plan) : move(note.move) {
      event.move = note.waypoint;
      event.source_line = note.source_line;
      event.message = note.message;
      unreachable = note.kind == PlanNoteKind::kUnreachable;
      switch (note.kind) {
        case PlanNoteKind::kUnreachable:
          event.kind = EventKind::kUnreachable;
          break;
        case PlanNoteKind::kConfigurationChange:
          event.kind = EventKind::kConfigurationChange;
          event.severity = Severity::kWarning;
          break;
        case PlanNoteKind::kJointJump:
          event.kind = EventKind::kConfigurationChange;
          event.value = note.value;
          break;
        case PlanNoteKind::kToleranceNotMet:
          event.kind = EventKind::kDeviation;
          event.value = note.value;
          event.limit = plan.options.tolerance;
          break;
        case PlanNoteKind::kFeedReduced:
          event.kind = EventKind::kFeedReduced;
          event.severity = Severity::kWarning;
          event.value = note.value;
          // The schedule's stretch: its times are known (real time), not its samples'.
          if (note.last_move >= 0) {
            event.t_start = note.slowdown.t_begin;
            event.t_end = note.slowdown.t_end;
            found = fixed = true;
            return;
          }
          break;
        case PlanNoteKind::kDroppedPose:
        case PlanNoteKind::kProgram:
          break;
      }
      if (move >= 0) event.t_start = event.t_end = plan.waypoint(move).time;
    }
    Event event;
    int move = -1;
    bool unreachable = false;
    bool found = false;  // a sample of its span was seen (t_start is that sample's)
    bool fixed = false;  // its span is its own (a feed schedule's slow-down)
  };

  void Sample(size_t index, JointSample& s, const JointSample* after);
  bool UpdateNotes(const JointSample& s);
  void CloseNotesBefore(int move);
  double NotesStart() const;
  absl::Status Sweep(std::span<JointSample> block, JointSample* next);
  void Take(std::vector<Event>* out, size_t first);

  const PlanContext& context;
  const MotionPlan* plan;
  const CollisionWorld* world;
  ValidationOptions options;
  const Interrupt* interrupt;
  EventBuilder events;
  InterruptPoller poller;
  std::vector<std::unique_ptr<CollisionChecker>> checkers;  // one per sweeping thread
  std::vector<CheckedState> states;                         // of the block being swept
  // The pieces of the block's runs (first state, count, continues the piece before: shares
  // its first state with that one's last), and each piece's result.
  struct Piece {
    size_t first = 0, count = 0;
    bool continues = false;
  };
  std::vector<Piece> pieces;
  std::vector<MotionCheckResult> piece_results;
  Contact closest;                             // over every run; body_a −1 until one is found
  std::array<ClearanceMinimum, 2> clearances;  // over every run: cell pairs, the robot's own
  ValidationSummary summary;
  size_t next_index = 0;  // samples validated so far
  // Time of the first sample, and of the next sample to validate (after the last block: of
  // the last sample): the bound of TakeEvents and the end of the cycle time.
  double first_t = 0, last_t = 0;
  // The previous block's last sample, for the checks that look one sample back.
  bool has_previous = false;
  Joints previous_q = Joints::Zero();
  Configuration previous_configuration;
  // The planner's notes, by move; [0, first_open_note) are closed (events added).
  std::vector<NoteEvent> notes;
  size_t first_open_note = 0;
  int blends_seen = 0;   // the plan's blends [0, blends_seen) are in the summary
  bool monotone = true;  // the samples' moves never decreased so far
  int last_move = std::numeric_limits<int>::min();
};

void TrajectoryValidator::Impl::Sample(size_t i, JointSample& s, const JointSample* after) {
  const RobotModel& robot = *context.robot;
  const auto& joints = robot.joints();
  const bool noted_unreachable = plan != nullptr && !notes.empty() && UpdateNotes(s);
  if (s.flags & kSampleUnreachable) {
    ++summary.unreachable_samples;
    if (plan != nullptr) {
      summary.max_unreachable_deviation = std::max(summary.max_unreachable_deviation, s.deviation);
    }
    // Reported from the planner's notes (a move the walk marked unreachable has one, on it
    // or on its unreachable waypoint); an unreachable sample on a move the walk passed, that
    // no note covers, is an event of its own, so that no unreachable pose passes.
    if (plan != nullptr && !noted_unreachable && plan->move(s.move).reachable) {
      events.Violation(i, s, EventKind::kUnreachable, Severity::kError, -1, -1, -1, 1.0, 0.0,
                       false);
    }
    return;
  }
  for (int j = 0; j < kDof; ++j) {
    const JointLimits& l = joints[j].limits;
    const double q = s.joints.q[j], mid = 0.5 * (l.upper + l.lower);
    const double half = 0.5 * (l.upper - l.lower);
    summary.position_ratio[j] = std::max(summary.position_ratio[j], std::abs(q - mid) / half);
    if (q < l.lower - 1e-9 || q > l.upper + 1e-9) {
      events.Violation(i, s, EventKind::kPositionLimit, Severity::kError, j, -1, -1, q,
                       q < l.lower ? l.lower : l.upper, q < l.lower);
      s.flags |= kSampleJointLimit;
    } else if (const double margin = options.position_margins[j];
               margin > 0 && (q < l.lower + margin || q > l.upper - margin)) {
      const bool low = q < l.lower + margin;
      events.Violation(i, s, EventKind::kPositionLimit, Severity::kWarning, j, -1, -1, q,
                       low ? l.lower : l.upper, low);
    }
    const double v = std::abs(s.joints.v[j]), a = std::abs(s.joints.a[j]);
    summary.velocity_ratio[j] = std::max(summary.velocity_ratio[j], v / l.velocity);
    summary.acceleration_ratio[j] = std::max(summary.acceleration_ratio[j], a / l.acceleration);
    if (v > l.velocity * (1 + 1e-9)) {
      events.Violation(i, s, EventKind::kVelocityLimit, Severity::kError, j, -1, -1, v, l.velocity,
                       false);
      s.flags |= kSampleJointLimit;
    }
    if (a > l.acceleration * (1 + 1e-9)) {
      events.Violation(i, s, EventKind::kAccelerationLimit, Severity::kError, j, -1, -1, a,
                       l.acceleration, false);
      s.flags |= kSampleJointLimit;
    }
    // Jerk: exact in blends (the profile's constant jerk), else the change of q̈ to the
    // next sample of the same linear section; without a plan, to the next sample.
    double jerk = 0;
    if (plan == nullptr) {
      if (after != nullptr) jerk = std::abs(after->joints.a[j] - s.joints.a[j]) / (after->t - s.t);
    } else if (s.blend >= 0) {
      double x, x_dot, x_ddot, x_dddot;
      plan->DomainTime(s.t, &x, &x_dot, &x_ddot, &x_dddot);
      JointState state;
      Joints jj;
      plan->BlendStateAt(plan->blend(s.blend), x, x_dot, x_ddot, x_dddot, &state, &jj);
      jerk = std::abs(jj[j]);
    } else if (after != nullptr && after->blend < 0 && after->move == s.move &&
               !(after->flags & kSampleUnreachable)) {
      jerk = std::abs(after->joints.a[j] - s.joints.a[j]) / (after->t - s.t);
    }
    summary.jerk_ratio[j] = std::max(summary.jerk_ratio[j], jerk / l.jerk);
    if (jerk > l.jerk * (1 + 1e-9)) {
      events.Violation(i, s, EventKind::kJerkLimit, Severity::kError, j, -1, -1, jerk, l.jerk,
                       false);
      s.flags |= kSampleJointLimit;
    }
  }
  // Mimic joints' position limits on m·q_master + o, as events of joint kDof + k.
  const std::vector<MimicJoint>& mimics = robot.mimic_joints();
  for (size_t k = 0; k < mimics.size(); ++k) {
    const MimicJoint& mimic = mimics[k];
    if (!mimic.has_position_limits) continue;
    const double q = robot.MimicPosition(static_cast<int>(k), s.joints.q);
    if (q < mimic.lower - 1e-9 || q > mimic.upper + 1e-9) {
      events.Violation(i, s, EventKind::kPositionLimit, Severity::kError,
                       kDof + static_cast<int>(k), -1, -1, q,
                       q < mimic.lower ? mimic.lower : mimic.upper, q < mimic.lower);
      s.flags |= kSampleJointLimit;
    }
  }
  const SingularityMeasures m = MeasureSingularities(robot, context.X_FT, s.joints.q);
  const unsigned singular = Singularities(m, context.ik->family(), options);
  const bool named = singular != 0;
  if (singular & kSingularWrist) {
    events.Violation(i, s, EventKind::kWristSingularity, Severity::kError, -1, -1, -1, m.wrist,
                     options.wrist_singularity, true);
  }
  if (singular & kSingularShoulder) {
    events.Violation(i, s, EventKind::kShoulderSingularity, Severity::kError, -1, -1, -1,
                     m.shoulder, options.shoulder_singularity, true);
  }
  if (singular & kSingularElbow) {
    events.Violation(i, s, EventKind::kElbowSingularity, Severity::kError, -1, -1, -1, m.elbow,
                     options.elbow_singularity, true);
  }
  if (singular & kSingularManipulability) {
    events.Violation(i, s, EventKind::kLowManipulability, Severity::kError, -1, -1, -1, m.sigma_min,
                     options.min_singular_value, true);
  }
  if (named) s.flags |= kSampleSingularity;
  if (plan == nullptr) {
    // Branch changes between samples: continuous (a warning; the singularity it passes is
    // its own event) or a jump (an error: the robot would leave the path).
    if (has_previous) {
      const double step = (s.joints.q - previous_q).cwiseAbs().maxCoeff();
      if (step > kJumpBetweenSamples) {
        events.Violation(i, s, EventKind::kConfigurationChange, Severity::kError, -1, -1, -1, step,
                         kJumpBetweenSamples, false);
        s.flags |= kSampleConfigurationChange;
      } else if (!(s.configuration == previous_configuration)) {
        events.Violation(i, s, EventKind::kConfigurationChange, Severity::kWarning, -1, -1, -1,
                         step, kJumpBetweenSamples, false);
        s.flags |= kSampleConfigurationChange;
      }
    }
    return;
  }
  // Corner deviation (straight sections are exact by construction and measured too).
  const double tolerance = plan->options.tolerance;
  summary.max_deviation = std::max(summary.max_deviation, s.deviation);
  if (s.deviation > tolerance) {
    events.Violation(i, s, EventKind::kDeviation, Severity::kError, -1, -1, -1, s.deviation,
                     tolerance, false);
    s.flags |= kSampleDeviation;
  }
}

// Extends the notes of the sample's move over it; true when one of them is an unreachable
// note that covers the sample.
bool TrajectoryValidator::Impl::UpdateNotes(const JointSample& s) {
  if (s.move < last_move) monotone = false;
  last_move = s.move;
  if (monotone) CloseNotesBefore(s.move);
  const auto first = std::lower_bound(notes.begin(), notes.end(), s.move,
                                      [](const NoteEvent& n, int move) { return n.move < move; });
  const auto last = std::upper_bound(first, notes.end(), s.move,
                                     [](int move, const NoteEvent& n) { return move < n.move; });
  bool unreachable = false;
  for (auto it = first; it != last; ++it) {
    if (it->fixed || (it->unreachable && !(s.flags & kSampleUnreachable))) continue;
    if (!it->found) it->event.t_start = s.t;
    it->event.t_end = s.t;
    it->found = true;
    unreachable = unreachable || it->unreachable;
  }
  return unreachable;
}

void TrajectoryValidator::Impl::CloseNotesBefore(int move) {
  while (first_open_note < notes.size() && notes[first_open_note].move < move) {
    events.Add(notes[first_open_note++].event);
  }
}

double TrajectoryValidator::Impl::NotesStart() const {
  double start = std::numeric_limits<double>::infinity();
  for (size_t k = first_open_note; k < notes.size(); ++k) {
    start = std::min(start, notes[k].event.t_start);
    // With monotone moves, a note beyond the current move is not found yet and its start
    // (its move's) is no earlier than the notes after it.
    if (monotone && notes[k].move > last_move) break;
  }
  return start;
}

absl::Status TrajectoryValidator::Impl::Sweep(std::span<JointSample> block, JointSample* next) {
  // The motion is swept between consecutive samples, except across a joint jump (a
  // discontinuous branch change, reported as configuration_change): there is no motion to
  // sweep, and subdividing it would report every pair in the jump's reach. With a plan the
  // states between samples are the planned ones; without, the joints move linearly. The
  // block's last run reaches the next block's first sample. Each run is cut into pieces of
  // at most kSweepPiece states, swept on the validator's threads and merged in order.
  states.clear();
  pieces.clear();
  size_t run_first = 0;
  const auto end_run = [&] {
    const size_t end = states.size();
    for (size_t first = run_first; first + 1 < end || (first == run_first && first < end);) {
      const size_t count = std::min(kSweepPiece, end - first);
      pieces.push_back({first, count, first != run_first});
      if (first + count == end) break;
      first += count - 1;  // the next piece starts at this one's last state
    }
    run_first = end;
  };
  const auto add = [&](const JointSample& s) {
    if (s.flags & kSampleUnreachable) {
      end_run();
      return false;
    }
    if (states.size() > run_first &&
        (s.joints.q - states.back().q).cwiseAbs().maxCoeff() > kJumpBetweenSamples) {
      end_run();
    }
    states.push_back({s.t, s.joints.q});
    return true;
  };
  bool last_added = false;
  for (const JointSample& s : block) last_added = add(s);
  if (next != nullptr && last_added && !(next->flags & kSampleUnreachable) &&
      (next->joints.q - states.back().q).cwiseAbs().maxCoeff() <= kJumpBetweenSamples) {
    states.push_back({next->t, next->joints.q});
  }
  end_run();

  const MotionContext motion_context{plan, block};
  if (piece_results.size() < pieces.size()) piece_results.resize(pieces.size());
  std::atomic<size_t> next_piece{0};
  const auto sweep = [&](CollisionChecker* checker) {
    for (size_t p; (p = next_piece.fetch_add(1, std::memory_order_relaxed)) < pieces.size();) {
      const Piece& piece = pieces[p];
      checker->CheckMotion(std::span<const CheckedState>(states).subspan(piece.first, piece.count),
                           plan != nullptr ? &StateAtTime : nullptr, &motion_context,
                           options.clearance, &piece_results[p], interrupt,
                           options.clearance_horizons);
    }
  };
  const size_t helpers = std::min(checkers.size(), pieces.size()) - (pieces.empty() ? 0 : 1);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < helpers; ++i) threads.emplace_back(sweep, checkers[i + 1].get());
  sweep(checkers[0].get());
  for (std::thread& thread : threads) thread.join();

  std::vector<MotionCheckResult::Finding> findings;
  for (size_t p = 0; p < pieces.size(); ++p) {
    const MotionCheckResult& run = piece_results[p];
    summary.exact_collision_queries += run.exact_queries;
    summary.skipped_by_bound += run.skipped_by_bound;
    summary.subdivisions += run.subdivisions;
    // A piece that continues another starts at that one's last state, already reported.
    const double after =
        pieces[p].continues ? states[pieces[p].first].t : -std::numeric_limits<double>::infinity();
    for (const MotionCheckResult::Finding& f : run.findings) {
      if (f.t > after) findings.push_back(f);
    }
    if (run.closest.body_a >= 0 &&
        (closest.body_a < 0 || run.closest.distance < closest.distance)) {
      closest = run.closest;
    }
    for (int g = 0; g < 2; ++g) {
      const ClearanceMinimum& r = g == 0 ? run.clearance : run.self_clearance;
      ClearanceMinimum& all = clearances[g];
      // The smallest of the runs is exact when it is exact in its run: every other run
      // proved its pairs beyond it (within the resolution) or beyond the horizon.
      if (r.closest.body_a >= 0 &&
          (all.closest.body_a < 0 || r.closest.distance < all.closest.distance)) {
        all.closest = r.closest;
        all.exact = r.exact;
      }
      all.at_least = std::min(all.at_least, r.at_least);
    }
  }
  if (interrupt != nullptr) {
    if (absl::Status status = interrupt->Check("collision check"); !status.ok()) return status;
  }
  for (const MotionCheckResult::Finding& f : findings) {
    size_t i = block.size();  // `next`
    if (next == nullptr || f.t < next->t) {
      auto it = std::upper_bound(block.begin(), block.end(), f.t,
                                 [](double value, const JointSample& s) { return value < s.t; });
      i = it == block.begin() ? 0 : static_cast<size_t>(it - block.begin()) - 1;
    }
    JointSample& s = i < block.size() ? block[i] : *next;
    const bool contact = f.contact.distance <= 0;
    events.Violation(next_index + i, s, contact ? EventKind::kCollision : EventKind::kClearance,
                     contact ? Severity::kError : Severity::kWarning, -1, f.contact.body_a,
                     f.contact.body_b, f.contact.distance, contact ? 0.0 : options.clearance, true,
                     f.contact.p_a, f.contact.p_b);
    s.flags |= contact ? kSampleCollision : kSampleClearance;
  }
  return absl::OkStatus();
}

void TrajectoryValidator::Impl::Take(std::vector<Event>* out, size_t first) {
  for (size_t k = first; k < out->size(); ++k) {
    const Event& e = (*out)[k];
    ++summary.counts[static_cast<int>(e.kind)];
    if (e.severity == Severity::kError) {
      ++summary.errors;
    } else {
      ++summary.warnings;
    }
  }
}

TrajectoryValidator::TrajectoryValidator(const PlanContext& context, const MotionPlan* plan,
                                         const CollisionWorld* world,
                                         const ValidationOptions& options,
                                         const Interrupt* interrupt)
    : impl_(std::make_unique<Impl>(context, plan, world, options, interrupt)) {}

TrajectoryValidator::~TrajectoryValidator() = default;

absl::Status TrajectoryValidator::Validate(std::span<JointSample> block, JointSample* next) {
  Impl& m = *impl_;
  if (block.empty()) return absl::OkStatus();
  if (m.next_index == 0) m.first_t = block.front().t;
  m.last_t = next != nullptr ? next->t : block.back().t;
  for (size_t i = 0; i < block.size(); ++i) {
    if (absl::Status status = m.poller.Poll("validation"); !status.ok()) return status;
    JointSample& s = block[i];
    m.Sample(m.next_index + i, s, i + 1 < block.size() ? &block[i + 1] : next);
    m.has_previous = true;
    m.previous_q = s.joints.q;
    m.previous_configuration = s.configuration;
  }
  if (m.world != nullptr) {
    if (absl::Status status = m.Sweep(block, next); !status.ok()) return status;
  }
  m.next_index += block.size();
  m.events.CloseBefore(m.next_index, m.last_t);
  return absl::OkStatus();
}

void TrajectoryValidator::AddPlanned(std::span<const PlanNote> notes) {
  if (impl_->plan != nullptr) impl_->AddPlanned(notes);
}

void TrajectoryValidator::TakeEvents(std::vector<Event>* events) {
  Impl& m = *impl_;
  // Nothing found later starts before the next sample, an open event or an open note.
  double bound = m.next_index == 0 ? -std::numeric_limits<double>::infinity() : m.last_t;
  bound = std::min({bound, m.events.OpenStart(), m.NotesStart()});
  const size_t first = events->size();
  m.events.Emit(bound, events);
  m.Take(events, first);
}

ValidationSummary TrajectoryValidator::Finish(std::vector<Event>* events) {
  Impl& m = *impl_;
  m.CloseNotesBefore(std::numeric_limits<int>::max());
  const size_t first = events->size();
  m.events.Finish(events);
  m.Take(events, first);
  ValidationSummary& summary = m.summary;
  summary.cycle_time = m.last_t - m.first_t;
  if (m.closest.body_a >= 0) {
    summary.min_clearance = m.closest.distance;
    summary.clearance_body_a = m.world->bodies()[m.closest.body_a].name;
    summary.clearance_body_b = m.world->bodies()[m.closest.body_b].name;
  }
  for (int g = 0; g < 2; ++g) {
    const ClearanceMinimum& c = m.clearances[g];
    ClearanceSummary& out = g == 0 ? summary.clearance : summary.self_clearance;
    out.horizon = g == 0 ? m.options.clearance_horizons.cell : m.options.clearance_horizons.self;
    if (m.world == nullptr) continue;
    out.at_least = c.at_least;
    if (c.closest.body_a < 0) continue;
    out.distance = c.closest.distance;
    out.exact = c.exact;
    out.body_a = m.world->bodies()[c.closest.body_a].name;
    out.body_b = m.world->bodies()[c.closest.body_b].name;
  }
  summary.pass = summary.errors == 0;
  return summary;
}

namespace {

// Runs a TrajectoryValidator over the samples of `plan` in blocks of kValidationBlock.
absl::StatusOr<ValidationReport> ValidateInBlocks(const MotionPlan& plan,
                                                  std::vector<JointSample>& samples,
                                                  const CollisionWorld* world,
                                                  const ValidationOptions& options,
                                                  const Interrupt* interrupt) {
  TrajectoryValidator validator(plan.context, &plan, world, options, interrupt);
  ValidationReport report;
  for (size_t first = 0; first < samples.size(); first += kValidationBlock) {
    const size_t n = std::min(kValidationBlock, samples.size() - first);
    JointSample* next = first + n < samples.size() ? &samples[first + n] : nullptr;
    if (absl::Status s = validator.Validate(std::span<JointSample>(&samples[first], n), next);
        !s.ok()) {
      return s;
    }
    validator.TakeEvents(&report.events);
  }
  report.summary = validator.Finish(&report.events);
  return report;
}

}  // namespace

absl::StatusOr<ValidationReport> ValidateTrajectory(const MotionPlan& plan,
                                                    std::vector<JointSample>* samples,
                                                    const CollisionWorld* world,
                                                    const ValidationOptions& options,
                                                    const Interrupt* interrupt) {
  if (absl::Status status = CheckSampleTimes(*samples); !status.ok()) return status;
  if (options.threads < 1 || options.threads > kMaxValidationThreads) {
    return absl::InvalidArgumentError(absl::StrFormat("threads must be in [1, %d], got %d",
                                                      kMaxValidationThreads, options.threads));
  }
  return ValidateInBlocks(plan, *samples, world, options, interrupt);
}

}  // namespace cellpath::core
