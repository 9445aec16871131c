#pragma once
/// Poses, the paper's pose vector and tool-axis geometry (SI units: metres, radians).
///
/// Pose convention of the paper (Eq. 1, 6): R = Rx(α)·Ry(β)·Rz(γ) and the tool axis
/// O = R·e_z, which points from the cutter tip toward the spindle.

#include <Eigen/Geometry>

namespace cellpath::core {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Quaternion = Eigen::Quaterniond;
using Isometry3 = Eigen::Isometry3d;

/// The paper's tool pose vector r = [x, y, z, α, β, γ]: position in [m], angles in [rad].
struct PoseVector {
  double x = 0, y = 0, z = 0;
  double alpha = 0, beta = 0, gamma = 0;
};

/// R = Rx(α)·Ry(β)·Rz(γ), angles in [rad].
Matrix3 RotationFromPaperAngles(double alpha, double beta, double gamma);

/// The tool axis O = R·e_z of Eq. 1: (sin β, −sin α cos β, cos α cos β).
Vector3 ToolAxisFromPaperAngles(double alpha, double beta);

/// The paper's angles of a rotation (inverse of RotationFromPaperAngles): α = atan2(−j, k),
/// β = asin(i) (Eq. 6, with atan2 for the full range of α), γ from the remaining spin. At
/// β = ±90° (tool axis along ±x) α is not defined; α = 0 is returned there and γ carries the
/// whole spin, so that RotationFromPaperAngles of the result is still the input rotation.
/// @returns {α, β, γ} in [rad], α and γ in (−π, π], β in [−π/2, π/2].
Vector3 PaperAnglesFromRotation(const Matrix3& R);

/// The pose X = (R(α, β, γ), p) of a pose vector.
Isometry3 PoseFromVector(const PoseVector& r);

/// The pose vector of a pose (PaperAnglesFromRotation for the angles).
PoseVector VectorFromPose(const Isometry3& X);

/// A rigid transform from URDF-style xyz [m] and roll-pitch-yaw [rad]:
/// R = Rz(yaw)·Ry(pitch)·Rx(roll).
Isometry3 TransformFromXyzRpy(const Vector3& xyz, const Vector3& rpy);

/// Rotation by `angle` [rad] about the unit axis `n` (right hand).
Matrix3 AxisAngle(const Vector3& n, double angle);

/// The angle between two nonzero vectors in [0, π], accurate near 0 and π
/// (atan2 of the cross and dot products, not acos).
double AngleBetween(const Vector3& a, const Vector3& b);

/// The geodesic angle of the rotation Ra^T·Rb in [0, π].
double RotationAngle(const Matrix3& Ra, const Matrix3& Rb);

/// Eq. 3: spherical linear interpolation between unit vectors O1 and O2 at progress u ∈ [0, 1]
/// (u = ω(t)·t / φ). For φ → 0 it reduces to the normalized Lerp; O1 = −O2 has no unique
/// great circle and is the caller's to resolve (see core/motion/linear_move.h).
Vector3 Slerp(const Vector3& O1, const Vector3& O2, double u);

/// The distance from point p to the segment [a, b]; a == b is allowed.
double DistanceToSegment(const Vector3& p, const Vector3& a, const Vector3& b);

/// The angle [rad] from unit vector o to the nearest point of the great-circle arc that
/// rotates unit vector o1 about unit axis n by angles in [0, phi] (phi ≥ 0).
double AngleToArc(const Vector3& o, const Vector3& o1, const Vector3& n, double phi);

/// Wraps an angle into (−π, π].
double WrapAngle(double angle);

/// The closest points of two lines through p_a and p_b with unit directions z_a and z_b,
/// which must not be parallel: *on_a on the first, *on_b on the second.
void ClosestPointsOfLines(const Vector3& p_a, const Vector3& z_a, const Vector3& p_b,
                          const Vector3& z_b, Vector3* on_a, Vector3* on_b);

}  // namespace cellpath::core
