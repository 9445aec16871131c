#include "core/motion/waypoint_cleaning.h"

#include <algorithm>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/common/input_ranges.h"
#include "core/geometry/pose.h"
#include "core/motion/planner_internal.h"

namespace cellpath::core {

using planner_internal::Line;

WaypointCleaner::WaypointCleaner(const Toolpath& toolpath, const PlanContext& context,
                                 const MotionOptions& options, bool scheduled)
    : toolpath_(&toolpath), X_BP_(context.X_BP), options_(options), scheduled_(scheduled) {
  // The tip at the start configuration's reference, in the toolpath frame: where the machine
  // is before a program has named all of X, Y and Z.
  if (context.robot != nullptr) {
    start_tip_ = X_BP_.inverse() *
                 (context.robot->ForwardKinematics(context.q_home) * context.X_FT).translation();
  }
}

double WaypointCleaner::FeedOf(const Waypoint& w) const {
  const MotionOptions& o = options_;
  return o.feed_override ? *o.feed_override : w.feed.value_or(toolpath_->feed.value_or(o.feed));
}

double WaypointCleaner::AngularFeedOf(const Waypoint& w) const {
  return w.angular_feed.value_or(options_.angular_feed);
}

absl::StatusOr<bool> WaypointCleaner::Next(PlanWaypoint* out, const Waypoint** source,
                                           std::vector<PlanNote>* notes) {
  if (!scheduled_) return NextCleaned(out, source, notes);
  if (!joiner_) joiner_.emplace(options_.tolerance, options_.angular_tolerance, true);
  const DenseStretchJoiner::Source pull = [&](JoinPoint* p) -> absl::StatusOr<bool> {
    absl::StatusOr<bool> more = NextCleaned(&p->waypoint, &p->source, notes);
    if (!more.ok() || !*more) return more;
    p->feed = FeedOf(*p->source);
    p->angular_feed = AngularFeedOf(*p->source);
    return true;
  };
  JoinedPoint joined;
  absl::StatusOr<bool> more = joiner_->Next(pull, &joined);
  if (!more.ok() || !*more) return more;
  *out = joined.point.waypoint;
  *source = joined.point.source;
  out->joined = joined.joined;
  out->joined_deviation = joined.deviation;
  out->joined_angular_deviation = joined.angular_deviation;
  return true;
}

absl::Status WaypointCleaner::Place(int i, Vector3* p, Matrix3* R) const {
  const Toolpath& toolpath = *toolpath_;
  const Waypoint& w = toolpath.waypoints[static_cast<size_t>(i)];
  if (!w.p.allFinite() || !w.R.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat(toolpath.source, ": waypoint ", i, Line(w.source_line), " is not finite"));
  }
  // The readers and the server check their numbers; a toolpath built in code is checked
  // here (core/common/input_ranges.h).
  for (int k = 0; k < 3; ++k) {
    if (std::string v = RangeViolation(w.p[k] * 1e3, kCoordinateRange, kUnitMm); !v.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(toolpath.source, ": waypoint ", i,
                                                     Line(w.source_line), ": ",
                                                     std::string(1, "xyz"[k]), " ", v));
    }
  }
  if (!(w.dwell >= 0 && w.dwell <= kMaxDwell)) {
    return absl::InvalidArgumentError(absl::StrCat(toolpath.source, ": waypoint ", i,
                                                   Line(w.source_line), ": dwell ", w.dwell,
                                                   " s is not in [0, ", kMaxDwell, "] s"));
  }
  Vector3 tip = w.p;
  for (int k = 0; k < 3; ++k) {
    if (w.axes_from_start & (1u << k)) tip[k] = start_tip_[k];
  }
  *p = X_BP_ * tip;
  *R = X_BP_.linear() * w.R;
  if (!p->allFinite() || !R->allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(
        toolpath.source, ": waypoint ", i, Line(w.source_line), " is not finite when placed"));
  }
  return absl::OkStatus();
}

void WaypointCleaner::TakeToolpathNotes(int up_to, int move, std::vector<PlanNote>* notes) {
  const std::vector<ToolpathNote>& from = toolpath_->notes;
  for (; next_note_ < from.size() && from[next_note_].waypoint <= up_to; ++next_note_) {
    if (notes == nullptr) continue;
    const ToolpathNote& n = from[next_note_];
    notes->push_back({PlanNoteKind::kProgram, n.waypoint, n.source_line, move,
                      n.warning ? 1.0 : 0.0, n.message});
  }
}

