#include "core/robot/opw_geometry.h"

#include <array>
#include <cmath>

#include <Eigen/Geometry>
#include "absl/strings/str_cat.h"
#include "core/geometry/pose.h"
#include "core/robot/ik_internal.h"

namespace cellpath::core {

namespace {
// Geometry checks at q = 0 (unit vectors and metres).
constexpr double kGeometryTolerance = 1e-9;
}  // namespace

bool DeriveOpwGeometry(const RobotModel& robot, OpwGeometry* geometry, std::string* reason_out) {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  ik_internal::IkChainAccess::InternalFrames(robot, Joints::Zero(), &R, &p);
  std::array<Vector3, kDof> z;
  for (int i = 0; i < kDof; ++i) z[i] = R[i].col(2);
  const Matrix3 R_BF0 = R[5] * ik_internal::IkChainAccess::FlangeRotation(robot);
  const Vector3 p_BF0 = p[5] + R[5] * ik_internal::IkChainAccess::FlangeTranslation(robot);

  std::string reason;
  Vector3 p_BW = Vector3::Zero();
  const double dot12 = std::abs(z[0].dot(z[1]));
  const double cross23 = z[1].cross(z[2]).norm();
  const double dot45 = std::abs(z[3].dot(z[4]));
  const double dot56 = std::abs(z[4].dot(z[5]));
  if (dot12 > kGeometryTolerance) {
    reason = absl::StrCat("axes 1 and 2 are not perpendicular: |z1·z2| = ", dot12);
  } else if (cross23 > kGeometryTolerance) {
    reason = absl::StrCat("axes 2 and 3 are not parallel: |z2×z3| = ", cross23);
  } else if (dot45 > kGeometryTolerance) {
    reason = absl::StrCat("axes 4 and 5 are not perpendicular: |z4·z5| = ", dot45);
  } else if (dot56 > kGeometryTolerance) {
    reason = absl::StrCat("axes 5 and 6 are not perpendicular: |z5·z6| = ", dot56);
  } else {
    // Closest points of axes 4 and 5 (not parallel: they are perpendicular).
    Vector3 on4, on5;
    ClosestPointsOfLines(p[3], z[3], p[4], z[4], &on4, &on5);
    const double distance45 = (on4 - on5).norm();
    p_BW = 0.5 * (on4 + on5);
    const Vector3 from6 = p_BW - p[5];
    const double distance6 = (from6 - from6.dot(z[5]) * z[5]).norm();
    if (distance45 > kGeometryTolerance) {
      reason =
          absl::StrCat("axes 4, 5, 6 do not intersect: axes 4 and 5 are ", distance45, " m apart");
    } else if (distance6 > kGeometryTolerance) {
      reason =
          absl::StrCat("axes 4, 5, 6 do not intersect: axis 6 passes ", distance6,
                       " m from the intersection of axes 4 and 5 (the wrist is not spherical)");
    }
  }

  OpwGeometry& g = *geometry;
  if (reason.empty()) {
    // Frame A.
    const Vector3 z_A = z[0];
    Vector3 x_A = z[1].cross(z[0]).normalized();
    const Vector3 p_BO = p[0];
    const auto x_of = [&](const Vector3& point) { return (point - p_BO).dot(x_A); };
    if (x_of(p_BW) < -kGeometryTolerance ||
        (std::abs(x_of(p_BW)) <= kGeometryTolerance && x_of(p[1]) < -kGeometryTolerance)) {
      x_A = -x_A;
    }
    const Vector3 y_A = z_A.cross(x_A);
    g.R_BA.col(0) = x_A;
    g.R_BA.col(1) = y_A;
    g.R_BA.col(2) = z_A;
    g.p_BO = p_BO;
    const Vector3 S = g.R_BA.transpose() * (p[1] - p_BO);
    const Vector3 E = g.R_BA.transpose() * (p[2] - p_BO);
    const Vector3 W = g.R_BA.transpose() * (p_BW - p_BO);
    g.b = W.y();
    g.sigma2 = z[1].dot(y_A) > 0 ? 1.0 : -1.0;
    g.sigma3 = z[2].dot(y_A) > 0 ? 1.0 : -1.0;
    g.up = p[1].dot(z_A) < 0 ? -1.0 : 1.0;
    g.shoulder = {S.z(), S.x()};
    g.upper_arm = {E.z() - S.z(), E.x() - S.x()};
    g.forearm = {W.z() - E.z(), W.x() - E.x()};
    g.upper_arm_length = std::hypot(g.upper_arm.re, g.upper_arm.im);
    g.forearm_length = std::hypot(g.forearm.re, g.forearm.im);
    if (g.upper_arm_length < 1e-6) {
      reason = absl::StrCat("axes 2 and 3 coincide (", g.upper_arm_length, " m apart)");
    } else if (g.forearm_length < 1e-6) {
      reason = absl::StrCat("the wrist centre lies on axis 3 (", g.forearm_length, " m from it)");
    } else {
      // e^{iδ} = forearm·conj(upper arm) / (|forearm|·|upper arm|).
      const OpwPlanar u = g.upper_arm, v = g.forearm;
      const double n = g.upper_arm_length * g.forearm_length;
      g.e_i_delta = {(v.re * u.re + v.im * u.im) / n, (v.im * u.re - v.re * u.im) / n};
      g.delta = std::atan2(g.e_i_delta.im, g.e_i_delta.re);
      g.inverse_two_l2_l3 = 1.0 / (2.0 * n);
      g.p_FW = R_BF0.transpose() * (p_BW - p_BF0);

      // Wrist: M = R_B3·T4 is the frame before joint 4 turns; in it axis 4 is e_z, axis 5 at
      // q4 = 0 is w5 = T5·e_z and axis 6 at q4 = q5 = 0 is w6 = T5·T6·e_z. In frame C (columns
      // x_C = w5 × e_z, y_C = w5, z_C = e_z) w6 = (sin λ, 0, cos λ), and
      // Mᵀ·R_BF·TFᵀ = Rz(q4)·T5·Rz(q5)·T6·Rz(q6) turns into H = Rz(q4)·Ry(q5 + λ)·Rz(q6).
      const Matrix3& T4 = ik_internal::IkChainAccess::StepRotation(robot, 3);
      const Matrix3& T5 = ik_internal::IkChainAccess::StepRotation(robot, 4);
      const Matrix3& T6 = ik_internal::IkChainAccess::StepRotation(robot, 5);
      const Matrix3& TF = ik_internal::IkChainAccess::FlangeRotation(robot);
      Matrix3 P;
      Vector3 w5 = T5.col(2);
      w5.z() = 0;
      w5.normalize();
      P.col(2) = Vector3::UnitZ();
      P.col(1) = w5;
      P.col(0) = w5.cross(Vector3::UnitZ());
      const Vector3 w6 = T5 * T6.col(2);
      g.lambda = std::atan2(w6.dot(P.col(0)), w6.dot(P.col(2)));
      const Matrix3 R_y_lambda = Eigen::AngleAxisd(g.lambda, Vector3::UnitY()).toRotationMatrix();
      g.wrist_left = P.transpose() * T4.transpose();
      g.wrist_right = TF.transpose() * (T5 * T6).transpose() * P * R_y_lambda;
      const Matrix3& S2 = ik_internal::IkChainAccess::StepRotation(robot, 2);
      g.axis3_flipped = S2(2, 2) < 0;
      const double phi0 = std::atan2(S2(1, 0), S2(0, 0));
      g.e_i_phi0 = {std::cos(phi0), std::sin(phi0)};
      g.wrist_left_f = g.wrist_left;
      if (g.axis3_flipped) {
        g.wrist_left_f.col(1) = -g.wrist_left_f.col(1);
        g.wrist_left_f.col(2) = -g.wrist_left_f.col(2);
      }
    }
  }
  if (!reason.empty()) {
    *reason_out = reason;
    return false;
  }
  g.step0 = ik_internal::IkChainAccess::StepRotation(robot, 0);
  g.step1 = ik_internal::IkChainAccess::StepRotation(robot, 1);
  reason_out->clear();
  return true;
}

}  // namespace cellpath::core
