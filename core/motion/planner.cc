#include "core/motion/planner.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <Eigen/LU>
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/input_ranges.h"
#include "core/motion/corner_blend.h"
#include "core/motion/dense_curve.h"
#include "core/motion/feed_limits.h"
#include "core/motion/ik_walk.h"
#include "core/motion/planner_internal.h"
#include "core/motion/reversal_rest.h"
#include "core/motion/waypoint_cleaning.h"

namespace cellpath::core {
namespace {

using planner_internal::Line;

constexpr double kDeg = std::numbers::pi / 180.0;
// Shortest move accepted, as a fraction of the path's duration: 45 units in the last place
// of a double, so that the waypoints' times, the blends' ends and the samples between them
// stay distinct.
constexpr double kTimeResolution = 1e-14;
// Slow-downs to a feed above this fraction of the programmed one are not noted.
constexpr double kNotedSlowdown = 0.99;

// An option in SI, checked against its range and reported in `unit` (the API's).
absl::Status CheckOption(double value, const InputRange& range, const InputUnit& unit,
                         const char* name) {
  return CheckInputRange(value / unit.si_per_unit, range, unit,
                         absl::StrCat("MotionOptions.", name));
}

absl::Status ValidateOptions(const MotionOptions& o) {
  for (const absl::Status& s : {
           CheckOption(o.feed, kFeedRange, kUnitMmPerS, "feed"),
           CheckOption(o.tolerance, kToleranceRange, kUnitMm, "tolerance"),
           CheckOption(o.angular_tolerance, kAngularToleranceRange, kUnitDeg, "angular_tolerance"),
           CheckOption(o.angular_feed, kAngularFeedRange, kUnitDegPerS, "angular_feed"),
           CheckOption(o.path_acceleration, kPathAccelerationRange, kUnitMmPerS2,
                       "path_acceleration"),
           CheckOption(o.path_jerk, kPathJerkRange, kUnitMmPerS3, "path_jerk"),
           CheckOption(o.angular_acceleration, kAngularAccelerationRange, kUnitDegPerS2,
                       "angular_acceleration"),
           CheckOption(o.angular_jerk, kAngularJerkRange, kUnitDegPerS3, "angular_jerk"),
           CheckOption(o.period, kPeriodRange, kUnitS, "period"),
       }) {
    if (!s.ok()) return s;
  }
  if (o.feed_override) {
    if (absl::Status s = CheckOption(*o.feed_override, kFeedRange, kUnitMmPerS, "feed_override");
        !s.ok()) {
      return s;
    }
  }
  if (o.planning_threads < 1 || o.planning_threads > 16) {
    return absl::InvalidArgumentError(
        absl::StrCat("planning_threads must be in [1, 16], got ", o.planning_threads));
  }
  return absl::OkStatus();
}

// Waypoints the incremental planner appends per step: enough corners for the threads (a
// step blends about this many), few enough that the stretch it keeps stays small.
constexpr int kStepWaypoints = 1024;

// Sequences the steps (planner.h): pass 1 over a WaypointCleaner of its own; pass 2 with
// another cleaner, the BranchWalker and a CornerBlender per stretch, then the feed schedule.
class Planner {
 public:
  Planner(const PlanContext& context, const MotionOptions& options, const Interrupt* interrupt)
      : interrupt_(interrupt), walker_(&plan_, context.q_home, interrupt) {
    plan_.context = context;
    plan_.options = options;
    plan_.scheduled = !options.as_programmed;
  }

