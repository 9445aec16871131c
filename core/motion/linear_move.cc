#include "core/motion/linear_move.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {
namespace {

Matrix3 RotZ(double angle) { return AxisAngle(Vector3::UnitZ(), angle); }

}  // namespace

Vector3 LinearMove::Axis(double u) const { return AxisAngle(normal, axis_angle * u) * R1.col(2); }

void LinearMove::Pose(double u, Vector3* p, Matrix3* R) const {
  *p = p1 + (p2 - p1) * u;
  *R = AxisAngle(normal, axis_angle * u) * R1 * RotZ(spin * u);
}

void LinearMove::Motion(double u, double u_dot, double u_ddot, Vector3* p, Matrix3* R, Twist* V,
                        Twist* A) const {
  Pose(u, p, R);
  const Vector3 dp = p2 - p1;
  const Vector3 O = R->col(2);
  // dR/du·Rᵀ = [φ n + ψ O]×, and dO/du = φ n × O.
  const Vector3 w = axis_angle * normal + spin * O;
  V->head<3>() = dp * u_dot;
  V->tail<3>() = w * u_dot;
  A->head<3>() = dp * u_ddot;
  A->tail<3>() = w * u_ddot + (spin * axis_angle * u_dot * u_dot) * normal.cross(O);
}

absl::StatusOr<LinearMove> MakeLinearMove(const Waypoint& from, const Waypoint& to, int to_index,
                                          double feed, double angular_feed) {
  if (std::string v = RangeViolation(feed * 1e3, kFeedRange, kUnitMmPerS); !v.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("waypoint ", to_index, " (line ", to.source_line, "): feed ", v));
  }
  if (std::string v = RangeViolation(angular_feed / kDegree, kAngularFeedRange, kUnitDegPerS);
      !v.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("waypoint ", to_index, " (line ", to.source_line, "): angular feed ", v));
  }
  LinearMove m;
  m.p1 = from.p;
  m.p2 = to.p;
  m.R1 = from.R;
  m.R2 = to.R;
  m.feed = feed;
  m.waypoint = to_index;
  const Vector3 dp = to.p - from.p;
  m.length = dp.norm();
  m.direction = m.length > 0 ? Vector3(dp / m.length) : Vector3::Zero();

  const Vector3 O1 = from.R.col(2), O2 = to.R.col(2);
  m.axis_angle = AngleBetween(O1, O2);
  const Vector3 cross = O1.cross(O2);
  if (cross.norm() > 1e-12) {
    m.normal = cross.normalized();
  } else if (m.axis_angle > std::numbers::pi / 2) {
    // Antipodal axes: no unique great circle. Turn about the tool's own x axis.
    m.normal = from.R.col(0);
  } else {
    m.normal = from.R.col(0);  // φ ≈ 0: n is irrelevant
    m.axis_angle = 0.0;
  }
  // Spin ψ: Rot(n, φ)·R1·Rz(ψ) = R2, so Rz(ψ) = R1ᵀ·Rot(n, φ)ᵀ·R2.
  const Matrix3 M = from.R.transpose() * AxisAngle(m.normal, m.axis_angle).transpose() * to.R;
  m.spin = std::atan2(M(1, 0), M(0, 0));
  if (from.gamma && to.gamma) {
    // Keep the turn the user wrote (e.g. γ from 0° to 270°): the 2π copy of ψ nearest Δγ.
    const double dgamma = *to.gamma - *from.gamma;
    m.spin += 2.0 * std::numbers::pi * std::round((dgamma - m.spin) / (2.0 * std::numbers::pi));
  }
  m.rotation_angle = std::max(RotationAngle(from.R, to.R), std::abs(m.spin));
  m.rotation_angle = std::max(m.rotation_angle, m.axis_angle);
  m.duration = std::max(m.length / feed, m.rotation_angle / angular_feed);
  if (!(m.duration > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("waypoint ", to_index, " (line ", to.source_line,
                                                   ") repeats the previous pose"));
  }
  return m;
}

}  // namespace cellpath::core
