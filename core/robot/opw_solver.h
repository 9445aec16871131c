#pragma once
/// The analytic solver of the OPW family (core/robot/opw_geometry.h): up to 8 branches in
/// closed form. Configuration flags, with frame A of the arm (z_A = axis 1, x_A ⟂ axis 2
/// pointing to the wrist centre at q = 0):
///  - shoulder: +1 wrist centre in front of axis 1 (x_A(q1)·(W − axis 1) ≥ 0), −1 behind
///    (overhead);
///  - elbow: +1 elbow up, −1 elbow down: the side of the shoulder→wrist-centre line the elbow
///    is on, as seen in the front configuration with "up" = along axis 1 from the base origin
///    toward the shoulder. Depends on q3 only (like KUKA's and ABB's elbow bits); it flips
///    where the arm is stretched or folded;
///  - wrist: +1 / −1, the sign of sin(θ5 + λ) with λ the angle of axis 6 from axis 4 at q = 0
///    (λ = 0 for the usual wrist: sign of sin θ5).

#include <memory>

#include "core/robot/ik_internal.h"
#include "core/robot/ik_solver.h"
#include "core/robot/opw_geometry.h"

namespace cellpath::core {

class OpwSolver final : public IkSolver {
 public:
  /// The robot must be OPW (DeriveOpwGeometry returned true for it) and outlive the solver.
  OpwSolver(const RobotModel& robot, const OpwGeometry& geometry);

  /// Up to 8 branches, each with its ±2π copies. Near θ5 = 0 (|sin(θ5 + λ)| < 1e-10) the
  /// wrist is resolved with θ4 = 0 and one wrist branch; at the shoulder and elbow
  /// singularities coinciding branches are reported once.
  void SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const override;
  /// The shoulder/elbow branch of q_previous is solved with both wrists (so θ5 may cross
  /// zero), all branches only when that one has no solution within limits or would move a
  /// joint by more than 0.5 rad (e.g. the wrist centre passing through axis 1). Near θ5 = 0 θ4
  /// is kept from q_previous so θ4 and θ6 stay continuous. q_seed is not used.
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, const Joints& q_seed,
                    IkSolution* solution) const override;
  using IkSolver::SolveNearest;
  Configuration ConfigurationOf(const Joints& q) const override;

  const OpwGeometry& geometry() const { return geometry_; }

 private:
  OpwGeometry geometry_;
  ik_internal::JointCopies copies_;
};

}  // namespace cellpath::core