absl::StatusOr<bool> WaypointCleaner::NextCleaned(PlanWaypoint* out, const Waypoint** source,
                                                  std::vector<PlanNote>* notes) {
  const Toolpath& toolpath = *toolpath_;
  const int n = static_cast<int>(toolpath.waypoints.size());
  if (next_ >= n) {
    TakeToolpathNotes(std::numeric_limits<int>::max(), kept_ - 1, notes);
    return false;
  }
  // The waypoint kept (the first is never a repeat: repeats are consumed with the waypoint
  // they repeat, below).
  const int i = next_;
  const Waypoint& w = toolpath.waypoints[static_cast<size_t>(i)];
  Vector3 p;
  Matrix3 R;
  if (placed_ == i) {
    p = placed_p_, R = placed_R_;  // placed as the last call's look-ahead
  } else if (absl::Status s = Place(i, &p, &R); !s.ok()) {
    return s;
  }
  out->p = p;
  out->R = R;
  out->source_line = w.source_line;
  out->source_index = i;
  out->stop = w.stop;
  out->dwell = w.dwell;
  *source = &w;
  // The move arriving here (the first waypoint's notes are at the start).
  const int move = std::max(0, kept_ - 1);
  TakeToolpathNotes(i, move, notes);
  if (w.axes_from_start != 0 && !noted_start_ && notes != nullptr) {
    noted_start_ = true;
    std::string axes, values;
    for (int k = 0; k < 3; ++k) {
      if (!(w.axes_from_start & (1u << k))) continue;
      absl::StrAppend(&axes, axes.empty() ? "" : ", ", std::string(1, "XYZ"[k]));
      absl::StrAppend(&values, values.empty() ? "" : ", ", std::string(1, "xyz"[k]), " = ",
                      absl::SixDigits(start_tip_[k] * 1e3), " mm");
    }
    notes->push_back({PlanNoteKind::kProgram, i, w.source_line, move, 1.0,
                      absl::StrCat("waypoint ", i, Line(w.source_line), ": ", axes,
                                   " not programmed yet; taken from the cell's start pose (the "
                                   "tip at its home configuration, in the toolpath frame: ",
                                   values, ") until the program names them")});
  }
  // The poses repeating it, to the end of the toolpath too: dropped with a note each, their
  // stops and dwells passed on to it.
  for (next_ = i + 1; next_ < n; ++next_) {
    const Waypoint& r = toolpath.waypoints[static_cast<size_t>(next_)];
    Vector3 p_r;
    Matrix3 R_r;
    if (absl::Status s = Place(next_, &p_r, &R_r); !s.ok()) return s;
    if (!((p_r - p).norm() < 1e-9 && RotationAngle(R_r, R) < 1e-9)) {
      placed_ = next_, placed_p_ = p_r, placed_R_ = R_r;  // the next call's waypoint
      break;
    }
    ++dropped_;
    if (notes != nullptr) {
      notes->push_back({PlanNoteKind::kDroppedPose, next_, r.source_line, -1, 0.0,
                        absl::StrCat("waypoint ", next_, Line(r.source_line),
                                     " repeats the previous pose; dropped")});
    }
    if (r.stop != StopKind::kNone &&
        (out->stop == StopKind::kNone || out->stop == StopKind::kExactStop ||
         out->stop == StopKind::kDwell)) {
      out->stop = r.stop;
    }
    out->dwell += r.dwell;
    if (out->dwell > 0 && out->stop == StopKind::kNone) out->stop = StopKind::kDwell;
    TakeToolpathNotes(next_, move, notes);
  }
  // The notes after the last waypoint go with it.
  if (next_ >= n) TakeToolpathNotes(std::numeric_limits<int>::max(), move, notes);
  if (out->dwell > kMaxDwell) {
    return absl::InvalidArgumentError(absl::StrCat(
        toolpath.source, ": waypoint ", i, Line(w.source_line), ": the dwells there add up to ",
        out->dwell, " s, more than ", kMaxDwell, " s"));
  }
  ++kept_;
  return true;
}

absl::StatusOr<LinearMove> WaypointCleaner::MakeMove(const PlanWaypoint& from,
                                                     const Waypoint& from_source,
                                                     const PlanWaypoint& to,
                                                     const Waypoint& to_source,
                                                     int to_index) const {
  const double feed = FeedOf(to_source);
  Waypoint a = from_source, b = to_source;
  a.p = from.p, a.R = from.R;
  b.p = to.p, b.R = to.R;
  absl::StatusOr<LinearMove> move = MakeLinearMove(a, b, to_index, feed, AngularFeedOf(to_source));
  if (!move.ok()) {
    return absl::Status(move.status().code(),
                        absl::StrCat(toolpath_->source, ": ", move.status().message()));
  }
  return move;
}

}  // namespace cellpath::core
