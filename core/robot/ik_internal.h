#pragma once
// Private to core/robot's IK families: the joint-limit and 2π copy logic every family shares
// (which copies of a wrapped solution lie inside the limits, SolveAll's emission of every
// branch with its copies, SolveNearest's choice of the nearest copy), and small angle helpers.

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "core/robot/ik_solver.h"
#include "core/robot/robot_model.h"

namespace cellpath::core::ik_internal {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kInverseTwoPi = 0.5 * std::numbers::inv_pi;
// A joint value this far outside its limit is clamped onto it instead of dropped [rad].
inline constexpr double kLimitTolerance = 1e-10;
// SolveNearest evaluates every branch when the branch of q_previous would move some joint by
// more than this [rad] (or has no solution within limits).
inline constexpr double kBranchJump = 0.5;

inline double Wrap(double angle) {
  // Inputs stay within a few turns; remainder only for the unusual.
  if (angle > kPi) {
    angle -= kTwoPi;
    if (angle > kPi) angle = std::remainder(angle, kTwoPi);
  } else if (angle <= -kPi) {
    angle += kTwoPi;
    if (angle <= -kPi) angle = std::remainder(angle, kTwoPi);
  }
  return angle;
}

// Wrap for angles in (−3π, 3π], without branches.
inline double WrapNear(double angle) {
  angle -= angle > kPi ? kTwoPi : 0.0;
  angle += angle <= -kPi ? kTwoPi : 0.0;
  return angle;
}

inline int8_t Sign(double value) { return value >= 0 ? int8_t{1} : int8_t{-1}; }

/// Solutions of one pose before 2π copies (angles in [−π, π]): up to 8 analytic branches, up
/// to 16 for a general 6R arm (numeric).
struct BaseSolutions {
  static constexpr int kCapacity = 16;
  std::array<IkSolution, kCapacity> solutions;
  int count = 0;
};

/// The internal chain of RobotModel for the IK families' geometry derivations and the numeric
/// solver (RobotModel::InternalFrames: frame i turns about its local +z).
struct IkChainAccess {
  static void InternalFrames(const RobotModel& robot, const Joints& q, std::array<Matrix3, kDof>* R,
                             std::array<Vector3, kDof>* p) {
    robot.InternalFrames(q, R, p);
  }
  static const Matrix3& StepRotation(const RobotModel& robot, int i) { return robot.step_[i].R; }
  static const Matrix3& FlangeRotation(const RobotModel& robot) { return robot.flange_step_.R; }
  static const Vector3& FlangeTranslation(const RobotModel& robot) { return robot.flange_step_.p; }
};

/// The joint limits of a robot as the IK families use them.
class JointCopies {
 public:
  explicit JointCopies(const RobotModel& robot);

  /// The one joint-limit check of a finished solution beyond the chain joints' ranges, which
  /// the copy logic already holds: the limits of the mimic joints the chain drives. Emit
  /// applies it to each branch's primary copy, and with mimic joints to every copy (a 2π
  /// copy of a master moves its mimics by multiplier·2π).
  bool Admissible(const Joints& q) const { return robot_->WithinLimits(q, kLimitTolerance); }

  /// The k range [low, high] for which value (in [−π, π]) + 2πk is inside joint i's limits
  /// (empty when low > high).
  void CopyRangeOf(int i, double value, double* low, double* high) const {
    *low = k_first_[i] + (value + offset_first_[i] >= lower_[i] ? 0.0 : 1.0);
    *high = k_last_[i] - (value + offset_last_[i] <= upper_[i] ? 0.0 : 1.0);
  }
  /// Whether value (in [−π, π]) has a 2π copy inside joint i's limits.
  bool HasCopy(int i, double value) const {
    double low, high;
    CopyRangeOf(i, value, &low, &high);
    return low <= high;
  }

  /// Appends every solution of `base` with its 2π copies: first, per base solution, the copy
  /// of every joint nearest zero (so every branch is present even when copies overflow
  /// IkSolutions), then the other combinations while capacity lasts. Allocation-free.
  void Emit(const BaseSolutions& base, IkSolutions* solutions) const;

  /// Compares base.solutions[from, base.count) with the best so far: each at its copy nearest
  /// q_previous (joints with a range below one turn: their one copy); updates *best_q,
  /// *best_distance (squared Euclidean) and *best (index into base) when nearer.
  void Nearest(const BaseSolutions& base, int from, const Joints& q_previous, double* best_distance,
               Joints* best_q, int* best) const;

  /// The copy of q (any angles) nearest q_previous joint by joint; false when some joint has
  /// no copy inside its limits or the solution is not admissible.
  bool NearestCopies(const Joints& q, const Joints& q_previous, Joints* out) const;

 private:
  // Emit's second pass: the other copies of solutions[first, emitted) while capacity lasts.
  void EmitCopies(const BaseSolutions& base, int first, int emitted,
                  const std::array<std::array<double, kDof>, BaseSolutions::kCapacity>& k_low,
                  const std::array<std::array<double, kDof>, BaseSolutions::kCapacity>& k_high,
                  const std::array<bool, BaseSolutions::kCapacity>& multiple,
                  const std::array<int, BaseSolutions::kCapacity>& source_of,
                  IkSolutions* solutions) const;
  // The 2π copies of one base solution q (angles in [−π, π]): primary = the copy of every
  // joint nearest zero, clamped onto the limits; k_low, k_high = the range of k for which
  // q + 2πk is inside joint i's limits; valid: every joint has a copy; multiple: some joint
  // has more than one.
  void CopyStage(const Joints& q, Joints* primary, std::array<double, kDof>* k_low,
                 std::array<double, kDof>* k_high, bool* valid, bool* multiple) const;

  const RobotModel* robot_;
  std::array<bool, kDof> narrow_;  // joint range below one turn: at most one 2π copy
  // Limits widened by kLimitTolerance [rad].
  std::array<double, kDof> lower_, upper_;
  // k range (whole numbers) such that some value in [−π, π] has value + 2πk inside joint i's
  // limits, and offset_first_ = 2π·k_first_, offset_last_ = 2π·k_last_.
  std::array<double, kDof> k_first_, k_last_, offset_first_, offset_last_;
  std::array<double, kDof> limit_lower_, limit_upper_;  // the joint limits [rad]
  // Joints with a range of a turn or more (several copies possible), ascending.
  std::array<int, kDof> wide_joints_;
  int wide_count_ = 0;
};

}  // namespace cellpath::core::ik_internal
