#include "core/robot/opw_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/robot/fast_math_internal.h"

namespace cellpath::core {

namespace {

using ik_internal::BaseSolutions;
using ik_internal::kBranchJump;
using ik_internal::kPi;
using ik_internal::kTwoPi;
using ik_internal::Sign;
using ik_internal::Wrap;
using ik_internal::WrapNear;

// The wrist centre may lie this far inside the unreachable cylinder around axis 1 [m].
constexpr double kReachTolerance = 1e-9;
// Law-of-cosines argument clamped onto ±1 within this band (≈ 1e-11 m of reach).
constexpr double kElbowTolerance = 1e-10;
// |sin(q5 + λ)| below this is the wrist singularity: q4 is kept, q6 carries the rest. Above
// it q4 = atan2(·) of entries of size |sin(q5 + λ)| has an error ≈ 1e-16 / |sin| rad, which q6
// compensates exactly; below it keeping q4 costs at most |sin|·π rad of orientation.
constexpr double kWristSingular = 1e-10;
// Branches closer than this to each other are reported once [m and unitless].
constexpr double kDuplicate = 1e-12;

// v ← Rz(−angle)·v given cos and sin: mixes the first two entries.
inline Vector3 RotateMinusZ(double c, double s, const Vector3& v) {
  return Vector3(c * v.x() + s * v.y(), c * v.y() - s * v.x(), v.z());
}

// Per-pose data shared by the branches.
struct PoseTarget {
  Vector3 p_AW;  // wrist centre in A
  // Columns 0 and 2 of M0 = step0ᵀ·R_BF·wrist_right: the wrist reads no more of H.
  Vector3 m0, m2;
};
// What both elbows of one shoulder branch share.
struct ShoulderSolution {
  double c1, s1;   // e^{i·q1}
  bool q1_free;    // wrist centre on axis 1 (b = 0): q1 is the reference
  double x_w;      // wrist centre along x_A(q1) [m]
  OpwPlanar d;     // wrist centre − shoulder in the arm plane [m]
  double k;        // cos(β + δ) from the law of cosines
  double sin_abs;  // |sin(β + δ)|
  // Columns 0 and 2 of N = (step0·Rz(q1)·step1)ᵀ·R_BF·wrist_right.
  Vector3 n0, n2;
};
// One (shoulder, elbow) branch up to the angles: every atan2 is left for the end, where
// they run two at a time (FastAtan2x2) and the branches' division chains overlap.
struct ArmSolution {
  int shoulder_index;           // 0: shoulder +1, 1: shoulder −1
  double elbow_sign;            // up·elbow: β + δ = elbow_sign·acos(k)
  double c2, s2;                // e^{i·q2}
  double c3, s3;                // e^{i·q3}
  Configuration configuration;  // shoulder and elbow flags
  // Wrist H = wrist_left_f·Rz(γ)·N = Rz(a)·Ry(b)·Rz(c): a = atan2(a_y, a_x) (unnormalized),
  // b = atan2(sin_b, cos_b), c = atan2(n10, n00) with Rz(c) = Ry(−b)·Rz(−a)·H up to a
  // positive factor (sin b).
  double sin_b, cos_b;
  double a_y, a_x;
  double n10, n00;
  double a;  // a when singular (the reference)
  bool singular;
};
// The OPW solver's steps on its geometry and the joint copies.
struct OpwKernel {
  const OpwGeometry& opw_;
  const ik_internal::JointCopies& copies_;

