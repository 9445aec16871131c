#include "core/geometry/pose.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cellpath::core {

Matrix3 RotationFromPaperAngles(double alpha, double beta, double gamma) {
  return (Eigen::AngleAxisd(alpha, Vector3::UnitX()) * Eigen::AngleAxisd(beta, Vector3::UnitY()) *
          Eigen::AngleAxisd(gamma, Vector3::UnitZ()))
      .toRotationMatrix();
}

Vector3 ToolAxisFromPaperAngles(double alpha, double beta) {
  return {std::sin(beta), -std::sin(alpha) * std::cos(beta), std::cos(alpha) * std::cos(beta)};
}

Vector3 PaperAnglesFromRotation(const Matrix3& R) {
  // R = Rx(α)Ry(β)Rz(γ): third column (sβ, −sα cβ, cα cβ); first row (cβ cγ, −cβ sγ, sβ).
  const double i = std::clamp(R(0, 2), -1.0, 1.0);
  const double cos_beta = std::hypot(R(1, 2), R(2, 2));
  const double beta = std::atan2(i, cos_beta);
  if (cos_beta < 1e-12) {
    // Gimbal lock: Rx(α)Ry(±π/2)Rz(γ) depends on γ ± α only; put it all in γ (α = 0).
    // With α = 0: R = Ry(β)Rz(γ), whose second row is (sγ, cγ, 0).
    return {0.0, beta, std::atan2(R(1, 0), R(1, 1))};
  }
  const double alpha = std::atan2(-R(1, 2), R(2, 2));
  const double gamma = std::atan2(-R(0, 1), R(0, 0));
  return {alpha, beta, gamma};
}

Isometry3 PoseFromVector(const PoseVector& r) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = RotationFromPaperAngles(r.alpha, r.beta, r.gamma);
  X.translation() = Vector3(r.x, r.y, r.z);
  return X;
}

PoseVector VectorFromPose(const Isometry3& X) {
  const Vector3 angles = PaperAnglesFromRotation(X.linear());
  const Vector3& p = X.translation();
  return {p.x(), p.y(), p.z(), angles[0], angles[1], angles[2]};
}

Isometry3 TransformFromXyzRpy(const Vector3& xyz, const Vector3& rpy) {
  Isometry3 X = Isometry3::Identity();
  X.linear() =
      (Eigen::AngleAxisd(rpy[2], Vector3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vector3::UnitY()) *
       Eigen::AngleAxisd(rpy[0], Vector3::UnitX()))
          .toRotationMatrix();
  X.translation() = xyz;
  return X;
}

Matrix3 AxisAngle(const Vector3& n, double angle) {
  return Eigen::AngleAxisd(angle, n).toRotationMatrix();
}

double AngleBetween(const Vector3& a, const Vector3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

double RotationAngle(const Matrix3& Ra, const Matrix3& Rb) {
  const Matrix3 R = Ra.transpose() * Rb;
  // sin θ from the skew part, cos θ from the trace: accurate over [0, π].
  const Vector3 skew(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * skew.norm(), 0.5 * (R.trace() - 1.0));
}

Vector3 Slerp(const Vector3& O1, const Vector3& O2, double u) {
  const double phi = AngleBetween(O1, O2);
  if (phi < 1e-9) return ((1.0 - u) * O1 + u * O2).normalized();
  const double s = std::sin(phi);
  return (O1 * std::sin((1.0 - u) * phi) + O2 * std::sin(u * phi)) / s;
}

double DistanceToSegment(const Vector3& p, const Vector3& a, const Vector3& b) {
  const Vector3 ab = b - a;
  const double length_squared = ab.squaredNorm();
  if (length_squared == 0.0) return (p - a).norm();
  const double s = std::clamp((p - a).dot(ab) / length_squared, 0.0, 1.0);
  return (p - (a + s * ab)).norm();
}

double AngleToArc(const Vector3& o, const Vector3& o1, const Vector3& n, double phi) {
  if (phi <= 0.0) return AngleBetween(o, o1);
  // Project o onto the plane of the great circle (normal n); its angle along the circle from o1.
  const Vector3 in_plane = o - n * n.dot(o);
  const Vector3 e1 = o1;
  const Vector3 e2 = n.cross(o1);
  if (in_plane.norm() < 1e-15) return std::numbers::pi / 2;  // o is a pole of the circle
  const double theta = std::atan2(in_plane.dot(e2), in_plane.dot(e1));
  if (theta >= 0.0 && theta <= phi) {
    // Nearest point is inside the arc: the angle to the circle.
    return std::atan2(std::abs(n.dot(o)), in_plane.norm());
  }
  const Vector3 o2 = std::cos(phi) * e1 + std::sin(phi) * e2;
  return std::min(AngleBetween(o, o1), AngleBetween(o, o2));
}

double WrapAngle(double angle) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle + std::numbers::pi, kTwoPi);
  if (wrapped <= 0.0) wrapped += kTwoPi;
  return wrapped - std::numbers::pi;
}

void ClosestPointsOfLines(const Vector3& p_a, const Vector3& z_a, const Vector3& p_b,
                          const Vector3& z_b, Vector3* on_a, Vector3* on_b) {
  const Vector3 w0 = p_a - p_b;
  const double b = z_a.dot(z_b);
  const double d = z_a.dot(w0);
  const double e = z_b.dot(w0);
  const double denominator = 1.0 - b * b;
  *on_a = p_a + z_a * ((b * e - d) / denominator);
  *on_b = p_b + z_b * ((e - b * d) / denominator);
}

}  // namespace cellpath::core
