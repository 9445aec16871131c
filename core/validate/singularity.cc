#include "core/validate/singularity.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include "core/validate/validation.h"

namespace cellpath::core {

namespace {

// Point of line (p1, d1) closest to line (p2, d2) (d unit); p1 when parallel.
Vector3 ClosestPointOnLine(const Vector3& p1, const Vector3& d1, const Vector3& p2,
                           const Vector3& d2) {
  const Vector3 r = p1 - p2;
  const double b = d1.dot(d2), d = d1.dot(r), e = d2.dot(r);
  const double denominator = 1.0 - b * b;
  if (denominator < 1e-12) return p1;
  const double s = (b * e - d) / denominator;
  return p1 + s * d1;
}

double DistanceToLine(const Vector3& p, const Vector3& origin, const Vector3& direction) {
  const Vector3 r = p - origin;
  return (r - direction * direction.dot(r)).norm();
}

}  // namespace

SingularityMeasures MeasureSingularities(const RobotModel& robot, const Isometry3& X_FT,
                                         const Joints& q, bool with_sigma) {
  std::array<Isometry3, kDof> X;
  robot.JointFrames(q, &X);
  const auto& joints = robot.joints();
  std::array<Vector3, kDof> z, p;
  for (int i = 0; i < kDof; ++i) {
    // Joint i's axis rides on frame i − 1 (the frame after joint i is rotated about it, so
    // the axis is the same in frame i).
    z[i] = X[i].linear() * joints[i].axis;
    p[i] = X[i].translation();
  }
  SingularityMeasures m;
  const double c46 = std::abs(z[3].dot(z[5]));
  m.wrist = std::atan2(z[3].cross(z[5]).norm(), c46);
  const Vector3 W = ClosestPointOnLine(p[3], z[3], p[4], z[4]);
  m.shoulder = DistanceToLine(W, p[0], z[0]);
  const Vector3 a = (p[2] - p[1]) - z[1] * z[1].dot(p[2] - p[1]);
  const Vector3 b = (W - p[2]) - z[1] * z[1].dot(W - p[2]);
  const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
  m.elbow = std::min(angle, std::numbers::pi - angle);
  m.sigma_min =
      with_sigma ? SmallestSingularValue(robot, X_FT, q) : std::numeric_limits<double>::infinity();
  return m;
}

double SmallestSingularValue(const RobotModel& robot, const Isometry3& X_FT, const Joints& q) {
  Jacobian J = robot.TcpJacobian(q, X_FT);  // angular rows × 1 m: same numbers
  const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(JtJ, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eigen.eigenvalues()[0]));
}

unsigned Singularities(const SingularityMeasures& m, IkFamily family,
                       const ValidationOptions& options) {
  unsigned bits = 0;
  // The named measures are the OPW geometry's (wrist centre on axes 4 and 5); other families
  // get the Jacobian's smallest singular value only.
  if (family == IkFamily::kOpw) {
    if (m.wrist < options.wrist_singularity) bits |= kSingularWrist;
    if (m.shoulder < options.shoulder_singularity) bits |= kSingularShoulder;
    if (m.elbow < options.elbow_singularity) bits |= kSingularElbow;
  }
  if (bits == 0 && m.sigma_min < options.min_singular_value) bits |= kSingularManipulability;
  return bits;
}

}  // namespace cellpath::core
