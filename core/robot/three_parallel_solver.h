#pragma once
/// The analytic solver of the three-parallel family (core/robot/three_parallel_geometry.h):
/// all 8 branches in closed form by subproblem decomposition, IK-Geo's IK_3_parallel (Elias
/// and Wen): q1 by subproblem 4 (h·e^{−ĥ1·q1}·p_06 = d1, the component of the arm along the
/// parallel axes), q5 by subproblem 4 (h·e^{ĥ5·q5}·h6 = h·R_10·R_06·h6), θ = q2 + q3 + q4 and
/// q6 by subproblem 1, q3 by subproblem 3 (the distance across the parallel axes), q2 by
/// subproblem 1. Subproblems' least-squares cases (no exact solution) give no solution.
///
/// Configuration flags: each is the sign of the derivative of its subproblem's equation at
/// the solution, so it changes exactly where that subproblem's two solutions coincide, and
/// ConfigurationOf computes it from q alone:
///  - shoulder: sign of (h1 × h)·v, v = e^{−ĥ1·q1}·p_06 the wrist point (the intersection of
///    axes 5 and 6) relative to axis 1 in the frame after joint 1: the side of the plane of
///    axis 1 and h the wrist is on (flips where it passes through that plane, the shoulder
///    singularity);
///  - elbow: sign of p23⊥·(h × e^{ĥ·t3}·p34⊥), t3 = ±q3 (the sense of axis 3 about h): which
///    side of the upper arm the forearm bends to (flips stretched or folded);
///  - wrist: sign of h·(h5 × e^{ĥ5·q5}·h6): flips where axis 6 passes parallel to axis 4 (the
///    wrist singularity).

#include "core/robot/ik_internal.h"
#include "core/robot/ik_solver.h"
#include "core/robot/three_parallel_geometry.h"

namespace cellpath::core {

class ThreeParallelSolver final : public IkSolver {
 public:
  /// The robot must be of the family (DeriveThreeParallelGeometry returned true) and outlive
  /// the solver.
  ThreeParallelSolver(const RobotModel& robot, const ThreeParallelGeometry& geometry);

  /// Up to 8 branches, each with its ±2π copies; coinciding branches (a subproblem's two
  /// solutions 1e-12 apart) are reported once. At the wrist singularity (axis 6 ∥ axis 4 to
  /// 1e-10) θ = q2 + q3 + q4 is chosen so that q4 = 0 and q6 carries the rest.
  void SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const override;
  /// The q1 and the q3 nearest q_previous's (its shoulder and elbow away from their
  /// singularities) with both wrists (so q5 may cross the wrist singularity); all 8 branches
  /// when that gives nothing within limits or would move a joint by more than 0.5 rad. At the
  /// wrist singularity q4 is kept from q_previous. q_seed is not used.
  bool SolveNearest(const Isometry3& X_BF, const Joints& q_previous, const Joints& q_seed,
                    IkSolution* solution) const override;
  using IkSolver::SolveNearest;
  Configuration ConfigurationOf(const Joints& q) const override;

  const ThreeParallelGeometry& geometry() const { return geometry_; }

 private:
  // Appends the branches of X_BF: all, or with `nearest` the q1 and the q3 nearest the
  // reference's, with both wrists. skip_duplicates reports coinciding solutions once.
  void SolveBranches(const Isometry3& X_BF, const Joints& reference, bool nearest,
                     bool skip_duplicates, ik_internal::BaseSolutions* out) const;

  ThreeParallelGeometry geometry_;
  ik_internal::JointCopies copies_;
};

}  // namespace cellpath::core