  PoseTarget MakeTarget(const Isometry3& X_BF) const;
  // False when the shoulder branch has no solution (wrist centre out of reach).
  bool SolveShoulder(const PoseTarget& target, int shoulder, double q1_reference,
                     ShoulderSolution* out) const;
  // The elbow of an arm branch: e^{i·q2}, e^{i·q3} and the shoulder and elbow flags.
  void SolveArm(const ShoulderSolution& shoulder, int elbow, ArmSolution* arm) const;
  // The wrist of an arm branch after SolveArm; at the wrist singularity a = q4_reference.
  void SolveWrist(const ShoulderSolution& shoulder, double q4_reference, ArmSolution* arm) const;
  // Appends the solutions of the listed {shoulder, elbow} branches (one or two wrists each).
  // skip_duplicates drops the elbow −1 branch where it coincides with +1; paired computes
  // the angles two at a time (FastAtan2x2) instead of with the scalar FastAtan2.
  void SolveBranches(const PoseTarget& target, const int (*branches)[2], int count,
                     const Joints& reference, bool skip_duplicates, bool paired,
                     BaseSolutions* out) const;
  // Position-part flags of q and how close q is to the shoulder and elbow singularities.
  void ArmConfiguration(const Joints& q, Configuration* configuration, double* x_w,
                        double* sin_elbow) const;
  bool SolveNearestAnalytic(const Isometry3& X_BF, const Joints& q_previous,
                            IkSolution* solution) const;
};

PoseTarget OpwKernel::MakeTarget(const Isometry3& X_BF) const {
  PoseTarget target;
  const Matrix3& R = X_BF.linear();
  const Vector3 p_BW = X_BF.translation() + R * opw_.p_FW;
  target.p_AW = opw_.R_BA.transpose() * (p_BW - opw_.p_BO);
  const Matrix3& S0 = opw_.step0;
  target.m0.noalias() = S0.transpose() * (R * opw_.wrist_right.col(0));
  target.m2.noalias() = S0.transpose() * (R * opw_.wrist_right.col(2));
  return target;
}

bool OpwKernel::SolveShoulder(const PoseTarget& target, int shoulder, double q1_reference,
                              ShoulderSolution* out) const {
  const OpwGeometry& g = opw_;
  const double X = target.p_AW.x();
  const double Y = target.p_AW.y();
  const double Z = target.p_AW.z();
  const double r2 = X * X + Y * Y;
  // x_w² + b² = X² + Y²: the wrist centre must be outside the cylinder of radius |b|.
  const double discriminant = r2 - g.b * g.b;
  if (discriminant < 0 && discriminant < -kReachTolerance * (std::sqrt(r2) + std::abs(g.b))) {
    return false;
  }
  const double x_w = shoulder * std::sqrt(std::max(discriminant, 0.0));

  // Planar 2R in the arm plane: |upper + e^{iβ}·forearm| = |d|, d = wrist − shoulder.
  const OpwPlanar d = {Z - g.shoulder.re, x_w - g.shoulder.im};
  double k = (d.re * d.re + d.im * d.im - g.upper_arm_length * g.upper_arm_length -
              g.forearm_length * g.forearm_length) *
             g.inverse_two_l2_l3;
  if (k > 1.0 + kElbowTolerance || k < -1.0 - kElbowTolerance) return false;
  k = std::clamp(k, -1.0, 1.0);

  // e^{i·q1} = (X + iY) / (x_w + i·b).
  double c1, s1;
  out->q1_free = r2 < 1e-24;  // wrist centre on axis 1 (b = 0): q1 is free, keep the reference
  if (out->q1_free) {
    c1 = std::cos(q1_reference);
    s1 = std::sin(q1_reference);
  } else {
    const double re = X * x_w + Y * g.b;
    const double im = Y * x_w - X * g.b;
    const double inverse = 1.0 / std::sqrt(re * re + im * im);
    c1 = re * inverse;
    s1 = im * inverse;
  }
  out->c1 = c1;
  out->s1 = s1;
  out->x_w = x_w;
  out->d = d;
  out->k = k;
  out->sin_abs = std::sqrt(1.0 - k * k);
  // N = step_[1]ᵀ·Rz(−q1)·M0, columns 0 and 2.
  const Matrix3& S1 = opw_.step1;
  out->n0.noalias() = S1.transpose() * RotateMinusZ(c1, s1, target.m0);
  out->n2.noalias() = S1.transpose() * RotateMinusZ(c1, s1, target.m2);
  return true;
}

void OpwKernel::SolveArm(const ShoulderSolution& shoulder, int elbow, ArmSolution* arm) const {
  const OpwGeometry& g = opw_;
  const OpwPlanar& d = shoulder.d;
  // e^{i(β+δ)} with sin(β+δ) of sign up·elbow; e^{iβ} = e^{i(β+δ)}·conj(e^{iδ}).
  const double k = shoulder.k;
  arm->elbow_sign = g.up * elbow;
  const double sin_bd = arm->elbow_sign * shoulder.sin_abs;
  const OpwPlanar e_b = {k * g.e_i_delta.re + sin_bd * g.e_i_delta.im,
                         sin_bd * g.e_i_delta.re - k * g.e_i_delta.im};
  // m = upper + e^{iβ}·forearm; e^{iα} = d·conj(m) / |d·conj(m)|.
  const OpwPlanar m = {g.upper_arm.re + e_b.re * g.forearm.re - e_b.im * g.forearm.im,
                       g.upper_arm.im + e_b.re * g.forearm.im + e_b.im * g.forearm.re};
  double ca = d.re * m.re + d.im * m.im;
  double sa = d.im * m.re - d.re * m.im;
  const double na2 = ca * ca + sa * sa;
  if (na2 < 1e-300) {
    ca = 1.0;  // wrist centre on axis 2: q2 is free
    sa = 0.0;
  } else {
    const double inverse = 1.0 / std::sqrt(na2);
    ca *= inverse;
    sa *= inverse;
  }
  const double c2 = ca, s2 = g.sigma2 * sa;
  const double c3 = e_b.re, s3 = g.sigma3 * e_b.im;
  arm->c2 = c2;
  arm->s2 = s2;
  arm->c3 = c3;
  arm->s3 = s3;
  arm->configuration.shoulder = Sign(shoulder.x_w);
  arm->configuration.elbow = Sign(sin_bd * g.up);
}

void OpwKernel::SolveWrist(const ShoulderSolution& shoulder, double q4_reference,
                           ArmSolution* arm) const {
  const OpwGeometry& g = opw_;
  const double c2 = arm->c2, s2 = arm->s2, c3 = arm->c3, s3 = arm->s3;
  // V = Rz(γ)·N: e^{iγ} = conj(e^{i(q2 + q3 + φ0)}) or e^{iq3}·conj(e^{i(q2 + φ0)}).
  const OpwPlanar& f = g.e_i_phi0;
  const double c20 = c2 * f.re - s2 * f.im, s20 = c2 * f.im + s2 * f.re;  // e^{i(q2 + φ0)}
  double cg, sg;
  if (g.axis3_flipped) {
    cg = c3 * c20 + s3 * s20;
    sg = s3 * c20 - c3 * s20;
  } else {
    cg = c20 * c3 - s20 * s3;
    sg = -(c20 * s3 + s20 * c3);
  }
  // Columns 0 and 2 of H = wrist_left_f·V.
  const Vector3 h0 = g.wrist_left_f * RotateMinusZ(cg, -sg, shoulder.n0);
  const Vector3 h2 = g.wrist_left_f * RotateMinusZ(cg, -sg, shoulder.n2);
  // H = Rz(a)·Ry(b)·Rz(c): third column (ca·sb, sa·sb, cb).
  const double sin_b2 = h2.x() * h2.x() + h2.y() * h2.y();
  const double sin_b = std::sqrt(sin_b2);
  const double cos_b = h2.z();
  arm->sin_b = sin_b;
  arm->cos_b = cos_b;
  arm->singular = sin_b < kWristSingular;
  if (arm->singular) {
    arm->a = q4_reference;
    const double c4 = std::cos(q4_reference), s4 = std::sin(q4_reference);
    arm->a_x = c4;
    arm->a_y = s4;
    // c from the residual Rz(c) = Ry(−b)·Rz(−a)·H, so the pose is exact whatever a's
    // rounding. (sin_b, cos_b) is a unit vector to rounding: H is a rotation.
    arm->n00 = cos_b * (c4 * h0.x() + s4 * h0.y()) - sin_b * h0.z();
    arm->n10 = -s4 * h0.x() + c4 * h0.y();
  } else {
    // The same residual times sin b > 0 (e^{ia} = (h2.x, h2.y) / sin b): no division.
    arm->a_x = h2.x();
    arm->a_y = h2.y();
    arm->n00 = cos_b * (h2.x() * h0.x() + h2.y() * h0.y()) - sin_b2 * h0.z();
    arm->n10 = -h2.y() * h0.x() + h2.x() * h0.y();
  }
}

void OpwKernel::SolveBranches(const PoseTarget& target, const int (*branches)[2], int count,
                              const Joints& reference, bool skip_duplicates, bool paired,
                              BaseSolutions* out) const {
  std::array<ShoulderSolution, 2> shoulders;
  std::array<int, 2> state = {0, 0};  // 0: not solved, 1: solved, −1: out of reach
  std::array<ArmSolution, 4> arms;
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const int shoulder = branches[i][0], elbow = branches[i][1];
    const int index = shoulder < 0 ? 1 : 0;
    if (state[index] == 0)
      state[index] = SolveShoulder(target, shoulder, reference[0], &shoulders[index]) ? 1 : -1;
    if (state[index] < 0) continue;
    // At the stretched or folded elbow both elbow branches coincide.
    if (skip_duplicates && elbow < 0 && shoulders[index].sin_abs <= kDuplicate) continue;
    ArmSolution& arm = arms[n++];
    arm.shoulder_index = index;
    SolveArm(shoulders[index], elbow, &arm);
  }
  // Every atan2 two at a time, in two rounds: first the shoulders and q2; then, for the arms
  // whose q1, q2 and q3 have a copy inside the limits, (a, b) of each and c of two arms at a
  // time. Along a path (SolveNearest: one branch,
  // smoothly varying angles) the scalar FastAtan2's branches predict well and it is faster;
  // over random poses the paired one is.
  const auto atan2_pair = [paired](double y0, double x0, double y1, double x1, double* angle0,
                                   double* angle1) {
    if (paired) {
      internal::FastAtan2x2(y0, x0, y1, x1, angle0, angle1);
    } else {
      *angle0 = internal::FastAtan2(y0, x0);
      *angle1 = internal::FastAtan2(y1, x1);
    }
  };
  // Round one: q1 and acos(k) = atan2(|sin(β + δ)|, k) of each solved shoulder, then q2 of
  // every arm; q3 = σ3·(β) with β = elbow_sign·acos(k) − δ needs no atan2 of its own.
  std::array<double, 2> q1 = {reference[0], reference[0]}, theta = {0.0, 0.0};
  {
    const bool solved0 = state[0] > 0, solved1 = state[1] > 0;
    const bool free0 = !solved0 || shoulders[0].q1_free, free1 = !solved1 || shoulders[1].q1_free;
    double angle0, angle1;
    if (paired & !free0 & !free1) {
      internal::FastAtan2x2(shoulders[0].s1, shoulders[0].c1, shoulders[1].s1, shoulders[1].c1,
                            &angle0, &angle1);
      q1[0] = WrapNear(angle0);
      q1[1] = WrapNear(angle1);
    } else {
      if (!free0) q1[0] = WrapNear(internal::FastAtan2(shoulders[0].s1, shoulders[0].c1));
      if (!free1) q1[1] = WrapNear(internal::FastAtan2(shoulders[1].s1, shoulders[1].c1));
    }
    if (paired) {
      internal::FastAtan2x2(solved0 ? shoulders[0].sin_abs : 0.0, solved0 ? shoulders[0].k : 1.0,
                            solved1 ? shoulders[1].sin_abs : 0.0, solved1 ? shoulders[1].k : 1.0,
                            &theta[0], &theta[1]);
    } else {
      if (solved0) theta[0] = internal::FastAtan2(shoulders[0].sin_abs, shoulders[0].k);
      if (solved1) theta[1] = internal::FastAtan2(shoulders[1].sin_abs, shoulders[1].k);
    }
  }
  std::array<double, 4> q2, q3;
  for (int i = 0; i < n; i += 2) {
    const ArmSolution& arm0 = arms[i];
    const ArmSolution& arm1 = arms[i + 1 < n ? i + 1 : i];
    atan2_pair(arm0.s2, arm0.c2, arm1.s2, arm1.c2, &q2[i], &q2[i + 1 < n ? i + 1 : i]);
  }
  std::array<int, 4> kept;  // arms with q1, q2, q3 inside the limits
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const ArmSolution& arm = arms[i];
    q3[i] = WrapNear(opw_.sigma3 * (arm.elbow_sign * theta[arm.shoulder_index] - opw_.delta));
    const bool q1_ok =
        shoulders[arm.shoulder_index].q1_free || copies_.HasCopy(0, q1[arm.shoulder_index]);
    kept[m] = i;
    // Bitwise on purpose: no branch. As ints, so that clang's -Wbitwise-instead-of-logical agrees.
    m += static_cast<int>(q1_ok) & static_cast<int>(copies_.HasCopy(1, q2[i])) &
         static_cast<int>(copies_.HasCopy(2, q3[i]));
  }
  std::array<double, 4> a, b, c;
  for (int j = 0; j < m; ++j) {
    ArmSolution& arm = arms[kept[j]];
    SolveWrist(shoulders[arm.shoulder_index], reference[3], &arm);
    atan2_pair(arm.a_y, arm.a_x, arm.sin_b, arm.cos_b, &a[j], &b[j]);
  }
  for (int j = 0; j < m; j += 2) {
    const ArmSolution& arm0 = arms[kept[j]];
    const ArmSolution& arm1 = arms[kept[j + 1 < m ? j + 1 : j]];
    atan2_pair(arm0.n10, arm0.n00, arm1.n10, arm1.n00, &c[j], &c[j + 1 < m ? j + 1 : j]);
  }
  for (int j = 0; j < m; ++j) {
    const int i = kept[j];
    const ArmSolution& arm = arms[i];
    const double q4 = arm.singular ? Wrap(arm.a) : WrapNear(a[j]);
    IkSolution& first = out->solutions[out->count++];
    first.q << q1[arm.shoulder_index], q2[i], q3[i], q4, WrapNear(b[j] - opw_.lambda), c[j];
    first.configuration = arm.configuration;
    first.configuration.wrist = 1;
    if (arm.singular) continue;
    // Rz(a + π)·Ry(−b)·Rz(c + π) = Rz(a)·Ry(b)·Rz(c): the other wrist.
    IkSolution& second = out->solutions[out->count++];
    second.q << q1[arm.shoulder_index], q2[i], q3[i], WrapNear(a[j] + kPi),
        WrapNear(-b[j] - opw_.lambda), WrapNear(c[j] + kPi);
    second.configuration = arm.configuration;
    second.configuration.wrist = -1;
  }
}

