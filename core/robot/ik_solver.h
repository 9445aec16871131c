#pragma once
/// Inverse kinematics of a 6-axis robot behind one interface, solved by families (as
/// opw_kinematics keeps geometry apart from solver: each family derives its parameters from
/// the URDF chain in one place, and its solver reads only them):
///  - kOpw: ortho-parallel arms with a spherical wrist (Brandstötter, Angerer, Hofbaur 2014),
///    core/robot/opw_solver.h;
///  - kThreeParallel: axes 2, 3, 4 parallel and axes 5, 6 intersecting (the UR family, offset
///    wrist), by subproblem decomposition (Elias and Wen, IK-Geo),
///    core/robot/three_parallel_solver.h;
///  - kNumeric: Levenberg–Marquardt for every other arm, core/robot/numeric_solver.h.
/// MakeIkSolver picks the first family whose checks the chain passes, in that order.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "core/robot/robot_model.h"

namespace cellpath::core {

/// The configuration (branch) of an IK solution, as a robot pendant names it. Flags change
/// only where the arm passes the singularity at which their two sub-solutions coincide. Each
/// family defines them (see its header); the numeric solver defines none: {0, 0, 0}
/// (IkSolver::has_configurations() is false).
struct Configuration {
  int8_t shoulder = 0;
  int8_t elbow = 0;
  int8_t wrist = 0;
  friend bool operator==(const Configuration&, const Configuration&) = default;
};

struct IkSolution {
  Joints q;
  Configuration configuration;
};

/// A fixed-capacity list of solutions: solving allocates nothing. When 2π copies would
/// exceed the capacity, every branch's copy nearest zero is kept first.
struct IkSolutions {
  static constexpr int kCapacity = 64;
  std::array<IkSolution, kCapacity> solutions;
  int count = 0;
};

enum class IkFamily { kOpw, kThreeParallel, kNumeric };

/// "opw", "three_parallel", "numeric".
const char* IkFamilyName(IkFamily family);

/// One IK solver for one robot; read-only after construction, shared between threads. The
/// robot must outlive it.
class IkSolver {
 public:
  virtual ~IkSolver() = default;

  IkFamily family() const { return family_; }
  const char* family_name() const { return IkFamilyName(family_); }
  /// True for the analytic families (every branch in closed form).
  bool analytic() const { return family_ != IkFamily::kNumeric; }
  /// Whether the family defines configuration flags (false: ConfigurationOf is {0, 0, 0}).
  bool has_configurations() const { return family_ != IkFamily::kNumeric; }
  /// Why this family was chosen, e.g. "ortho-parallel arm with a spherical wrist" or
  /// "numeric: not OPW (axes 2 and 3 are not parallel: |z2×z3| = 1e-06) and not
  /// three-parallel (…)".
  const std::string& reason() const { return reason_; }

  /// Every solution for the flange pose X_BF inside the joint limits: each branch, with its
  /// ±2π copies for joints whose range exceeds a turn. At singularities coinciding branches
  /// are reported once. Allocation-free.
  virtual void SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const = 0;

  /// Path-following IK: the solution nearest to q_previous (each joint's 2π copy chosen
  /// nearest), preferring q_previous's branch; q_seed is a guess (e.g. q_previous + q̇·dt)
  /// that the numeric solver starts from. At the wrist singularity q4 is kept from
  /// q_previous. Allocation-free.
  /// @returns false when no solution within limits exists (solution untouched).
  virtual bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, const Joints& q_seed,
                            IkSolution* solution) const = 0;
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, IkSolution* solution) const {
    return SolveNearest(X_BF, q_previous, q_previous, solution);
  }

  /// The configuration flags of a joint vector (the definitions SolveAll tags with);
  /// {0, 0, 0} when the family has none.
  virtual Configuration ConfigurationOf(const Joints& q) const = 0;

 protected:
  IkSolver(IkFamily family, std::string reason) : family_(family), reason_(std::move(reason)) {}

 private:
  IkFamily family_;
  std::string reason_;
};

/// The solver of the first family the robot belongs to: OPW, then three-parallel, then
/// numeric, with the reason (which checks failed, with their values).
std::unique_ptr<IkSolver> MakeIkSolver(const RobotModel& robot);

/// The numeric solver whatever the robot (for comparisons); reason "numeric: forced".
std::unique_ptr<IkSolver> MakeNumericIkSolver(const RobotModel& robot);

}  // namespace cellpath::core
