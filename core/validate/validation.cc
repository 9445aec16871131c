#include "core/validate/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <tuple>

#include <Eigen/Eigenvalues>
#include "absl/strings/str_format.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

const char* const kEventKindNames[kEventKindCount] = {
    "collision",          "clearance",          "position_limit",    "velocity_limit",
    "acceleration_limit", "jerk_limit",         "wrist_singularity", "shoulder_singularity",
    "elbow_singularity",  "low_manipulability", "unreachable",       "configuration_change",
    "deviation",          "feed_reduced"};
static_assert(sizeof(kEventKindNames) / sizeof(kEventKindNames[0]) == kEventKindCount);

// Merges per-sample violations into events: one open event per key (kind, joint, pair),
// extended while consecutive samples violate, keeping the worst value.
class EventBuilder {
 public:
  EventBuilder(const MotionPlan& plan, const std::vector<JointSample>& samples,
               const std::vector<BodyInfo>* bodies)
      : plan_(plan), samples_(samples), bodies_(bodies) {}

  // Records that `sample` violates; `smaller_is_worse` for distances and margins.
  void Violation(size_t sample, EventKind kind, Severity severity, int joint, int body_a,
                 int body_b, double value, double limit, bool smaller_is_worse,
                 const Vector3& p_a = Vector3::Zero(), const Vector3& p_b = Vector3::Zero()) {
    const Key key{static_cast<int>(kind), joint, body_a, body_b};
    auto it = open_.find(key);
    if (it != open_.end() && it->second.last_sample + 1 >= sample) {
      Open& o = it->second;
      o.last_sample = sample;
      o.event.t_end = samples_[sample].t;
      const bool worse = smaller_is_worse ? value < o.event.value : value > o.event.value;
      if (worse) {
        o.event.value = value;
        o.event.p_a = p_a;
        o.event.p_b = p_b;
        o.worst_sample = sample;
      }
      // A later, more severe stretch upgrades the event.
      if (severity == Severity::kError) o.event.severity = Severity::kError;
      return;
    }
    if (it != open_.end()) Close(it);
    Open o;
    o.event.kind = kind;
    o.event.severity = severity;
    o.event.t_start = o.event.t_end = samples_[sample].t;
    o.event.joint = joint;
    o.event.value = value;
    o.event.limit = limit;
    o.event.p_a = p_a;
    o.event.p_b = p_b;
    o.body_a = body_a;
    o.body_b = body_b;
    o.first_sample = o.last_sample = o.worst_sample = sample;
    open_[key] = o;
  }

  void Add(Event event) { done_.push_back(std::move(event)); }

  std::vector<Event> Finish() {
    while (!open_.empty()) Close(open_.begin());
    std::vector<Event> events = std::move(done_);
    for (Event& e : events) Describe(&e);
    std::stable_sort(events.begin(), events.end(),
                     [](const Event& a, const Event& b) { return a.t_start < b.t_start; });
    return events;
  }

 private:
  using Key = std::tuple<int, int, int, int>;
  struct Open {
    Event event;
    int body_a = -1, body_b = -1;
    size_t first_sample = 0, last_sample = 0, worst_sample = 0;
  };

  void Close(std::map<Key, Open>::iterator it) {
    Open& o = it->second;
    // The move and line are those where the violation starts.
    const JointSample& s = samples_[o.first_sample];
    const PlanWaypoint& w = plan_.waypoints[plan_.moves[s.move].waypoint];
    o.event.move = w.source_index;
    o.event.source_line = w.source_line;
    if (bodies_ != nullptr && o.body_a >= 0) {
      o.event.body_a = (*bodies_)[o.body_a].name;
      o.event.body_b = (*bodies_)[o.body_b].name;
    }
    done_.push_back(o.event);
    open_.erase(it);
  }

