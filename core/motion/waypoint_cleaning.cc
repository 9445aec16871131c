#include "core/motion/waypoint_cleaning.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "core/common/input_ranges.h"
#include "core/geometry/pose.h"
#include "core/motion/planner_internal.h"

namespace cellpath::core {

using planner_internal::Line;

WaypointCleaner::WaypointCleaner(const Toolpath& toolpath, const PlanContext& context,
                                 const MotionOptions& options, bool scheduled)
    : toolpath_(&toolpath), X_BP_(context.X_BP), options_(options), scheduled_(scheduled) {}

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

absl::StatusOr<bool> WaypointCleaner::NextCleaned(PlanWaypoint* out, const Waypoint** source,
                                                  std::vector<PlanNote>* notes) {
  const Toolpath& toolpath = *toolpath_;
  const Isometry3& X_BP = X_BP_;
  for (; next_ < static_cast<int>(toolpath.waypoints.size()); ++next_) {
    const int i = next_;
    const Waypoint& w = toolpath.waypoints[i];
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
    const Vector3 p = X_BP * w.p;
    const Matrix3 R = X_BP.linear() * w.R;
    if (!p.allFinite() || !R.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(
          toolpath.source, ": waypoint ", i, Line(w.source_line), " is not finite when placed"));
    }
    if (has_last_ && (p - p_).norm() < 1e-9 && RotationAngle(R, R_) < 1e-9) {
      if (notes != nullptr) {
        notes->push_back({PlanNoteKind::kDroppedPose, i, w.source_line, -1, 0.0,
                          absl::StrCat("waypoint ", i, Line(w.source_line),
                                       " repeats the previous pose; dropped")});
      }
      continue;
    }
    out->p = p;
    out->R = R;
    out->source_line = w.source_line;
    out->source_index = i;
    *source = &w;
    has_last_ = true;
    p_ = p;
    R_ = R;
    ++next_;
    return true;
  }
  return false;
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