  // Pass 1 over the whole toolpath: checks the options and every pose and move, counts the
  // cleaned waypoints and makes the feed profile (its ramps need the path's fastest tip
  // speed and tool rotation, its length the total nominal time). Keeps nothing per waypoint.
  absl::Status Outline(const Toolpath& toolpath) {
    if (absl::Status s = ValidateOptions(plan_.options); !s.ok()) return s;
    if (plan_.context.robot == nullptr || plan_.context.ik == nullptr) {
      return absl::InvalidArgumentError("plan context has no robot or IK solver");
    }
    toolpath_ = &toolpath;
    WaypointCleaner cleaner(toolpath, plan_.context, plan_.options, plan_.scheduled);
    PlanWaypoint previous, current;
    const Waypoint *previous_source = nullptr, *source = nullptr;
    // τ̇ = 1 is full feed on every move; the ramp's limits in τ units come from the fastest
    // tip speed and the fastest tool rotation of the path, so no move exceeds the path's
    // acceleration and jerk during the ramps.
    double tip_speed = 0, angular_speed = 0, tau = 0;
    // The shortest move, for the check of the time resolution below.
    double shortest = std::numeric_limits<double>::infinity();
    int shortest_waypoint = 0, shortest_line = 0;
    int count = 0;
    // Where the path comes to rest (as programmed, the feed profile's runs end there).
    std::vector<FeedStop> stops;
    double dwell = 0;
    InterruptPoller poller(interrupt_, 256);
    for (;;) {
      if (absl::Status s = poller.Poll("planning"); !s.ok()) return s;
      absl::StatusOr<bool> more = cleaner.Next(&current, &source, nullptr);
      if (!more.ok()) return more.status();
      if (!*more) break;
      if (count > 0) {
        absl::StatusOr<LinearMove> m =
            cleaner.MakeMove(previous, *previous_source, current, *source, count);
        if (!m.ok()) return m.status();
        tip_speed = std::max(tip_speed, m->length / m->duration);
        angular_speed = std::max(angular_speed, m->rotation_angle / m->duration);
        tau += m->duration;
        if (m->duration < shortest) {
          shortest = m->duration;
          shortest_waypoint = current.source_index;
          shortest_line = current.source_line;
        }
      }
      if (current.stop != StopKind::kNone) {
        dwell += current.dwell;
        if (!plan_.scheduled) stops.push_back({tau, current.dwell});
      }
      previous = current;
      previous_source = source;
      ++count;
    }
    if (count < 2) {
      return absl::InvalidArgumentError(absl::StrCat(
          toolpath.source, ": a toolpath needs at least two distinct poses, got ", count));
    }
    const MotionOptions& o = plan_.options;
    double acceleration = std::numeric_limits<double>::infinity(), jerk = acceleration;
    if (tip_speed > 0) {
      acceleration = o.path_acceleration / tip_speed;
      jerk = o.path_jerk / tip_speed;
    }
    if (angular_speed > 0) {
      acceleration = std::min(acceleration, o.angular_acceleration / angular_speed);
      jerk = std::min(jerk, o.angular_jerk / angular_speed);
    }
    if (plan_.scheduled) {
      // The geometry is planned at the programmed feeds (x = τ); the schedule makes the
      // ramps and the slow-downs.
      plan_.feed = FeedProfile::Identity(tau);
      plan_.schedule = FeedSchedule(ScheduleWindow(*plan_.context.robot, o));
      limits_ = FeedLimitBuilder(plan_.context, o);
    } else {
      plan_.feed = FeedProfile(tau, acceleration, jerk, stops);
    }
    plan_.dwell = dwell;
    plan_.waypoint_count = count;
    plan_.dropped_poses = cleaner.dropped();
    cleaner_.emplace(toolpath, plan_.context, plan_.options, plan_.scheduled);
    // A plan exists only with a finite, positive duration (the input ranges keep it so; this
    // guards the arithmetic that derives it).
    const double duration = plan_.feed.duration();
    if (!(std::isfinite(tau) && tau > 0 && std::isfinite(duration) && duration > 0)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: the path's duration is not finite and > 0 (%g s at the programmed feeds, %g s "
          "with the ramps)",
          toolpath.source, tau, duration));
    }
    // Every move must last long enough to be told apart in time from its neighbours at the
    // end of the path: its blends, samples and walk need distinct times (a move of 1e-11 s
    // in a plan of 1e7 s is below the resolution of a double there).
    if (shortest < kTimeResolution * duration) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: the move to waypoint %d%s lasts %g s, too short to resolve in a path of %g s "
          "(at least %g of it): lower its feed or join it to its neighbours",
          toolpath.source, shortest_waypoint, Line(shortest_line), shortest, duration,
          kTimeResolution));
    }
    return absl::OkStatus();
  }

  // Pass 2, step by step: appends waypoints and moves, walks the anchors that have their
  // lookahead, blends the corners whose moves are walked, until samples before `t` are final
  // (covered() > t) or the path is planned to its end.
  absl::Status PlanUntil(double t) {
    const int n = plan_.waypoint_count;
    const auto geometry_done = [&] { return walker_.walked() == n && blended_ >= n - 1; };
    while (!(covered() > t)) {
      if (!geometry_done()) {
        // A whole plan is made in one step (the same plan: no step depends on the next).
        const int step = std::isinf(t) ? n : kStepWaypoints;
        if (absl::Status s = Append(step); !s.ok()) return s;
        const int walk_to =
            end_ == n ? n : std::max(walker_.walked(), end_ - BranchWalker::kLookaheadMoves - 1);
        if (absl::Status s = walker_.WalkAnchors(walk_to); !s.ok()) return s;
        // A corner needs its two moves walked; with the schedule, the dense curve's knot
        // after it needs the move after those too (dense_curve.h).
        const int walked = walker_.walked();
        const int blend_to = walked == n ? n - 1 : walked - (plan_.scheduled ? 2 : 1);
        if (absl::Status s = BlendCorners(std::min(blend_to, n - 1)); !s.ok()) return s;
      }
      if (!plan_.scheduled) {
        if (geometry_done()) break;
        continue;
      }
      // The schedule's limits up to the last corner blended (its blend included), or to the
      // end; then its passes, committing what the path ahead can no longer change.
      const bool done = geometry_done();
      if (absl::Status s = Check(); !s.ok()) return s;
      limits_.AppendUntil(plan_, done ? n - 1 : blended_ - 1, &plan_.schedule);
      plan_.schedule.Plan(done);
      NoteSlowdowns();
      if (done) break;
    }
    return absl::OkStatus();
  }

  // Samples at times before this are final (+∞ once the whole path is planned).
  double covered() const {
    const int n = plan_.waypoint_count;
    if (plan_.scheduled) {
      // Samples wait for the note of a slow-down stretch they are in (a stretch is at most
      // 5 s long), so that a streaming job's validation has it before their samples.
      const double covered = plan_.schedule.covered();
      return plan_.schedule.slowdown_open()
                 ? std::min(covered, plan_.schedule.slowdown_begin_time())
                 : covered;
    }
    if (walker_.walked() == n && blended_ >= n - 1) return std::numeric_limits<double>::infinity();
    if (end_ == 0) return -std::numeric_limits<double>::infinity();  // nothing planned yet
    return plan_.waypoint(blended_ - 1).time;
  }

  // Drops the waypoints, moves and blends that no sample (or sweep between samples) at `t`
  // or later needs, nor the planning still to come.
  void Release(double t) {
    if (plan_.scheduled) {
      // The geometry is in nominal time: release what comes before the nominal time of t.
      double real = t, x_dot, x_ddot;
      if (!plan_.schedule.finished()) real = std::min(real, plan_.schedule.covered());
      plan_.schedule.Evaluate(real, &t, &x_dot, &x_ddot);
      plan_.schedule.Release(real);
    }
    auto after = std::lower_bound(plan_.waypoints.begin(), plan_.waypoints.end(), t,
                                  [](const PlanWaypoint& w, double time) { return w.time < time; });
    // The move containing t starts at the waypoint before `after`; a blend there may reach
    // into the move before it.
    const int local = static_cast<int>(after - plan_.waypoints.begin()) - 2;
    const int keep =
        std::min({plan_.first_waypoint + local, blended_ - 1, walker_.walked() - 1, end_ - 1});
    const int drop = keep - plan_.first_waypoint;
    if (drop > 0) {
      plan_.waypoints.erase(plan_.waypoints.begin(), plan_.waypoints.begin() + drop);
      plan_.moves.erase(plan_.moves.begin(), plan_.moves.begin() + drop);
      sources_.erase(sources_.begin(), sources_.begin() + drop);
      plan_.first_waypoint = keep;
    }
    size_t blends = 0;
    while (blends < plan_.blends.size() && plan_.blends[blends].t_end() < t) ++blends;
    plan_.blends.erase(plan_.blends.begin(),
                       plan_.blends.begin() + static_cast<std::ptrdiff_t>(blends));
    plan_.first_blend += static_cast<int>(blends);
  }

  MotionPlan& plan() { return plan_; }
  const MotionPlan& plan() const { return plan_; }
  // Blends made so far (the global index of the next one).
  int blends_made() const { return plan_.first_blend + static_cast<int>(plan_.blends.size()); }

 private:
  // Appends up to `count` cleaned waypoints and the moves to them, with their nominal and
  // real times (τ summed in path order, as pass 1 summed it).
  absl::Status Append(int count) {
    const int n = plan_.waypoint_count;
    const int stop = std::min(n, end_ + count);
    plan_.waypoints.reserve(plan_.waypoints.size() + static_cast<size_t>(stop - end_));
    plan_.moves.reserve(plan_.moves.size() + static_cast<size_t>(stop - end_));
    InterruptPoller poller(interrupt_, 256);
    for (; end_ < stop; ++end_) {
      if (absl::Status s = poller.Poll("planning"); !s.ok()) return s;
      PlanWaypoint w;
      const Waypoint* source = nullptr;
      absl::StatusOr<bool> more = cleaner_->Next(&w, &source, &plan_.notes);
      if (!more.ok()) return more.status();
      if (!*more) return absl::InternalError("the toolpath has fewer waypoints than outlined");
      if (end_ > 0) {
        absl::StatusOr<LinearMove> m =
            cleaner_->MakeMove(plan_.waypoints.back(), *sources_.back(), w, *source, end_);
        if (!m.ok()) return m.status();
        tau_ += m->duration;
        m->joined_deviation = w.joined_deviation;
        m->joined_angular_deviation = w.joined_angular_deviation;
        plan_.moves.push_back(*m);
      }
      w.tau = tau_;
      w.time = plan_.feed.TimeAt(w.tau);
      plan_.waypoints.push_back(w);
      sources_.push_back(source);
    }
    return absl::OkStatus();
  }

  // Local index (into plan_.waypoints, plan_.moves) of global waypoint or move i.
  int L(int i) const { return i - plan_.first_waypoint; }

  // What a range of corners produced besides its blends.
  struct CornerOutput {
    std::vector<PlanNote> notes;
    absl::Status status;
  };

  // Blends corners [first, last) (global) into their slots (slots[k − first], made[k −
  // first] set when corner k got a blend); stops early once *stop is set (another range
  // failed) or the interrupt fires. Reads the plan, writes only its own slots and *out:
  // ranges run in parallel.
  void BlendRange(const CornerBlender& blender, int first, int last, int slot0,
                  const std::atomic<bool>* stop, CornerBlend* slots, char* made,
                  CornerOutput* out) {
    for (int k = first; k < last; ++k) {
      if (stop->load(std::memory_order_relaxed)) return;
      if (absl::Status s = Check(); !s.ok()) {
        out->status = s;
        return;
      }
      if (made[k - slot0] != 0) continue;  // made by the dense curve's knots
      if (!plan_.moves[L(k - 1)].reachable || !plan_.moves[L(k)].reachable) continue;
      // A stop is not blended: the tool comes to rest there.
      if (plan_.waypoints[L(k)].stop != StopKind::kNone) continue;
      bool blended = false;
      if (absl::Status s = blender.Blend(k, &slots[k - slot0], &blended, &out->notes); !s.ok()) {
        out->status = s;
        return;
      }
      made[k - slot0] = blended ? 1 : 0;
    }
  }

  // Blends corners [blended_, last) (global). The corners are independent (each reads the
  // moves, waypoints, anchors and feed, and its blend stays within half of each neighbouring
  // move): ranges of them are blended on planning_threads threads, each into the corners'
  // own slots appended to plan_.blends, which are then compacted in order: the sequential
  // result, with no second copy of the blends.
  absl::Status BlendCorners(int last) {
    const int first = blended_;
    const int corners = std::max(0, last - first);
    if (corners == 0) return absl::OkStatus();
    const int threads = corners < 64 ? 1 : plan_.options.planning_threads;
    const size_t base = plan_.blends.size();
    plan_.blends.resize(base + static_cast<size_t>(corners));
    std::vector<char> made(static_cast<size_t>(corners), 0);  // char: distinct per thread
    std::vector<CornerOutput> outputs(static_cast<size_t>(threads));
    std::atomic<bool> stop{false};
    CornerBlend* slots = plan_.blends.data() + base;
    const CornerBlender blender(plan_, walker_, toolpath_->source);
    if (plan_.scheduled) {
      // The dense curve's knots, in path order (each decision needs the one before it).
      for (int k = first; k < last; ++k) {
        if (absl::Status s = Check(); !s.ok()) return s;
        // Rests at reversals (reversal_rest.h), corner k's and the next one's, which the knot
        // in move k needs: a rest is decided once, from the corner's own moves.
        for (int c = k; c <= std::min(k + 1, plan_.move_count() - 1); ++c) {
          if (c <= rests_decided_) continue;
          PlanWaypoint& w = plan_.waypoints[L(c)];
          const Rest rest =
              w.stop == StopKind::kNone ? RestAt(blender, c, link_started_) : Rest::kNone;
          if (rest != Rest::kNone) w.stop = StopKind::kExactStop;
          link_started_ = rest == Rest::kLinkStart;
          rests_decided_ = c;
        }
        bool by_knot = false;
        curve_.Decide(blender, k, plan_.move_count(), &slots[k - first], &by_knot);
        made[static_cast<size_t>(k - first)] = by_knot ? 1 : 0;
      }
    }
    const auto run = [&](int t) {
      CornerOutput& out = outputs[static_cast<size_t>(t)];
      BlendRange(blender, first + corners * t / threads, first + corners * (t + 1) / threads, first,
                 &stop, slots, made.data(), &out);
      if (!out.status.ok()) stop.store(true, std::memory_order_relaxed);
    };
    std::vector<std::thread> workers;
    workers.reserve(static_cast<size_t>(threads - 1));
    for (int t = 1; t < threads; ++t) workers.emplace_back(run, t);
    run(0);
    for (std::thread& w : workers) w.join();
    for (CornerOutput& out : outputs) {
      if (!out.status.ok()) return out.status;
    }
    size_t kept = base;
    for (size_t c = 0; c < made.size(); ++c) {
      if (made[c] != 0) plan_.blends[kept++] = std::move(plan_.blends[base + c]);
    }
    plan_.blends.resize(kept);
    for (CornerOutput& out : outputs) {
      plan_.notes.insert(plan_.notes.end(), std::make_move_iterator(out.notes.begin()),
                         std::make_move_iterator(out.notes.end()));
    }
    blended_ = last;
    return absl::OkStatus();
  }

  absl::Status Check() const {
    return interrupt_ == nullptr ? absl::OkStatus() : interrupt_->Check("planning");
  }

  // The kept waypoint whose move contains nominal time x (the first kept one before them).
  int MoveAtNominal(double x) const {
    auto it = std::upper_bound(plan_.waypoints.begin(), plan_.waypoints.end(), x,
                               [](double time, const PlanWaypoint& w) { return time < w.time; });
    const int local = std::max(0, static_cast<int>(it - plan_.waypoints.begin()) - 1);
    return std::min(plan_.first_waypoint + local, plan_.move_count() - 1);
  }

  // Where a nominal time is on the path, for a slow-down note (read while the move is kept).
  struct PathPlace {
    int move = 0;
    int source_index = 0, source_line = 0;  // of the move's target waypoint
    double feed = 0;                        // [m/s]; 0 for a pure re-orientation
    double angular_rate = 0;                // [rad/s] at the programmed feed
  };
  PathPlace Locate(double x) const {
    PathPlace place;
    place.move = MoveAtNominal(x);
    const LinearMove& m = plan_.move(place.move);
    const PlanWaypoint& w = plan_.waypoint(place.move + 1);
    place.source_index = w.source_index;
    place.source_line = w.source_line;
    place.feed = m.length / m.duration > 1e-9 ? m.feed : 0.0;
    place.angular_rate = m.rotation_angle / m.duration;
    return place;
  }

  // The schedule's slow-down stretches committed since the last call, as kFeedReduced notes:
  // moves and lines, programmed and achieved feed, the binding joint and quantity, time lost.
  void NoteSlowdowns() {
    slowdowns_.clear();
    plan_.schedule.TakeSlowdowns(&slowdowns_);
    const RobotModel& robot = *plan_.context.robot;
    for (const FeedSlowdown& d : slowdowns_) {
      // A limit that takes less than 1% of the feed is not worth a warning (it is in the
      // cycle time all the same).
      if (d.cap > kNotedSlowdown) continue;
      // A stretch that began in an earlier step was located then (its start may be released).
      const PathPlace first = d.x_begin == open_slowdown_x_ ? open_slowdown_ : Locate(d.x_begin);
      const PathPlace last = Locate(d.x_end);
      std::string feed;
      if (first.feed > 0) {
        feed = absl::StrFormat("%.1f of %.1f mm/s", d.cap * first.feed * 1e3, first.feed * 1e3);
      } else {
        feed = absl::StrFormat("%.1f of %.1f deg/s", d.cap * first.angular_rate / kDeg,
                               first.angular_rate / kDeg);
      }
      const std::string by = d.binding == FeedBinding::kFeed
                                 ? std::string("programmed feed in a blend")
                                 : absl::StrCat(robot.joints()[std::max(0, d.joint)].name, " ",
                                                FeedBindingName(d.binding), " limit");
      std::string lines;
      if (first.source_line > 0) {
        lines = last.source_line != first.source_line
                    ? absl::StrCat(" (lines ", first.source_line, "-", last.source_line, ")")
                    : absl::StrCat(" (line ", first.source_line, ")");
      }
      // The feed where the limit binds (the stretch may run into a start or stop ramp).
      PlanNote note(PlanNoteKind::kFeedReduced, first.source_index, first.source_line, first.move,
                    d.cap,
                    absl::StrFormat("feed reduced to %.0f%% (%s) over moves %d-%d%s by the %s; "
                                    "the stretch takes %.3f s more than at the programmed feed",
                                    100.0 * d.cap, feed, first.source_index, last.source_index,
                                    lines, by, d.time_lost));
      note.slowdown = d;
      note.last_move = last.move;
      plan_.notes.push_back(std::move(note));
    }
    if (plan_.schedule.slowdown_open() && plan_.schedule.slowdown_begin() != open_slowdown_x_) {
      open_slowdown_x_ = plan_.schedule.slowdown_begin();
      open_slowdown_ = Locate(open_slowdown_x_);
    }
  }

  MotionPlan plan_;
  double open_slowdown_x_ = -1;  // the open slow-down stretch's start and its place
  PathPlace open_slowdown_;
  FeedLimitBuilder limits_;
  std::vector<FeedSlowdown> slowdowns_;
  const Interrupt* interrupt_;  // checked per waypoint and corner (every 256 in cheap loops)
  const Toolpath* toolpath_ = nullptr;
  std::optional<WaypointCleaner> cleaner_;  // pass 2's cleaning
  BranchWalker walker_;                     // the IK branch walk of pass 2
  std::vector<const Waypoint*> sources_;    // input waypoint of each waypoint kept
  double tau_ = 0;                          // τ at the last waypoint appended
  int end_ = 0;                             // waypoints [0, end_) appended
  int blended_ = 1;                         // corners [1, blended_) blended
  DenseCurve curve_;                        // the knots decided so far (with the schedule)
  int rests_decided_ = 0;                   // corners [1, rests_decided_] decided
  bool link_started_ = false;               // corner rests_decided_ rested as a link's start
};

}  // namespace

