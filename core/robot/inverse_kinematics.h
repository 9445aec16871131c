#pragma once
/// Inverse kinematics of a 6-axis robot: an analytic solver for ortho-parallel arms with a
/// spherical wrist (the OPW family: Brandstötter, Angerer, Hofbaur, "An analytical solution
/// of the inverse kinematics problem of industrial serial manipulators with an
/// ortho-parallel basis and a spherical wrist", 2014), whose geometry is derived from the
/// URDF itself (axis directions and signs, zero offsets, rotated flange frames), and a
/// numeric damped-least-squares solver for every other arm.

#include <array>
#include <cstdint>
#include <string>

#include "core/robot/robot_model.h"

namespace cellpath::core {

/// The configuration (branch) of an IK solution, as a robot pendant names it.
struct Configuration {
  /// +1: wrist centre in front of axis 1, −1: behind (overhead).
  int8_t shoulder = 0;
  /// +1: elbow up, −1: elbow down.
  int8_t elbow = 0;
  /// +1 / −1: the two wrist solutions (sign of sin θ5 relative to its zero).
  int8_t wrist = 0;
  friend bool operator==(const Configuration&, const Configuration&) = default;
};

struct IkSolution {
  Joints q;
  Configuration configuration;
};

/// A fixed-capacity list of solutions: solving allocates nothing.
struct IkSolutions {
  static constexpr int kCapacity = 64;
  std::array<IkSolution, kCapacity> solutions;
  int count = 0;
};

class InverseKinematics {
 public:
  /// Derives the solver from the robot: analytic when the chain is ortho-parallel with a
  /// spherical wrist (checked numerically at q = 0 to 1e-9), numeric otherwise; the reason
  /// is in numeric_reason(). The robot must outlive the solver.
  explicit InverseKinematics(const RobotModel& robot);

  bool analytic() const { return analytic_; }
  /// Why the analytic solver does not apply (empty when it does).
  const std::string& numeric_reason() const { return numeric_reason_; }

  /// Every solution for the flange pose X_BF inside the joint limits: up to 8 branches,
  /// each with its ±2π copies for joints whose range exceeds a turn. Near θ5 = 0 the
  /// wrist is resolved with θ4 = 0. Numeric robots: the distinct solutions found from a
  /// fixed set of seeds.
  void SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const;

  /// Path-following IK: the solution nearest to q_previous (Euclidean in joint space, each
  /// joint's 2π copy chosen nearest), preferring the configuration of q_previous. Near
  /// θ5 = 0 θ4 is kept from q_previous so θ4 and θ6 stay continuous. Numeric robots: DLS
  /// seeded from q_seed (e.g. q_previous + q̇·dt).
  /// @returns false when no solution within limits exists (q untouched).
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, const Joints& q_seed,
                    IkSolution* solution) const;
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, IkSolution* solution) const {
    return SolveNearest(X_BF, q_previous, q_previous, solution);
  }

  /// The configuration flags of a joint vector (the same definitions SolveAll tags with).
  Configuration ConfigurationOf(const Joints& q) const;

 private:
  const RobotModel* robot_;
  bool analytic_ = false;
  std::string numeric_reason_;
  // The analytic geometry derived from the URDF (frames, arm-plane lengths, wrist frame)
  // is stored here as plain members: TODO(robot) implementer chooses the layout.
};

}  // namespace cellpath::core
