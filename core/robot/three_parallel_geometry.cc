#include "core/robot/three_parallel_geometry.h"

#include <array>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/geometry/pose.h"

namespace cellpath::core {

namespace {
// Geometry checks at q = 0 (unit vectors and metres).
constexpr double kGeometryTolerance = 1e-9;
// Shortest upper arm and forearm across axis 2 [m].
constexpr double kShortestLink = 1e-6;
}  // namespace

bool DeriveThreeParallelGeometry(const RobotModel& robot, ThreeParallelGeometry* geometry,
                                 std::string* reason) {
  std::array<Isometry3, kDof> X_B;
  robot.JointFrames(Joints::Zero(), &X_B);
  std::array<Vector3, kDof> z, o;  // axes and a point of each, base frame
  for (int i = 0; i < kDof; ++i) {
    z[i] = (X_B[i].linear() * robot.joints()[i].axis).normalized();
    o[i] = X_B[i].translation();
  }
  const Isometry3 X_BF0 = robot.ForwardKinematics(Joints::Zero());
  const double cross23 = z[1].cross(z[2]).norm();
  const double cross24 = z[1].cross(z[3]).norm();
  const double cross12 = z[0].cross(z[1]).norm();
  const double cross25 = z[1].cross(z[4]).norm();
  const double cross56 = z[4].cross(z[5]).norm();
  if (cross23 > kGeometryTolerance) {
    *reason = absl::StrCat("axes 2 and 3 are not parallel: |z2×z3| = ", cross23);
    return false;
  }
  if (cross24 > kGeometryTolerance) {
    *reason = absl::StrCat("axes 2 and 4 are not parallel: |z2×z4| = ", cross24);
    return false;
  }
  if (cross12 <= kGeometryTolerance) {
    *reason = absl::StrCat("axes 1 and 2 are parallel: |z1×z2| = ", cross12);
    return false;
  }
  if (cross25 <= kGeometryTolerance) {
    *reason = absl::StrCat("axes 2 and 5 are parallel: |z2×z5| = ", cross25);
    return false;
  }
  if (cross56 <= kGeometryTolerance) {
    *reason = absl::StrCat("axes 5 and 6 are parallel: |z5×z6| = ", cross56);
    return false;
  }
  // Closest points of axes 5 and 6.
  Vector3 on5, on6;
  ClosestPointsOfLines(o[4], z[4], o[5], z[5], &on5, &on6);
  const double distance56 = (on5 - on6).norm();
  if (distance56 > kGeometryTolerance) {
    *reason = absl::StrCat("axes 5 and 6 do not intersect: they are ", distance56, " m apart");
    return false;
  }
  ThreeParallelGeometry& g = *geometry;
  g.h1 = z[0];
  g.h = z[1];
  g.sigma3 = z[2].dot(g.h) > 0 ? 1.0 : -1.0;
  g.sigma4 = z[3].dot(g.h) > 0 ? 1.0 : -1.0;
  g.h5 = z[4];
  g.h6 = z[5];
  const Vector3 c56 = 0.5 * (on5 + on6);
  g.p01 = o[0];
  g.p12 = o[1] - o[0];
  g.p23 = o[2] - o[1];
  g.p34 = o[3] - o[2];
  g.p45 = c56 - o[3];
  g.p6F = X_BF0.translation() - c56;
  g.R_BF0 = X_BF0.linear();

  const Vector3& h = g.h;
  const auto perp = [&h](const Vector3& v) -> Vector3 { return v - h.dot(v) * h; };
  g.h1_h = g.h1.dot(h);
  g.h_perp1 = h - g.h1_h * g.h1;
  g.h1_x_h = g.h1.cross(h);
  g.d1 = h.dot(g.p12 + g.p23 + g.p34 + g.p45);
  g.h5_h6 = g.h5.dot(g.h6);
  g.h6_perp5 = g.h6 - g.h5_h6 * g.h5;
  g.h5_x_h6 = g.h5.cross(g.h6);
  g.A5 = h.dot(g.h6_perp5);
  g.B5 = h.dot(g.h5_x_h6);
  g.phi5 = std::atan2(g.B5, g.A5);
  g.C5 = h.dot(g.h5) * g.h5_h6;
  // u6: the unit vector ⟂ h6 nearest the base axis h6 is least aligned with.
  Vector3 axis = Vector3::UnitX();
  if (std::abs(g.h6.y()) < std::abs(g.h6[0]) && std::abs(g.h6.y()) <= std::abs(g.h6.z())) {
    axis = Vector3::UnitY();
  } else if (std::abs(g.h6.z()) < std::abs(g.h6[0])) {
    axis = Vector3::UnitZ();
  }
  g.u6 = (axis - axis.dot(g.h6) * g.h6).normalized();
  g.h6_x_u6 = g.h6.cross(g.u6);
  g.F_h6 = g.R_BF0.transpose() * g.h6;
  g.F_u6 = g.R_BF0.transpose() * g.u6;
  g.F_v6 = g.R_BF0.transpose() * g.h6_x_u6;
  g.F_p6F = g.R_BF0.transpose() * g.p6F;
  g.p23_perp = perp(g.p23);
  g.p34_perp = perp(g.p34);
  g.h_x_p34 = h.cross(g.p34_perp);
  const double L2 = g.p23_perp.norm(), L3 = g.p34_perp.norm();
  if (L2 < kShortestLink) {
    *reason = absl::StrCat("axes 2 and 3 coincide (", L2, " m apart)");
    return false;
  }
  if (L3 < kShortestLink) {
    *reason = absl::StrCat("axes 3 and 4 coincide (", L3, " m apart)");
    return false;
  }
  g.A3 = g.p23_perp.dot(g.p34_perp);
  g.B3 = g.p23_perp.dot(g.h_x_p34);
  g.phi3 = std::atan2(g.B3, g.A3);
  g.L2L3_squared = L2 * L2 * L3 * L3;
  g.half_L2_L3_squares = 0.5 * (L2 * L2 + L3 * L3);
  g.p45_perp = perp(g.p45);
  g.h_x_p45 = h.cross(g.p45);
  g.h_p45 = h.dot(g.p45);
  reason->clear();
  return true;
}

}  // namespace cellpath::core
