#pragma once
/// Helpers the planner's steps share (planner.cc, waypoint_cleaning.cc, ik_walk.cc,
/// corner_blend.cc): how their messages name a source line and a move.

#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/motion/planner.h"

namespace cellpath::core::planner_internal {

/// " (line N)", or nothing when the line is unknown (0).
inline std::string Line(int line) { return line > 0 ? absl::StrCat(" (line ", line, ")") : ""; }

/// A note about move k of `plan` (whole-path index), placed at the move's target waypoint,
/// its message followed by that waypoint's line; appended to *notes.
inline void NoteMove(const MotionPlan& plan, PlanNoteKind kind, int k, double value,
                     std::string message, std::vector<PlanNote>* notes) {
  const PlanWaypoint& w = plan.waypoint(k + 1);
  notes->push_back(
      {kind, w.source_index, w.source_line, k, value, absl::StrCat(message, Line(w.source_line))});
}

}  // namespace cellpath::core::planner_internal