void MotionPlan::EvaluatePath(double t, int* move_hint, PathState* state) const {
  if (!scheduled) {
    EvaluatePathAt(t, 1.0, 0.0, move_hint, state);
    return;
  }
  double x, x_dot, x_ddot;
  schedule.Evaluate(t, &x, &x_dot, &x_ddot);
  EvaluatePathAt(x, x_dot, x_ddot, move_hint, state);
}

void MotionPlan::EvaluatePathAt(double x, double x_dot, double x_ddot, int* move_hint,
                                PathState* state) const {
  double tau, tau_dot, tau_ddot;
  feed.Evaluate(x, &tau, &tau_dot, &tau_ddot);
  if (scheduled) {
    // The feed is the identity here (τ = x): chain the warp's derivatives in.
    tau_ddot = tau_ddot * x_dot * x_dot + tau_dot * x_ddot;
    tau_dot *= x_dot;
  }
  const int last = static_cast<int>(moves.size()) - 1;
  int k = std::clamp(*move_hint - first_waypoint, 0, last);
  while (k < last && tau > waypoints[k + 1].tau) ++k;
  while (k > 0 && tau < waypoints[k].tau) --k;
  *move_hint = k + first_waypoint;
  const LinearMove& m = moves[k];
  const double u = std::clamp((tau - waypoints[k].tau) / m.duration, 0.0, 1.0);
  state->move = k + first_waypoint;
  state->u = u;
  m.Motion(u, tau_dot / m.duration, tau_ddot / m.duration, &state->p, &state->R, &state->V,
           &state->A);
}

