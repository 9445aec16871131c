#include "core/robot/three_parallel_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/robot/fast_math_internal.h"

namespace cellpath::core {

namespace {

using ik_internal::BaseSolutions;
using ik_internal::kBranchJump;
using ik_internal::Sign;
using ik_internal::Wrap;
using ik_internal::WrapNear;
using internal::FastAtan2;

// A subproblem's equation a·cos x + b·sin x = c with |c| up to this much beyond √(a² + b²)
// (relative) is taken as touching (one double solution); further out it has none.
constexpr double kTouchTolerance = 1e-10;
// Two solutions of a subproblem closer than this (relative √(a² + b² − c²)) are one.
constexpr double kDuplicate = 1e-12;
// Axis 6 within this angle of axis 4 [rad] is the wrist singularity: θ is not determined.
constexpr double kWristSingular = 1e-10;
// The fixed-point iteration for θ at the wrist singularity.
constexpr int kSingularIterations = 30;
constexpr double kSingularConvergence = 1e-14;

// Rodrigues: e^{k̂·φ}·v for unit k given cos φ, sin φ.
inline Vector3 Rotate(const Vector3& k, double c, double s, const Vector3& v) {
  return c * v + s * k.cross(v) + ((1.0 - c) * k.dot(v)) * k;
}

// The solutions (cos x, sin x) of a·cos x + b·sin x = c: sign −1 and +1 of
// ((a·c − sign·b·D), (b·c + sign·a·D)) / r², D = √(r² − c²). False when |c| > r beyond the
// tolerance; *root = D (0 when touching).
inline bool Sinusoid(double a, double b, double c, double* r2_out, double* root) {
  const double r2 = a * a + b * b;
  const double slack = r2 - c * c;
  *r2_out = r2;
  if (slack < 0) {
    if (c * c > r2 * (1.0 + kTouchTolerance) * (1.0 + kTouchTolerance)) return false;
    *root = 0;
    return true;
  }
  *root = std::sqrt(slack);
  return true;
}

// What the branches of one shoulder share.
struct Shoulder {
  double c1, s1;
  Vector3 v1;  // e^{−ĥ1·q1}·p_06
  Vector3 n6;  // e^{−ĥ1·q1}·R_06·h6
  Vector3 nu;  // e^{−ĥ1·q1}·R_06·u6
  int8_t flag;
};

}  // namespace

ThreeParallelSolver::ThreeParallelSolver(const RobotModel& robot,
                                         const ThreeParallelGeometry& geometry)
    : IkSolver(IkFamily::kThreeParallel,
               "three parallel axes (2, 3, 4) and axes 5 and 6 intersecting (UR type)"),
      geometry_(geometry),
      copies_(robot) {}

Configuration ThreeParallelSolver::ConfigurationOf(const Joints& q) const {
  const ThreeParallelGeometry& g = geometry_;
  const double t3 = g.sigma3 * q[2], t4 = g.sigma4 * q[3];
  const double c3 = std::cos(t3), s3 = std::sin(t3);
  // v = p12 + e^{ĥ·q2}·(p23 + e^{ĥ·t3}·(p34 + e^{ĥ·t4}·p45)).
  Vector3 v = g.p34 + Rotate(g.h, std::cos(t4), std::sin(t4), g.p45);
  v = g.p23 + Rotate(g.h, c3, s3, v);
  v = g.p12 + Rotate(g.h, std::cos(q[1]), std::sin(q[1]), v);
  Configuration configuration;
  configuration.shoulder = Sign(g.h1_x_h.dot(v));
  configuration.elbow = Sign(g.B3 * c3 - g.A3 * s3);
  configuration.wrist = Sign(g.B5 * std::cos(q[4]) - g.A5 * std::sin(q[4]));
  return configuration;
}

void ThreeParallelSolver::SolveBranches(const Isometry3& X_BF, const Joints& reference,
                                        int shoulder_flag, int elbow_flag, bool skip_duplicates,
                                        BaseSolutions* out) const {
  const ThreeParallelGeometry& g = geometry_;
  const Vector3& h = g.h;
  const Matrix3& R = X_BF.linear();
  const Vector3 p06 = X_BF.translation() - g.p01 - R * g.F_p6F;
  const Vector3 m6 = R * g.F_h6;
  const Vector3 mu = R * g.F_u6;

  // q1: (e^{ĥ1·q1}·h)·p06 = d1, i.e. A1·c1 + B1·s1 = C1.
  const double h1_p06 = g.h1.dot(p06);
  const double A1 = g.h_perp1.dot(p06), B1 = g.h1_x_h.dot(p06);
  const double C1 = g.d1 - g.h1_h * h1_p06;
  double r1, D1;
  if (!Sinusoid(A1, B1, C1, &r1, &D1)) return;
  std::array<Shoulder, 2> shoulders;
  int shoulder_count = 0;
  if (r1 < 1e-24) {
    // The wrist point on axis 1 with the arm's component along h matching: q1 is free.
    if (std::abs(C1) > 1e-12) return;
    Shoulder& s = shoulders[shoulder_count++];
    s.c1 = std::cos(reference[0]);
    s.s1 = std::sin(reference[0]);
  } else {
    for (const double sign : {-1.0, 1.0}) {
      if (shoulder_flag != 0 && -sign != shoulder_flag) continue;
      if (skip_duplicates && sign > 0 && D1 <= kDuplicate * std::sqrt(r1)) continue;
      Shoulder& s = shoulders[shoulder_count++];
      const double inverse = 1.0 / r1;
      s.c1 = (A1 * C1 - sign * B1 * D1) * inverse;
      s.s1 = (B1 * C1 + sign * A1 * D1) * inverse;
    }
  }
  for (int si = 0; si < shoulder_count; ++si) {
    Shoulder& s = shoulders[si];
    s.v1 = Rotate(g.h1, s.c1, -s.s1, p06);
    s.n6 = Rotate(g.h1, s.c1, -s.s1, m6);
    s.nu = Rotate(g.h1, s.c1, -s.s1, mu);
    s.flag = Sign(g.h1_x_h.dot(s.v1));
    const double q1 = FastAtan2(s.s1, s.c1);

    // q5: h·e^{ĥ5·q5}·h6 = h·n6.
    double r5, D5;
    if (!Sinusoid(g.A5, g.B5, h.dot(s.n6) - g.C5, &r5, &D5)) continue;
    const double C5 = h.dot(s.n6) - g.C5;
    const Vector3 y = s.n6 - h.dot(s.n6) * h;
    for (const double wrist_sign : {-1.0, 1.0}) {
      if (skip_duplicates && wrist_sign > 0 && D5 <= kDuplicate * std::sqrt(r5)) continue;
      const double inverse5 = 1.0 / r5;
      const double c5 = (g.A5 * C5 - wrist_sign * g.B5 * D5) * inverse5;
      const double s5 = (g.B5 * C5 + wrist_sign * g.A5 * D5) * inverse5;
      const Vector3 w5 = c5 * g.h6_perp5 + s5 * g.h5_x_h6 + g.h5_h6 * g.h5;
      const Vector3 x = w5 - h.dot(w5) * h;
      // θ = q2 + t3 + t4 by subproblem 1: e^{ĥ·θ}·x = y.
      const double x_norm = x.norm();
      const bool singular = x_norm < kWristSingular;
      double ct = 1, st = 0;
      if (!singular) {
        ct = x.dot(y);
        st = h.dot(x.cross(y));
        const double n = 1.0 / std::sqrt(ct * ct + st * st);
        ct *= n;
        st *= n;
      }
      const int8_t wrist_flag = Sign(g.B5 * c5 - g.A5 * s5);
      const double q5 = FastAtan2(s5, c5);
      for (const double elbow_sign : {-1.0, 1.0}) {
        if (elbow_flag != 0 && -elbow_sign != elbow_flag) continue;
        // q3 by subproblem 3, q2 by subproblem 1, for a θ; at the wrist singularity θ is
        // iterated so that t4 = θ − q2 − t3 keeps q4 of the reference.
        double theta = singular ? reference[1] + g.sigma3 * reference[2] + g.sigma4 * reference[3]
                                : FastAtan2(st, ct);
        double q2 = 0, t3 = 0;
        bool ok = true;
        bool duplicate = false;
        for (int iteration = 0; iteration < (singular ? kSingularIterations : 1); ++iteration) {
          if (singular) {
            ct = std::cos(theta);
            st = std::sin(theta);
          }
          const Vector3 delta = s.v1 - g.p12 - (ct * g.p45_perp + st * g.h_x_p45 + g.h_p45 * h);
          const Vector3 delta_perp = delta - h.dot(delta) * h;
          const double C3 = 0.5 * delta_perp.squaredNorm() - g.half_L2_L3_squares;
          double r3, D3;
          if (!Sinusoid(g.A3, g.B3, C3, &r3, &D3)) {
            ok = false;
            break;
          }
          duplicate = skip_duplicates && elbow_sign > 0 && D3 <= kDuplicate * std::sqrt(r3);
          if (duplicate) break;
          const double inverse3 = 1.0 / r3;
          const double c3 = (g.A3 * C3 - elbow_sign * g.B3 * D3) * inverse3;
          const double s3 = (g.B3 * C3 + elbow_sign * g.A3 * D3) * inverse3;
          const Vector3 v = g.p23_perp + c3 * g.p34_perp + s3 * g.h_x_p34;
          q2 = FastAtan2(h.dot(v.cross(delta_perp)), v.dot(delta_perp));
          t3 = FastAtan2(s3, c3);
          if (!singular) break;
          const double next = q2 + t3 + g.sigma4 * reference[3];
          const double change = Wrap(next - theta);
          theta = next;
          if (std::abs(change) < kSingularConvergence) break;
        }
        if (!ok || duplicate) continue;
        if (singular) {
          ct = std::cos(theta);
          st = std::sin(theta);
        }
        // q6 by subproblem 1: e^{ĥ6·q6}·u6 = e^{−ĥ5·q5}·e^{−ĥ·θ}·nu.
        const Vector3 target = Rotate(g.h5, c5, -s5, Rotate(h, ct, -st, s.nu));
        const double q6 = FastAtan2(g.h6_x_u6.dot(target), g.u6.dot(target));
        IkSolution& solution = out->solutions[out->count++];
        solution.q << q1, q2, g.sigma3 * t3, g.sigma4 * Wrap(theta - q2 - t3), q5, q6;
        solution.q[2] = WrapNear(solution.q[2]);
        solution.configuration.shoulder = s.flag;
        solution.configuration.wrist = wrist_flag;
        solution.configuration.elbow = Sign(-elbow_sign);
      }
    }
  }
}

void ThreeParallelSolver::SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const {
  solutions->count = 0;
  BaseSolutions base;
  SolveBranches(X_BF, Joints::Zero(), 0, 0, true, &base);
  copies_.Emit(base, solutions);
}

bool ThreeParallelSolver::SolveNearest(const Isometry3& X_BF, const Joints& q_previous,
                                       const Joints& /*q_seed*/, IkSolution* solution) const {
  const Configuration preferred = ConfigurationOf(q_previous);
  BaseSolutions base;
  double best_distance = std::numeric_limits<double>::infinity();
  Joints best_q = q_previous;
  int best = -1;
  SolveBranches(X_BF, q_previous, preferred.shoulder, preferred.elbow, false, &base);
  copies_.Nearest(base, 0, q_previous, &best_distance, &best_q, &best);
  if (best < 0 || (best_q - q_previous).cwiseAbs().maxCoeff() > kBranchJump) {
    const int from = base.count;
    SolveBranches(X_BF, q_previous, 0, 0, false, &base);
    copies_.Nearest(base, from, q_previous, &best_distance, &best_q, &best);
  }
  if (best < 0) return false;
  solution->q = best_q;
  solution->configuration = base.solutions[best].configuration;
  return true;
}

}  // namespace cellpath::core
