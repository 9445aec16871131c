#pragma once
/// Waypoint cleaning, the first step of the planner: the input toolpath's waypoints one at a
/// time, checked (finite, coordinates within core/common/input_ranges.h), placed in the robot
/// base frame (PlanContext::X_BP), a pose repeating the last one kept dropped with a note
/// (its stop and dwell passed on to the one kept); the coordinates a program left where the
/// machine is (Waypoint::axes_from_start) taken from the tip at PlanContext::q_home, with a
/// note; the toolpath's notes (Toolpath::notes) as kProgram plan notes at their waypoints;
/// with the feed schedule (!MotionOptions::as_programmed), dense stretches then joined into
/// chords (core/motion/dense_stretch.h). Also the programmed feeds of a move and the move
/// between two cleaned waypoints. Pass 1 and pass 2 of the planner each own a cleaner and
/// get the same waypoints from it.

#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/input_ranges.h"
#include "core/motion/dense_stretch.h"
#include "core/motion/linear_move.h"
#include "core/motion/motion_options.h"
#include "core/motion/planner.h"
#include "core/toolpath/toolpath.h"

namespace cellpath::core {

/// The longest dwell at one waypoint [s] (kDwellRange): a longer one is an input error.
inline constexpr double kMaxDwell = kDwellRange.max;

class WaypointCleaner {
 public:
  /// `toolpath` must outlive the cleaner. `scheduled`: join dense stretches.
  WaypointCleaner(const Toolpath& toolpath, const PlanContext& context,
                  const MotionOptions& options, bool scheduled);

  /// The next waypoint of the plan (base frame), its input waypoint in *source; false after
  /// the last. Dropped repeated poses become kDroppedPose notes in *notes (when given), the
  /// toolpath's notes kProgram notes.
  /// InvalidArgumentError for a non-finite pose or a coordinate out of range, naming the
  /// toolpath, the waypoint and its line.
  absl::StatusOr<bool> Next(PlanWaypoint* out, const Waypoint** source,
                            std::vector<PlanNote>* notes);

  /// Input waypoints dropped so far as repeats of the one before.
  int dropped() const { return dropped_; }

  /// The programmed feeds of the move to input waypoint `w` [m/s, rad/s]: the override, the
  /// waypoint's, the toolpath's or the options' feed; the waypoint's or the options' angular
  /// feed.
  double FeedOf(const Waypoint& w) const;
  double AngularFeedOf(const Waypoint& w) const;

  /// The move from cleaned waypoint `from` to `to` (cleaned index `to_index`) at the
  /// programmed feeds of `to_source`; MakeLinearMove's errors, prefixed with the toolpath.
  absl::StatusOr<LinearMove> MakeMove(const PlanWaypoint& from, const Waypoint& from_source,
                                      const PlanWaypoint& to, const Waypoint& to_source,
                                      int to_index) const;

 private:
  // The next cleaned waypoint, before dense-stretch joining. Same arguments as Next.
  absl::StatusOr<bool> NextCleaned(PlanWaypoint* out, const Waypoint** source,
                                   std::vector<PlanNote>* notes);

  // Input waypoint i checked and placed in the base frame.
  absl::Status Place(int i, Vector3* p, Matrix3* R) const;
  // The toolpath's notes at input waypoints up to `up_to`, as kProgram notes on `move`.
  void TakeToolpathNotes(int up_to, int move, std::vector<PlanNote>* notes);

  const Toolpath* toolpath_;
  Isometry3 X_BP_;  // the toolpath frame in the base frame (PlanContext::X_BP)
  MotionOptions options_;
  bool scheduled_;
  // Where the cleaning stands: the next input waypoint, the waypoints kept, the next
  // toolpath note.
  int next_ = 0;
  int kept_ = 0;
  int dropped_ = 0;
  // The input waypoint the look-ahead for repeats placed last (−1: none), so that it is
  // checked and placed once.
  int placed_ = -1;
  Vector3 placed_p_ = Vector3::Zero();
  Matrix3 placed_R_ = Matrix3::Identity();
  size_t next_note_ = 0;
  // Waypoint::axes_from_start: the tip at PlanContext::q_home in the toolpath frame, and
  // whether its note was made.
  Vector3 start_tip_ = Vector3::Zero();
  bool noted_start_ = false;
  // Dense-stretch joining of the cleaned waypoints (with the feed schedule only).
  std::optional<DenseStretchJoiner> joiner_;
};

}  // namespace cellpath::core