void MotionPlan::BlendStateAt(const CornerBlend& blend, double x, double x_dot, double x_ddot,
                              double x_dddot, JointState* state, Joints* jerk) const {
  Joints j;
  blend.profile.Evaluate(x - blend.t_start(), &state->q, &state->v, &state->a, &j);
  if (!scheduled) {
    if (jerk != nullptr) *jerk = j;
    return;
  }
  if (jerk != nullptr) {
    *jerk = j * (x_dot * x_dot * x_dot) + state->a * (3.0 * x_dot * x_ddot) + state->v * x_dddot;
  }
  state->a = state->a * (x_dot * x_dot) + state->v * x_ddot;
  state->v *= x_dot;
}

bool JointDerivatives(const PlanContext& context, const Twist& V, const Twist& A, JointState* state,
                      Isometry3* X_BT) {
  const RobotModel& robot = *context.robot;
  Jacobian J = robot.TcpJacobian(state->q, context.X_FT);
  Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(J);
  // Singularity test on the LU pivots (cheap; rcond() costs as much as the solve).
  const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
  const bool damped = !(pivots.minCoeff() > 1e-10 * pivots.maxCoeff());
  auto solve = [&](const Twist& rhs) -> Joints {
    if (!damped) return lu.solve(rhs);
    // Damped least squares near a singularity: bounded, flagged.
    constexpr double kDamping = 1e-4;
    const Eigen::Matrix<double, 6, 6> JJt =
        J * J.transpose() + kDamping * Eigen::Matrix<double, 6, 6>::Identity();
    return J.transpose() * JJt.ldlt().solve(rhs);
  };
  state->v = solve(V);
  Isometry3 X;
  Twist bias;
  robot.Kinematics(state->q, state->v, context.X_FT, &X, &J, &bias);
  state->a = solve(A - bias);
  if (X_BT != nullptr) *X_BT = X;
  return !damped;
}

