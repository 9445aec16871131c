#pragma once
/// The three-parallel family's geometry: arms whose axes 2, 3, 4 are parallel and whose axes
/// 5 and 6 intersect (the UR family, offset wrist), in product-of-exponentials form at q = 0
/// (Elias and Wen, "IK-Geo: Unified robot inverse kinematics using subproblem decomposition"):
/// X_BF(q) = e^{ĥ1·q1}···e^{ĥ6·q6}·X_BF(0) with unit axes h_i through points of the base
/// frame, read off the URDF chain numerically (axis signs and rotated joint frames included).
/// The solver (core/robot/three_parallel_solver.h) reads only this.

#include <string>

#include "core/robot/robot_model.h"

namespace cellpath::core {

struct ThreeParallelGeometry {
  // Axes at q = 0, base frame, unit: h1 = axis 1, h = axis 2 (axes 3 and 4 are σ3·h, σ4·h),
  // h5, h6.
  Vector3 h1, h, h5, h6;
  double sigma3 = 1, sigma4 = 1;
  // Offsets at q = 0 [m], base frame: p01 a point of axis 1; p12, p23, p34 from a point of
  // one axis to one of the next; p45 from axis 4 to the intersection of axes 5 and 6; p6F from
  // that intersection to the flange origin.
  Vector3 p01, p12, p23, p34, p45, p6F;
  Matrix3 R_BF0 = Matrix3::Identity();  // flange orientation at q = 0

  // Derived once, for the solver. ⊥ = the part perpendicular to h.
  Vector3 h_perp1;  // h − (h1·h)·h1
  Vector3 h1_x_h;   // h1 × h
  double h1_h = 0;  // h1·h
  double d1 = 0;    // h·(p12 + p23 + p34 + p45)
  // q5: A5·cos q5 + B5·sin q5 = h·R_10·R_06·h6 − C5.
  double A5 = 0, B5 = 0, C5 = 0;
  double phi5 = 0;   // atan2(B5, A5): q5 = φ5 ± atan2(√(A5² + B5² − c²), c)
  Vector3 h6_perp5;  // h6 − (h5·h6)·h5
  Vector3 h5_x_h6;   // h5 × h6
  double h5_h6 = 0;
  Vector3 u6;  // a unit vector ⟂ h6, and h6 × u6: q6 is read off their images
  Vector3 h6_x_u6;
  Vector3 F_h6, F_u6, F_v6, F_p6F;  // R_BF0ᵀ·h6, ·u6, ·(h6 × u6), ·p6F
  // Elbow: |p23 + e^{ĥ·t3}·p34|⊥² = L2² + L3² + 2·(A3·cos t3 + B3·sin t3), t3 = σ3·q3.
  Vector3 p23_perp, p34_perp, h_x_p34;
  double A3 = 0, B3 = 0, L2L3_squared = 0, half_L2_L3_squares = 0;
  double phi3 = 0;  // atan2(B3, A3): t3 = φ3 ± atan2(√(A3² + B3² − c²), c)
  Vector3 p45_perp, h_x_p45;
  double h_p45 = 0;
};

/// Derives the geometry, checked numerically at q = 0 to 1e-9 (unit vectors and metres): axes
/// 2, 3, 4 parallel, axes 5 and 6 intersecting and not parallel, axis 1 and axis 5 not
/// parallel to axis 2, the upper arm and forearm of nonzero length across axis 2 (1e-6 m).
/// False with *reason naming the failed check and its value (e.g. "axes 2 and 4 are not
/// parallel: |z2×z4| = 1e-06") otherwise.
bool DeriveThreeParallelGeometry(const RobotModel& robot, ThreeParallelGeometry* geometry,
                                 std::string* reason);

}  // namespace cellpath::core
