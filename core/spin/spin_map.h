#pragma once
/// The spin map (issue 15): for every waypoint of a toolpath and every spin of the tool about
/// its own axis (offsets from the programmed orientation over a whole turn), whether some IK
/// solution reaches the pose within the joint limits, away from the singularities and without
/// a contact, and if none does, what blocks it: no IK solution at all (unreachable), the joint
/// limits (which joint), a singularity (which), or a collision (which bodies). A spinning
/// cutter does not care about its spin, so every feasible cell is a pose the program could
/// use instead of the programmed one; the map shows where the programmed spin runs into
/// trouble and what the other spins would meet.
///
/// A cell counts the IK solutions of every configuration, or of one (SpinMapOptions::
/// configuration): a program that keeps its configuration can use only those.
///
/// Each cell is one state, and whether it is feasible and what blocks it depend on that state
/// alone; only which bodies a collision names may depend on the cell before, when several
/// pairs touch (CollisionChecker::FirstContact tries the last touching pair first). IK of every
/// branch, the limits, the validation's singularity rule (core/validate/singularity.h) and
/// FCL's discrete collide of the checked pairs after their bounding volumes. The collision is
/// a contact at the pose (distance ≤ 0); clearance margins and the motion between waypoints
/// are the validation's business, not the map's.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/interrupt.h"
#include "core/motion/planner.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/toolpath.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// What blocks a cell; kFeasible when some IK solution passes everything.
enum class SpinBlock : std::uint8_t {
  kFeasible,
  /// No IK solution whatever the joint limits. The mimic joints' limits stay in force for
  /// this test (they bound lever angles, not turns), so a pose beyond a mimic joint's limit
  /// only is reported here, not as kJointLimit.
  kUnreachable,
  kJointLimit,   ///< every IK solution has a joint outside its limits (all 2π copies)
  kSingularity,  ///< every solution within the limits is at a singularity
  kCollision,    ///< every solution within the limits and away from singularities touches
};

const char* SpinBlockName(SpinBlock block);

/// One cell of the map. Of the IK solutions, the reason is the one of the solution that came
/// furthest (limits, then singularities, then collision, in that order).
struct SpinCell {
  SpinBlock block = SpinBlock::kUnreachable;
  /// kJointLimit: the joint (0–5) outside its limits in the solution with the fewest such
  /// joints; −1 when only a mimic joint is.
  std::int8_t joint = -1;
  /// kSingularity: the bits of Singularities (core/validate/singularity.h).
  std::uint8_t singularities = 0;
  /// kCollision: the bodies of a contact (CollisionWorld::bodies indices).
  std::int16_t body_a = -1, body_b = -1;
};

struct SpinMapOptions {
  /// Only the IK solutions of this configuration count (the program's, when it keeps one);
  /// unset: any configuration. Refused for the numeric family, which defines none.
  std::optional<Configuration> configuration;
  /// Spin step [rad]: in [0.1°, 90°] and dividing 180° (to 1e-9), so that the programmed
  /// spin (offset 0) is a column.
  double step = 5 * 0.017453292519943295;
};

struct SpinMap {
  /// The spin offsets [rad] about the tool axis from the programmed orientation, −180° up to
  /// 180° − step; column `programmed` is offset 0.
  std::vector<double> spins;
  int programmed = 0;
  int waypoints = 0;
  std::vector<SpinCell> cells;  ///< waypoint-major: cells[w · spins.size() + k]
  const SpinCell& at(int waypoint, int spin) const {
    return cells[static_cast<size_t>(waypoint) * spins.size() + static_cast<size_t>(spin)];
  }
};

/// Maps the spins of a toolpath's waypoints. Holds per-map scratch (a collision checker, IK
/// buffers) and a copy of the robot with one-turn limits that tells unreachable poses from
/// poses beyond the limits: one mapper per thread.
class SpinMapper {
 public:
  /// `context` (robot, IK solver, TCP, toolpath frame) and `world` (may be null: no collision
  /// check) outlive the mapper; `validation` gives the singularity thresholds.
  SpinMapper(const PlanContext& context, const CollisionWorld* world,
             const ValidationOptions& validation);
  ~SpinMapper();

  /// The map of `waypoints` (poses in the toolpath frame). InvalidArgumentError for a step
  /// out of range (naming it) or more than kMaxCells cells; the interrupt's error once it
  /// fires (checked every waypoint).
  absl::StatusOr<SpinMap> Map(std::span<const Waypoint> waypoints, const SpinMapOptions& options,
                              const Interrupt* interrupt = nullptr);

  /// One cell: the TCP pose in the robot base frame; only solutions of `configuration` when
  /// it is not null.
  SpinCell Classify(const Isometry3& X_BT, const Configuration* configuration = nullptr);

  static constexpr size_t kMaxCells = 50'000'000;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cellpath::core
