#pragma once
/// Dense-stretch smoothing: where a CAM path's corners are closer than their blends need,
/// the stretch is joined into longer chords before it is blended, as a CNC compressor does
/// (Sinumerik COMPCAD, Heidenhain cycle 32): a waypoint is dropped when the chord that
/// replaces it and its neighbours stays within half the tolerance of every point it
/// replaces (tip distance to the new chord) and of every tool axis (angle to the new chord's
/// tool-axis arc). The corners left get the other half (less what their chords used), so the
/// FK-checked blend deviation plus the chord's stays within the tolerance of the original
/// polyline: every point of a chord is within the chord's deviation of the replaced chain
/// (the chain lies in the chord's tube, whose projection covers the chord).
///
/// Only dense corners are joined: those whose Eq. 17 blend at the programmed feed would
/// need more time than the shorter of its two moves lasts (the blends there would be
/// squeezed between their neighbours and turn into jerk spikes) and whose two chords differ
/// in duration by at most 4× (dense CAM output; a short move beside a long one is the edge of
/// a feature). Straight-through points (no corner) are kept as they are. Isolated corners, and
/// every corner of the paper's tables, keep the paper's blend exactly. A feed change or a
/// stop (PlanWaypoint::stop) is never joined across. Chains are bounded (kMaxJoined waypoints), so
/// the look-ahead is.
///
/// Streaming: points come in one at a time and kept points go out once the next one shows
/// that the chain ends, so a pass over the toolpath holds one chain.

#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/motion/planner.h"

namespace cellpath::core {

/// A cleaned waypoint with the feeds of the move that reaches it.
struct JoinPoint {
  PlanWaypoint waypoint;
  const Waypoint* source = nullptr;
  double feed = 0;          ///< [m/s]
  double angular_feed = 0;  ///< [rad/s]
};

/// A kept waypoint: the move that reaches it replaces `joined` dropped waypoints, whose tips
/// are within `deviation` of it and whose tool axes within `angular_deviation` of its arc.
struct JoinedPoint {
  JoinPoint point;
  int joined = 0;
  double deviation = 0;          ///< [m]
  double angular_deviation = 0;  ///< [rad]
};

/// The largest number of waypoints one chord replaces.
inline constexpr int kMaxJoined = 128;

class DenseStretchJoiner {
 public:
  using Source = std::function<absl::StatusOr<bool>(JoinPoint*)>;

  /// @param tolerance, angular_tolerance the cornering tolerances: a chord uses at most
  ///        half of each. `enabled` false: every point is kept as it comes.
  DenseStretchJoiner(double tolerance, double angular_tolerance, bool enabled);

  /// The next kept point, pulling cleaned points from `source`; false after the last. The
  /// first and last points are always kept. Errors: those of `source`.
  absl::StatusOr<bool> Next(const Source& source, JoinedPoint* out);

 private:
  struct Link {
    JoinPoint point;
    bool dense = true;  // its corner is dense (known once its successor is)
  };
  bool Joinable(const JoinPoint& end, double* deviation, double* angular_deviation) const;
  bool DenseCorner(const JoinPoint& before, const JoinPoint& at, const JoinPoint& after) const;
  void Emit(JoinedPoint* out);

  double tolerance_, angular_tolerance_;
  bool enabled_;
  bool started_ = false, exhausted_ = false, has_pending_ = false;
  JoinPoint pending_;
  std::vector<Link> chain_;  // [0]: the last point kept; then the chain's points
  double deviation_ = 0, angular_deviation_ = 0;  // of the chain to its current end
};

}  // namespace cellpath::core
