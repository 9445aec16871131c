#pragma once
/// The OPW family's geometry (ortho-parallel arm with a spherical wrist: Brandstötter,
/// Angerer, Hofbaur, "An analytical solution of the inverse kinematics problem of industrial
/// serial manipulators with an ortho-parallel basis and a spherical wrist", 2014), read off the
/// URDF chain at q = 0: axis directions and signs, zero offsets, rotated flange frames. The
/// solver (core/robot/opw_solver.h) reads only this.

#include <string>

#include "core/robot/robot_model.h"

namespace cellpath::core {

/// A complex number z + i·x in the arm plane (plain struct: std::complex multiplies through a
/// slow NaN-aware library call without -ffast-math).
struct OpwPlanar {
  double re = 0;
  double im = 0;
};

/// Frame A: origin on axis 1, z_A = axis 1 (URDF sign), x_A ⟂ axis 2 pointing to the wrist
/// centre at q = 0, y_A = z_A × x_A = ±axis 2. For q1 = 0 the wrist centre moves in the plane
/// y_A = b; the arm plane is (z_A, x_A), written as complex numbers z + i·x, in which joints
/// 2 and 3 turn by σ2·q2 and σ3·q3. The wrist solves H = Rz(q4)·Ry(q5 + λ)·Rz(q6) with
/// H = wrist_left·R_B3ᵀ·R_BF·wrist_right, R_B3 the internal frame after joint 3 (see
/// RobotModel::InternalFrames).
struct OpwGeometry {
  Matrix3 R_BA = Matrix3::Identity();
  Vector3 p_BO = Vector3::Zero();  // origin of A [m], base frame
  Vector3 p_FW = Vector3::Zero();  // wrist centre in the flange frame [m]
  double b = 0;                    // lateral offset of the wrist centre [m]
  OpwPlanar shoulder;              // axis 2 in the arm plane [m]
  OpwPlanar upper_arm;             // axis 2 → axis 3 at q = 0 [m]
  OpwPlanar forearm;               // axis 3 → wrist centre at q = 0 [m]
  OpwPlanar e_i_delta;             // unit, forearm direction relative to the upper arm
  double delta = 0;                // its angle [rad]
  double upper_arm_length = 0;
  double forearm_length = 0;
  double inverse_two_l2_l3 = 0;   // 1 / (2·upper_arm_length·forearm_length)
  double sigma2 = 1, sigma3 = 1;  // ±1: sense of joints 2 and 3 about +y_A
  double up = 1;                  // ±1: z_A (+1) or −z_A (−1) is "up" for the elbow flag
  double lambda = 0;              // angle of axis 6 from axis 4 about axis 5 at q = 0 [rad]
  Matrix3 wrist_left = Matrix3::Identity();
  Matrix3 wrist_right = Matrix3::Identity();
  // Axes 2 and 3 are parallel, so step 2 = Rz(φ0)·F with F = I (same sense) or Rx(π):
  // R_B3ᵀ·R = F·Rz(γ)·(step0·Rz(q1)·step1)ᵀ·R with γ = −(q2 + q3 + φ0) (F = I) or
  // q3 − q2 − φ0 (F = Rx(π)). wrist_left_f = wrist_left·F.
  OpwPlanar e_i_phi0;
  bool axis3_flipped = false;
  Matrix3 wrist_left_f = Matrix3::Identity();
  // The rotations of the first two internal steps (RobotModel::InternalFrames).
  Matrix3 step0 = Matrix3::Identity();
  Matrix3 step1 = Matrix3::Identity();
};

/// Derives the OPW geometry, checked numerically at q = 0 to 1e-9: axis 1 ⟂ axis 2, axis 2 ∥
/// axis 3, axis 4 ⟂ axis 5 ⟂ axis 6, axes 4, 5, 6 through one point. False with *reason naming
/// the failed check and its value (e.g. "axes 2 and 3 are not parallel: |z2×z3| = 1e-06")
/// when the arm is not OPW; a URDF that is only nearly OPW (rpy written as 1.5708) is not.
bool DeriveOpwGeometry(const RobotModel& robot, OpwGeometry* geometry, std::string* reason);

}  // namespace cellpath::core