bool JointStateFromPath(const PlanContext& context, const Isometry3& X_BT, const Twist& V,
                        const Twist& A, const Joints& q_previous, const Joints& q_seed,
                        JointState* state, Configuration* configuration, bool* singular,
                        Isometry3* X_BT_fk) {
  const Isometry3 X_BF = X_BT * context.X_FT.inverse();
  IkSolution solution;
  if (!context.ik->SolveNearest(X_BF, q_previous, q_seed, &solution)) return false;
  state->q = solution.q;
  *configuration = solution.configuration;
  const bool regular = JointDerivatives(context, V, A, state, X_BT_fk);
  if (singular != nullptr) *singular = !regular;
  return true;
}

std::vector<PlanNote> InToolpathOrder(std::vector<PlanNote> notes) {
  std::stable_sort(notes.begin(), notes.end(),
                   [](const PlanNote& a, const PlanNote& b) { return a.waypoint < b.waypoint; });
  return notes;
}

absl::StatusOr<MotionPlan> PlanToolpath(const PlanContext& context, const Toolpath& toolpath,
                                        const MotionOptions& options, const Interrupt* interrupt) {
  Planner planner(context, options, interrupt);
  if (absl::Status s = planner.Outline(toolpath); !s.ok()) return s;
  if (absl::Status s = planner.PlanUntil(std::numeric_limits<double>::infinity()); !s.ok()) {
    return s;
  }
  return std::move(planner.plan());
}