  void Describe(Event* e) const {
    if (!e->message.empty()) return;
    const auto& joints = plan_.context.robot->joints();
    const std::string joint = e->joint >= 0 ? joints[e->joint].name : "";
    const std::string where =
        absl::StrFormat("move %d%s, t %.3f-%.3f s", e->move,
                        e->source_line > 0 ? absl::StrFormat(" (line %d)", e->source_line) : "",
                        e->t_start, e->t_end);
    switch (e->kind) {
      case EventKind::kCollision:
        e->message = absl::StrFormat("%s touches %s at %s", e->body_a, e->body_b, where);
        break;
      case EventKind::kClearance:
        e->message = absl::StrFormat("%s comes within %.3f mm of %s (margin %.3f mm) at %s",
                                     e->body_a, e->value * 1e3, e->body_b, e->limit * 1e3, where);
        break;
      case EventKind::kPositionLimit:
        e->message = absl::StrFormat("%s at %.3f deg, limit %.3f deg, at %s", joint,
                                     e->value * kDeg, e->limit * kDeg, where);
        break;
      case EventKind::kVelocityLimit:
        e->message = absl::StrFormat("%s speed %.2f deg/s exceeds %.2f deg/s at %s", joint,
                                     e->value * kDeg, e->limit * kDeg, where);
        break;
      case EventKind::kAccelerationLimit:
        e->message = absl::StrFormat("%s acceleration %.1f deg/s^2 exceeds %.1f deg/s^2 at %s",
                                     joint, e->value * kDeg, e->limit * kDeg, where);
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
        e->message =
            absl::StrFormat("smallest singular value of the Jacobian %.4f below %.4f at %s",
                            e->value, e->limit, where);
        break;
      case EventKind::kDeviation:
        e->message = absl::StrFormat("tip deviates %.4f mm from the path (tolerance %.4f mm) at %s",
                                     e->value * 1e3, e->limit * 1e3, where);
        break;
      default:
        e->message = where;
    }
  }

  const MotionPlan& plan_;
  const std::vector<JointSample>& samples_;
  const std::vector<BodyInfo>* bodies_;
  std::map<Key, Open> open_;
  std::vector<Event> done_;
};

// Point of line (p1, d1) closest to line (p2, d2) (d unit); p1 when parallel.
Vector3 ClosestPointOnLine(const Vector3& p1, const Vector3& d1, const Vector3& p2,
                           const Vector3& d2) {
  const Vector3 r = p1 - p2;
  const double b = d1.dot(d2), d = d1.dot(r), e = d2.dot(r);
  const double denominator = 1.0 - b * b;
  if (denominator < 1e-12) return p1;
  const double s = (b * e - d) / denominator;
  return p1 + s * d1;
}

double DistanceToLine(const Vector3& p, const Vector3& origin, const Vector3& direction) {
  const Vector3 r = p - origin;
  return (r - direction * direction.dot(r)).norm();
}

struct SingularityMeasures {
  double wrist = 0;     // angle between axes 4 and 6 [rad] (0 = parallel)
  double shoulder = 0;  // wrist centre distance to axis 1 [m]
  double elbow = 0;     // arm angle from stretched/folded [rad]
  double sigma_min = 0;
};

SingularityMeasures Measure(const RobotModel& robot, const Isometry3& X_FT, const Joints& q) {
  std::array<Isometry3, kDof> X;
  robot.JointFrames(q, &X);
  const auto& joints = robot.joints();
  std::array<Vector3, kDof> z, p;
  for (int i = 0; i < kDof; ++i) {
    // Joint i's axis rides on frame i − 1 (the frame after joint i is rotated about it, so
    // the axis is the same in frame i).
    z[i] = X[i].linear() * joints[i].axis;
    p[i] = X[i].translation();
  }
  SingularityMeasures m;
  const double c46 = std::abs(z[3].dot(z[5]));
  m.wrist = std::atan2(z[3].cross(z[5]).norm(), c46);
  const Vector3 W = ClosestPointOnLine(p[3], z[3], p[4], z[4]);
  m.shoulder = DistanceToLine(W, p[0], z[0]);
  const Vector3 a = (p[2] - p[1]) - z[1] * z[1].dot(p[2] - p[1]);
  const Vector3 b = (W - p[2]) - z[1] * z[1].dot(W - p[2]);
  const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
  m.elbow = std::min(angle, std::numbers::pi - angle);
  Jacobian J = robot.TcpJacobian(q, X_FT);  // angular rows × 1 m: same numbers
  const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(JtJ, Eigen::EigenvaluesOnly);
  m.sigma_min = std::sqrt(std::max(0.0, eigen.eigenvalues()[0]));
  return m;
}

