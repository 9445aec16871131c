#pragma once
/// How near a joint state is to the arm's singularities, and which of them the validation
/// reports: the measures of one state (geometry of the joint axes and the Jacobian) and the
/// rule that turns them into findings, shared by the trajectory validation
/// (core/validate/validation.h) and the spin map (core/spin/spin_map.h).

#include "core/robot/ik_solver.h"
#include "core/robot/robot_model.h"

namespace cellpath::core {

struct ValidationOptions;

struct SingularityMeasures {
  double wrist = 0;     ///< angle between axes 4 and 6 [rad] (0 = parallel)
  double shoulder = 0;  ///< wrist centre distance to axis 1 [m]
  double elbow = 0;     ///< arm angle from stretched or folded [rad]
  /// Smallest singular value of the TCP Jacobian with angular rows × 1 m; +∞ when not asked
  /// for.
  double sigma_min = 0;
};

/// The measures at q, the Jacobian's smallest singular value only when `with_sigma` (a 6×6
/// eigenvalue problem: most of the cost; SmallestSingularValue adds it later).
SingularityMeasures MeasureSingularities(const RobotModel& robot, const Isometry3& X_FT,
                                         const Joints& q, bool with_sigma = true);

/// The smallest singular value of the TCP Jacobian at q, angular rows × 1 m.
double SmallestSingularValue(const RobotModel& robot, const Isometry3& X_FT, const Joints& q);

/// Bits of Singularities.
inline constexpr unsigned kSingularWrist = 1, kSingularShoulder = 2, kSingularElbow = 4,
                          kSingularManipulability = 8;

/// The singularities the validation reports for these measures: the named ones (wrist,
/// shoulder, elbow) below their thresholds for OPW arms, whose geometry defines them; low
/// manipulability (sigma_min below its threshold) when none is named, for every family.
unsigned Singularities(const SingularityMeasures& m, IkFamily family,
                       const ValidationOptions& options);

}  // namespace cellpath::core