struct IncrementalPlanner::Impl {
  Impl(const PlanContext& context, const MotionOptions& options, const Interrupt* interrupt)
      : planner(context, options, interrupt) {}
  Planner planner;
};

absl::StatusOr<std::unique_ptr<IncrementalPlanner>> IncrementalPlanner::Create(
    const PlanContext& context, const Toolpath& toolpath, const MotionOptions& options,
    const Interrupt* interrupt) {
  std::unique_ptr<IncrementalPlanner> planner(new IncrementalPlanner);
  planner->impl_ = std::make_unique<Impl>(context, options, interrupt);
  if (absl::Status s = planner->impl_->planner.Outline(toolpath); !s.ok()) return s;
  return planner;
}

IncrementalPlanner::IncrementalPlanner() = default;
IncrementalPlanner::~IncrementalPlanner() = default;

const MotionPlan& IncrementalPlanner::plan() const { return impl_->planner.plan(); }
absl::Status IncrementalPlanner::PlanUntil(double t) { return impl_->planner.PlanUntil(t); }
double IncrementalPlanner::covered() const { return impl_->planner.covered(); }
void IncrementalPlanner::Release(double t) { impl_->planner.Release(t); }
int IncrementalPlanner::blends_made() const { return impl_->planner.blends_made(); }

}  // namespace cellpath::core