struct MotionContext {
  const MotionPlan* plan;
  const std::vector<JointSample>* samples;
};

Joints StateAtTime(const void* context, double t) {
  const auto* c = static_cast<const MotionContext*>(context);
  const std::vector<JointSample>& samples = *c->samples;
  // The sample at or before t seeds the IK branch.
  auto it = std::upper_bound(samples.begin(), samples.end(), t,
                             [](double value, const JointSample& s) { return value < s.t; });
  const JointSample& near = it == samples.begin() ? samples.front() : *(it - 1);
  Joints q;
  if (!PlannedJointsAt(*c->plan, t, near.joints.q, &q)) q = near.joints.q;
  return q;
}

}  // namespace

const char* EventKindName(EventKind kind) { return kEventKindNames[static_cast<int>(kind)]; }

bool PlannedJointsAt(const MotionPlan& plan, double t, const Joints& q_near, Joints* q) {
  // Blends are sorted and disjoint: the last one starting at or before t is the only
  // candidate.
  auto after =
      std::upper_bound(plan.blends.begin(), plan.blends.end(), t,
                       [](double time, const CornerBlend& b) { return time < b.t_start(); });
  if (after != plan.blends.begin() && t <= (after - 1)->t_end()) {
    const CornerBlend& b = *(after - 1);
    Joints v, a;
    b.profile.Evaluate(t - b.t_start(), q, &v, &a);
    return true;
  }
  PathState path;
  int hint = 0;
  plan.EvaluatePath(t, &hint, &path);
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

absl::StatusOr<ValidationReport> ValidateTrajectory(const MotionPlan& plan,
                                                    std::vector<JointSample>* samples_ptr,
                                                    const CollisionWorld* world,
                                                    const ValidationOptions& options) {
  std::vector<JointSample>& samples = *samples_ptr;
  if (samples.empty()) return absl::InvalidArgumentError("the trajectory has no samples");
  for (size_t i = 1; i < samples.size(); ++i) {
    if (!(samples[i].t > samples[i - 1].t)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("samples[%zu].t must be after samples[%zu].t, got %g s after %g s", i,
                          i - 1, samples[i].t, samples[i - 1].t));
    }
  }
  const RobotModel& robot = *plan.context.robot;
  const auto& joints = robot.joints();
  const bool named_singularities = plan.context.ik->analytic();
  ValidationReport report;
  ValidationSummary& summary = report.summary;
  summary.cycle_time = samples.back().t - samples.front().t;
  summary.min_clearance = std::numeric_limits<double>::infinity();
  EventBuilder events(plan, samples, world != nullptr ? &world->bodies() : nullptr);

  for (size_t i = 0; i < samples.size(); ++i) {
    JointSample& s = samples[i];
    if (s.flags & kSampleUnreachable) continue;  // reported from the planner's notes
    for (int j = 0; j < kDof; ++j) {
      const JointLimits& l = joints[j].limits;
      const double q = s.joints.q[j], mid = 0.5 * (l.upper + l.lower);
      const double half = 0.5 * (l.upper - l.lower);
      summary.position_ratio[j] = std::max(summary.position_ratio[j], std::abs(q - mid) / half);
      if (q < l.lower - 1e-9 || q > l.upper + 1e-9) {
        events.Violation(i, EventKind::kPositionLimit, Severity::kError, j, -1, -1, q,
                         q < l.lower ? l.lower : l.upper, q < l.lower);
        s.flags |= kSampleJointLimit;
      } else if (const double margin = options.position_margins[j];
                 margin > 0 && (q < l.lower + margin || q > l.upper - margin)) {
        const bool low = q < l.lower + margin;
        events.Violation(i, EventKind::kPositionLimit, Severity::kWarning, j, -1, -1, q,
                         low ? l.lower : l.upper, low);
      }
      const double v = std::abs(s.joints.v[j]), a = std::abs(s.joints.a[j]);
      summary.velocity_ratio[j] = std::max(summary.velocity_ratio[j], v / l.velocity);
      summary.acceleration_ratio[j] = std::max(summary.acceleration_ratio[j], a / l.acceleration);
      if (v > l.velocity * (1 + 1e-9)) {
        events.Violation(i, EventKind::kVelocityLimit, Severity::kError, j, -1, -1, v, l.velocity,
                         false);
        s.flags |= kSampleJointLimit;
      }
      if (a > l.acceleration * (1 + 1e-9)) {
        events.Violation(i, EventKind::kAccelerationLimit, Severity::kError, j, -1, -1, a,
                         l.acceleration, false);
        s.flags |= kSampleJointLimit;
      }
      // Jerk: exact in blends (the profile's constant jerk), else the change of q̈ to the
      // next sample of the same linear section.
      double jerk = 0;
      if (s.blend >= 0) {
        const CornerBlend& b = plan.blends[s.blend];
        Joints qq, vv, aa, jj;
        b.profile.Evaluate(s.t - b.t_start(), &qq, &vv, &aa, &jj);
        jerk = std::abs(jj[j]);
      } else if (i + 1 < samples.size() && samples[i + 1].blend < 0 &&
                 samples[i + 1].move == s.move && !(samples[i + 1].flags & kSampleUnreachable)) {
        jerk = std::abs(samples[i + 1].joints.a[j] - s.joints.a[j]) / (samples[i + 1].t - s.t);
      }
      summary.jerk_ratio[j] = std::max(summary.jerk_ratio[j], jerk / l.jerk);
      if (jerk > l.jerk * (1 + 1e-9)) {
        events.Violation(i, EventKind::kJerkLimit, Severity::kError, j, -1, -1, jerk, l.jerk,
                         false);
        s.flags |= kSampleJointLimit;
      }
    }
    const SingularityMeasures m = Measure(robot, plan.context.X_FT, s.joints.q);
    bool named = false;
    if (named_singularities) {
      if (m.wrist < options.wrist_singularity) {
        events.Violation(i, EventKind::kWristSingularity, Severity::kError, -1, -1, -1, m.wrist,
                         options.wrist_singularity, true);
        named = true;
      }
      if (m.shoulder < options.shoulder_singularity) {
        events.Violation(i, EventKind::kShoulderSingularity, Severity::kError, -1, -1, -1,
                         m.shoulder, options.shoulder_singularity, true);
        named = true;
      }
      if (m.elbow < options.elbow_singularity) {
        events.Violation(i, EventKind::kElbowSingularity, Severity::kError, -1, -1, -1, m.elbow,
                         options.elbow_singularity, true);
        named = true;
      }
    }
    if (!named && m.sigma_min < options.min_singular_value) {
      events.Violation(i, EventKind::kLowManipulability, Severity::kError, -1, -1, -1, m.sigma_min,
                       options.min_singular_value, true);
      named = true;
    }
    if (named) s.flags |= kSampleSingularity;
    // Corner deviation (straight sections are exact by construction and measured too).
    const double tolerance = plan.options.tolerance;
    summary.max_deviation = std::max(summary.max_deviation, s.deviation);
    if (s.deviation > tolerance) {
      events.Violation(i, EventKind::kDeviation, Severity::kError, -1, -1, -1, s.deviation,
                       tolerance, false);
      s.flags |= kSampleDeviation;
    }
  }
  for (const CornerBlend& b : plan.blends) {
    summary.max_deviation = std::max(summary.max_deviation, b.deviation);
    summary.max_angular_deviation = std::max(summary.max_angular_deviation, b.angular_deviation);
  }

  // The planner's findings: unreachable stretches, branch changes, corners out of tolerance.
  for (const PlanNote& note : plan.notes) {
    Event e;
    e.move = note.waypoint;
    e.source_line = note.source_line;
    e.message = note.message;
    switch (note.kind) {
      case PlanNoteKind::kUnreachable:
        e.kind = EventKind::kUnreachable;
        break;
      case PlanNoteKind::kConfigurationChange:
        e.kind = EventKind::kConfigurationChange;
        e.severity = Severity::kWarning;
        break;
      case PlanNoteKind::kJointJump:
        e.kind = EventKind::kConfigurationChange;
        e.value = note.value;
        break;
      case PlanNoteKind::kToleranceNotMet:
        e.kind = EventKind::kDeviation;
        e.value = note.value;
        e.limit = plan.options.tolerance;
        break;
      case PlanNoteKind::kFeedReduced:
        e.kind = EventKind::kFeedReduced;
        e.severity = Severity::kWarning;
        e.value = note.value;
        break;
      case PlanNoteKind::kDroppedPose:
        continue;
    }
    // The time span: the samples of that move.
    bool found = false;
    for (const JointSample& s : samples) {
      if (note.move < 0 || s.move != note.move) continue;
      if (note.kind == PlanNoteKind::kUnreachable && !(s.flags & kSampleUnreachable)) continue;
      if (!found) e.t_start = s.t;
      e.t_end = s.t;
      found = true;
    }
    events.Add(std::move(e));
  }

  if (world != nullptr) {
    // The motion is swept between consecutive samples, except across a joint jump (a
    // discontinuous branch change, reported as configuration_change): there is no motion
    // to sweep, and subdividing it would report every pair in the jump's reach.
    constexpr double kJumpBetweenSamples = 0.5;  // [rad] in one sample step
    MotionContext context{&plan, &samples};
    MotionCheckResult result;
    CollisionChecker checker(*world);
    std::vector<CheckedState> states;
    states.reserve(samples.size());
    auto check_run = [&] {
      if (states.empty()) return;
      MotionCheckResult run;
      checker.CheckMotion(states, &StateAtTime, &context, options.clearance, &run);
      result.exact_queries += run.exact_queries;
      result.skipped_by_bound += run.skipped_by_bound;
      result.subdivisions += run.subdivisions;
      result.findings.insert(result.findings.end(), run.findings.begin(), run.findings.end());
      if (run.closest.body_a >= 0 &&
          (result.closest.body_a < 0 || run.closest.distance < result.closest.distance)) {
        result.closest = run.closest;
      }
      states.clear();
    };
    for (const JointSample& s : samples) {
      if (s.flags & kSampleUnreachable) {
        check_run();
        continue;
      }
      if (!states.empty() &&
          (s.joints.q - states.back().q).cwiseAbs().maxCoeff() > kJumpBetweenSamples) {
        check_run();
      }
      states.push_back({s.t, s.joints.q});
    }
    check_run();
    summary.exact_collision_queries = result.exact_queries;
    summary.skipped_by_bound = result.skipped_by_bound;
    summary.subdivisions = result.subdivisions;
    if (result.closest.body_a >= 0) {
      summary.min_clearance = result.closest.distance;
      summary.clearance_body_a = world->bodies()[result.closest.body_a].name;
      summary.clearance_body_b = world->bodies()[result.closest.body_b].name;
    }
    for (const MotionCheckResult::Finding& f : result.findings) {
      auto it = std::upper_bound(samples.begin(), samples.end(), f.t,
                                 [](double value, const JointSample& s) { return value < s.t; });
      const size_t i = it == samples.begin() ? 0 : static_cast<size_t>(it - samples.begin()) - 1;
      const bool contact = f.contact.distance <= 0;
      events.Violation(i, contact ? EventKind::kCollision : EventKind::kClearance,
                       contact ? Severity::kError : Severity::kWarning, -1, f.contact.body_a,
                       f.contact.body_b, f.contact.distance, contact ? 0.0 : options.clearance,
                       true, f.contact.p_a, f.contact.p_b);
      samples[i].flags |= contact ? kSampleCollision : kSampleClearance;
    }
  }

  report.events = events.Finish();
  for (const Event& e : report.events) {
    ++summary.counts[static_cast<int>(e.kind)];
    if (e.severity == Severity::kError) {
      ++summary.errors;
    } else {
      ++summary.warnings;
    }
  }
  summary.pass = summary.errors == 0;
  return report;
}

}  // namespace cellpath::core