void OpwKernel::ArmConfiguration(const Joints& q, Configuration* configuration, double* x_w,
                                 double* sin_elbow) const {
  const OpwGeometry& g = opw_;
  const double alpha = g.sigma2 * q[1];
  const double beta = g.sigma3 * q[2];
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cb = std::cos(beta), sb = std::sin(beta);
  // wrist = shoulder + e^{iα}·(upper + e^{iβ}·forearm); x_w is its imaginary part.
  const OpwPlanar m = {g.upper_arm.re + cb * g.forearm.re - sb * g.forearm.im,
                       g.upper_arm.im + cb * g.forearm.im + sb * g.forearm.re};
  *x_w = g.shoulder.im + sa * m.re + ca * m.im;
  // sin(β + δ) = Im(e^{iβ}·e^{iδ}).
  *sin_elbow = sb * g.e_i_delta.re + cb * g.e_i_delta.im;
  configuration->shoulder = Sign(*x_w);
  configuration->elbow = Sign(g.up * *sin_elbow);
}

bool OpwKernel::SolveNearestAnalytic(const Isometry3& X_BF, const Joints& q_previous,
                                     IkSolution* solution) const {
  const PoseTarget target = MakeTarget(X_BF);
  Configuration preferred;
  double x_w, sin_elbow;
  ArmConfiguration(q_previous, &preferred, &x_w, &sin_elbow);

  BaseSolutions base;
  double best_distance = std::numeric_limits<double>::infinity();
  Joints best_q = q_previous;
  int best = -1;
  int evaluated = 0;  // base solutions already compared
  const auto compare = [&]() {
    copies_.Nearest(base, evaluated, q_previous, &best_distance, &best_q, &best);
    evaluated = base.count;
  };
  // The shoulder/elbow branch of q_previous with both wrists (so θ5 may pass through zero);
  // every branch when that one has no solution within limits or would jump, as happens when
  // the wrist centre passes through axis 1.
  const int preferred_branch[1][2] = {{preferred.shoulder, preferred.elbow}};
  SolveBranches(target, preferred_branch, 1, q_previous, false, false, &base);
  compare();
  if (best < 0 || (best_q - q_previous).cwiseAbs().maxCoeff() > kBranchJump) {
    int others[3][2];
    int count = 0;
    for (int s : {1, -1}) {
      for (int e : {1, -1}) {
        if (s == preferred.shoulder && e == preferred.elbow) continue;
        others[count][0] = s;
        others[count][1] = e;
        ++count;
      }
    }
    SolveBranches(target, others, count, q_previous, false, false, &base);
    compare();
  }
  if (best < 0) return false;
  solution->q = best_q;
  solution->configuration = base.solutions[best].configuration;
  return true;
}

}  // namespace

