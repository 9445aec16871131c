#include "core/robot/numeric_solver.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace cellpath::core {

namespace {

using ik_internal::kPi;
using ik_internal::Wrap;

constexpr double kNumericTolerance = 1e-12;  // position [m] and orientation [rad] error
constexpr double kNumericStallTolerance = 1e-10;
constexpr int kNearestIterations = 30;
constexpr int kAllIterations = 200;
constexpr double kDedupe = 1e-6;  // [rad]

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// The rotation vector (axis·angle) of R, accurate near 0 and π.
Vector3 LogRotation(const Matrix3& R) {
  const Vector3 s =
      0.5 * Vector3(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // sin θ · axis
  const double c = 0.5 * (R.trace() - 1.0);
  const double sin_theta = s.norm();
  if (c > 0.5) {
    // θ < 60°: θ / sin θ is well conditioned from the skew part.
    if (sin_theta < 1e-300) return Vector3::Zero();
    return s * (std::atan2(sin_theta, c) / sin_theta);
  }
  const Eigen::AngleAxisd angle_axis(R);
  return angle_axis.axis() * angle_axis.angle();
}

}  // namespace

NumericSolver::NumericSolver(const RobotModel& robot, std::string reason)
    : IkSolver(IkFamily::kNumeric, std::move(reason)), robot_(&robot), copies_(robot) {
  // A fixed seed set for SolveAll: the zero pose, then uniform samples inside the limits
  // (clamped to one turn around zero).
  std::mt19937 engine(20240611);
  seeds_[0] = Joints::Zero();
  for (int s = 1; s < kSeedCount; ++s) {
    for (int i = 0; i < kDof; ++i) {
      const JointLimits& limits = robot.joints()[i].limits;
      std::uniform_real_distribution<double> uniform(std::max(limits.lower, -kPi),
                                                     std::min(limits.upper, kPi));
      seeds_[s][i] = uniform(engine);
    }
  }
}

bool NumericSolver::AddDistinct(const Joints& q, ik_internal::BaseSolutions* base) {
  Joints wrapped;
  for (int i = 0; i < kDof; ++i) wrapped[i] = Wrap(q[i]);
  for (int s = 0; s < base->count; ++s) {
    double distance = 0;
    for (int i = 0; i < kDof; ++i) {
      distance = std::max(distance, std::abs(Wrap(base->solutions[s].q[i] - wrapped[i])));
    }
    if (distance <= kDedupe) return true;
  }
  if (base->count == ik_internal::BaseSolutions::kCapacity) return false;
  IkSolution& out = base->solutions[base->count++];
  out.q = wrapped;
  out.configuration = {};
  return true;
}

void NumericSolver::SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const {
  solutions->count = 0;
  ik_internal::BaseSolutions base;
  for (const Joints& seed : seeds_) {
    Joints q;
    if (!Solve(X_BF, seed, kAllIterations, &q)) continue;
    if (!AddDistinct(q, &base)) break;
  }
  // Branch flips of every solution found (new ones included) as further seeds: the shoulder
  // (q1 + π), the elbow (−q3) and the wrist (q4 + π, −q5, q6 + π) of the analytic families,
  // which are solutions or near one for arms close to them. Random seeds alone miss a branch
  // whose basin is small (2 in 2,134 on a UR arm).
  for (int s = 0; s < base.count; ++s) {
    const Joints found = base.solutions[s].q;
    for (int flip = 0; flip < 3; ++flip) {
      Joints seed = found;
      if (flip == 0) {
        seed[0] += kPi;
      } else if (flip == 1) {
        seed[2] = -seed[2];
      } else {
        seed[3] += kPi;
        seed[4] = -seed[4];
        seed[5] += kPi;
      }
      Joints q;
      if (!Solve(X_BF, seed, kAllIterations, &q)) continue;
      if (!AddDistinct(q, &base)) break;
    }
  }
  copies_.Emit(base, solutions);
}

bool NumericSolver::SolveNearest(const Isometry3& X_BF, const Joints& q_previous,
                                 const Joints& q_seed, IkSolution* solution) const {
  Joints q;
  bool converged = Solve(X_BF, q_seed, kNearestIterations, &q);
  if (!converged && q_seed != q_previous) {
    converged = Solve(X_BF, q_previous, kNearestIterations, &q);
  }
  if (!converged) return false;
  if (!copies_.NearestCopies(q, q_previous, &q)) return false;
  solution->q = q;
  solution->configuration = {};
  return true;
}

bool NumericSolver::Solve(const Isometry3& X_BF, const Joints& seed, int max_iterations,
                          Joints* q_out) const {
  const RobotModel& robot = *robot_;
  const Matrix3& R_target = X_BF.linear();
  const Vector3& p_target = X_BF.translation();
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  // Error [p_target − p; log(R_target·Rᵀ)] and the flange Jacobian at q.
  const auto evaluate = [&](const Joints& q, Vector6* error, Jacobian* J) {
    ik_internal::IkChainAccess::InternalFrames(robot, q, &R, &p);
    const Matrix3 R_BF = R[5] * ik_internal::IkChainAccess::FlangeRotation(robot);
    const Vector3 p_BF = p[5] + R[5] * ik_internal::IkChainAccess::FlangeTranslation(robot);
    error->head<3>() = p_target - p_BF;
    error->tail<3>() = LogRotation(R_target * R_BF.transpose());
    for (int i = 0; i < kDof; ++i) {
      const Vector3 z = R[i].col(2);
      J->col(i).head<3>() = z.cross(p_BF - p[i]);
      J->col(i).tail<3>() = z;
    }
  };
  const auto converged = [](const Vector6& e) {
    return e.head<3>().norm() <= kNumericTolerance && e.tail<3>().norm() <= kNumericTolerance;
  };

  Joints q = seed;
  Vector6 error;
  Jacobian J;
  evaluate(q, &error, &J);
  if (!error.allFinite()) return false;
  double cost = error.squaredNorm();
  double damping = 1e-6;
  for (int iteration = 0; iteration < max_iterations && !converged(error); ++iteration) {
    Matrix6 A;
    A.noalias() = J.transpose() * J;
    A.diagonal().array() += damping;
    const Vector6 g = J.transpose() * error;
    const Joints step = A.llt().solve(g);
    const Joints q_trial = q + step;
    Vector6 error_trial;
    Jacobian J_trial;
    evaluate(q_trial, &error_trial, &J_trial);
    const double cost_trial = error_trial.squaredNorm();
    if (std::isfinite(cost_trial) && cost_trial < cost) {
      q = q_trial;
      error = error_trial;
      J = J_trial;
      cost = cost_trial;
      damping = std::max(damping * 1e-2, 1e-15);
    } else {
      damping *= 10.0;
      if (damping > 1e6) break;  // stalled: a local minimum or the floor of rounding
    }
  }
  const bool ok = converged(error) || (error.head<3>().norm() <= kNumericStallTolerance &&
                                       error.tail<3>().norm() <= kNumericStallTolerance);
  if (!ok || !q.allFinite()) return false;
  *q_out = q;
  return true;
}

}  // namespace cellpath::core
