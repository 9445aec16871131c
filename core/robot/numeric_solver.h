#pragma once
/// The numeric fallback: damped least squares (Levenberg–Marquardt) on the flange pose with
/// the analytic Jacobian, for arms in no analytic family. It defines no configuration flags
/// (ConfigurationOf is {0, 0, 0}).

#include <array>
#include <string>

#include "core/robot/ik_internal.h"
#include "core/robot/ik_solver.h"

namespace cellpath::core {

class NumericSolver final : public IkSolver {
 public:
  /// The robot must outlive the solver. `reason` says why no analytic family applies.
  NumericSolver(const RobotModel& robot, std::string reason);

  /// The distinct solutions (1e-6 rad apart, joint angles compared modulo 2π) found from 64
  /// fixed seeds and from the branch flips of every solution found (see numeric_solver.cc),
  /// each with its ±2π copies inside the limits, as the analytic families return them.
  void SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const override;
  /// Levenberg–Marquardt seeded from q_seed, then from q_previous, converged to 1e-12 m and
  /// 1e-12 rad (1e-10 if rounding stalls it); each joint's 2π copy nearest q_previous.
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, const Joints& q_seed,
                    IkSolution* solution) const override;
  using IkSolver::SolveNearest;
  Configuration ConfigurationOf(const Joints&) const override { return {}; }

 private:
  static constexpr int kSeedCount = 64;
  // Levenberg–Marquardt on the flange pose from `seed`; true when converged to 1e-12.
  bool Solve(const Isometry3& X_BF, const Joints& seed, int max_iterations, Joints* q) const;
  // Adds q (wrapped to [−π, π]) to base unless it is there already; false when full.
  static bool AddDistinct(const Joints& q, ik_internal::BaseSolutions* base);

  const RobotModel* robot_;
  ik_internal::JointCopies copies_;
  std::array<Joints, kSeedCount> seeds_;  // the zero pose, then uniform samples in the limits
};

}  // namespace cellpath::core