OpwSolver::OpwSolver(const RobotModel& robot, const OpwGeometry& geometry)
    : IkSolver(IkFamily::kOpw, "ortho-parallel arm with a spherical wrist"),
      geometry_(geometry),
      copies_(robot) {}

Configuration OpwSolver::ConfigurationOf(const Joints& q) const {
  Configuration configuration;
  double x_w, sin_elbow;
  OpwKernel{geometry_, copies_}.ArmConfiguration(q, &configuration, &x_w, &sin_elbow);
  configuration.wrist = Sign(std::sin(q[4] + geometry_.lambda));
  return configuration;
}

void OpwSolver::SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const {
  solutions->count = 0;
  const OpwKernel kernel{geometry_, copies_};
  const PoseTarget target = kernel.MakeTarget(X_BF);
  const Joints reference = Joints::Zero();
  BaseSolutions base;
  const double r2 = target.p_AW.x() * target.p_AW.x() + target.p_AW.y() * target.p_AW.y();
  // At x_w = 0 both shoulder branches coincide (and at sin(β + δ) = 0 both elbows).
  const bool one_shoulder = r2 - geometry_.b * geometry_.b <= kDuplicate * kDuplicate;
  static constexpr int kAllBranches[4][2] = {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
  kernel.SolveBranches(target, kAllBranches, one_shoulder ? 2 : 4, reference, true, true, &base);
  copies_.Emit(base, solutions);
}

bool OpwSolver::SolveNearest(const Isometry3& X_BF, const Joints& q_previous,
                             const Joints& /*q_seed*/, IkSolution* solution) const {
  return OpwKernel{geometry_, copies_}.SolveNearestAnalytic(X_BF, q_previous, solution);
}

}  // namespace cellpath::core
