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
using internal::FastAtan2x2;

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

// Path following: whether angle `second` is nearer `reference` than `first` (mod 2π).
inline bool SecondIsNearer(double first, double second, double reference) {
  return std::abs(Wrap(second - reference)) < std::abs(Wrap(first - reference));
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
                                        bool nearest, bool skip_duplicates,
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
  double r1_squared, D1;
  if (!Sinusoid(A1, B1, C1, &r1_squared, &D1)) return;
  std::array<Shoulder, 2> shoulders;
  std::array<double, 2> q1s;
  int shoulder_count = 0;
  if (r1_squared < 1e-24) {
    // The wrist point on axis 1 with the arm's component along h matching: q1 is free.
    if (std::abs(C1) > 1e-12) return;
    Shoulder& s = shoulders[shoulder_count];
    s.c1 = std::cos(reference[0]);
    s.s1 = std::sin(reference[0]);
    q1s[shoulder_count++] = Wrap(reference[0]);
  } else {
    const double inverse = 1.0 / r1_squared;
    const bool one = skip_duplicates && D1 <= kDuplicate * std::sqrt(r1_squared);
    for (const double sign : {-1.0, 1.0}) {
      Shoulder& s = shoulders[sign < 0 ? 0 : 1];
      s.c1 = (A1 * C1 - sign * B1 * D1) * inverse;
      s.s1 = (B1 * C1 + sign * A1 * D1) * inverse;
    }
    FastAtan2x2(shoulders[0].s1, shoulders[0].c1, shoulders[1].s1, shoulders[1].c1, &q1s[0],
                &q1s[1]);
    shoulder_count = one ? 1 : 2;
    // Path following: the q1 nearest the reference's.
    if (nearest && shoulder_count == 2) {
      if (SecondIsNearer(q1s[0], q1s[1], reference[0])) {
        shoulders[0].c1 = shoulders[1].c1;
        shoulders[0].s1 = shoulders[1].s1;
        q1s[0] = q1s[1];
      }
      shoulder_count = 1;
    }
  }
  const double t3_reference = g.sigma3 * reference[2];
  for (int si = 0; si < shoulder_count; ++si) {
    Shoulder& s = shoulders[si];
    s.v1 = Rotate(g.h1, s.c1, -s.s1, p06);
    s.n6 = Rotate(g.h1, s.c1, -s.s1, m6);
    s.nu = Rotate(g.h1, s.c1, -s.s1, mu);
    s.flag = Sign(g.h1_x_h.dot(s.v1));
    const double q1 = q1s[si];

    // q5: h·e^{ĥ5·q5}·h6 = h·n6; both wrists at once.
    const double h_n6 = h.dot(s.n6);
    const double C5 = h_n6 - g.C5;
    double r5_squared, D5;
    if (!Sinusoid(g.A5, g.B5, C5, &r5_squared, &D5)) continue;
    const Vector3 y = s.n6 - h_n6 * h;
    const double inverse5 = 1.0 / r5_squared;
    const bool one_wrist = skip_duplicates && D5 <= kDuplicate * std::sqrt(r5_squared);
    int wrist_count = one_wrist ? 1 : 2;
    // Per wrist (sign −1, +1): cos q5, sin q5, q5; θ = q2 + t3 + t4 by subproblem 1,
    // e^{ĥ·θ}·x = y, undetermined at the wrist singularity (|x| ≈ 0), where it is iterated
    // per elbow below so that t4 = θ − q2 − t3 keeps q4 of the reference; q6 by subproblem 1,
    // e^{ĥ6·q6}·u6 = e^{−ĥ5·q5}·e^{−ĥ·θ}·nu, which both elbows share away from the singularity.
    std::array<double, 2> c5s, s5s, q5s, cts{1, 1}, sts{0, 0}, thetas_w{0, 0}, q6s{0, 0};
    std::array<bool, 2> singular{false, false};
    std::array<double, 2> q6_y{0, 0}, q6_x{1, 1};
    for (int w = 0; w < 2; ++w) {
      const double wrist_sign = w == 0 ? -1.0 : 1.0;
      c5s[w] = (g.A5 * C5 - wrist_sign * g.B5 * D5) * inverse5;
      s5s[w] = (g.B5 * C5 + wrist_sign * g.A5 * D5) * inverse5;
    }
    FastAtan2x2(s5s[0], c5s[0], s5s[1], c5s[1], &q5s[0], &q5s[1]);
    // Path following: the wrist whose q5 is nearest the reference's.
    if (nearest) {
      if (wrist_count == 2 && SecondIsNearer(q5s[0], q5s[1], reference[4])) {
        c5s[0] = c5s[1];
        s5s[0] = s5s[1];
        q5s[0] = q5s[1];
      }
      wrist_count = 1;
    }
    for (int w = 0; w < wrist_count; ++w) {
      const Vector3 w5 = c5s[w] * g.h6_perp5 + s5s[w] * g.h5_x_h6 + g.h5_h6 * g.h5;
      const Vector3 x = w5 - h.dot(w5) * h;
      singular[w] = x.norm() < kWristSingular;
      if (!singular[w]) {
        cts[w] = x.dot(y);
        sts[w] = h.dot(x.cross(y));
      }
    }
    FastAtan2x2(sts[0], cts[0], sts[1], cts[1], &thetas_w[0], &thetas_w[1]);
    for (int w = 0; w < wrist_count; ++w) {
      if (singular[w]) continue;
      const double n = 1.0 / std::sqrt(cts[w] * cts[w] + sts[w] * sts[w]);
      cts[w] *= n;
      sts[w] *= n;
      const Vector3 target = Rotate(g.h5, c5s[w], -s5s[w], Rotate(h, cts[w], -sts[w], s.nu));
      q6_y[w] = g.h6_x_u6.dot(target);
      q6_x[w] = g.u6.dot(target);
    }
    FastAtan2x2(q6_y[0], q6_x[0], q6_y[1], q6_x[1], &q6s[0], &q6s[1]);
    for (int w = 0; w < wrist_count; ++w) {
      const double c5 = c5s[w], s5 = s5s[w], q5 = q5s[w];
      const int8_t wrist_flag = Sign(g.B5 * c5 - g.A5 * s5);
      const double ct = cts[w], st = sts[w], theta = thetas_w[w];
      // The elbow for θ: q3 by subproblem 3, q2 by subproblem 1. False when out of reach.
      struct Elbow {
        Vector3 delta_perp;
        double C3, D3;
        bool one;
      };
      const auto elbow_of = [&](double cosine, double sine, Elbow* e) {
        const Vector3 delta = s.v1 - g.p12 - (cosine * g.p45_perp + sine * g.h_x_p45 + g.h_p45 * h);
        e->delta_perp = delta - h.dot(delta) * h;
        e->C3 = 0.5 * e->delta_perp.squaredNorm() - g.half_L2_L3_squares;
        double r3_squared;
        if (!Sinusoid(g.A3, g.B3, e->C3, &r3_squared, &e->D3)) return false;
        e->one = e->D3 <= kDuplicate * std::sqrt(r3_squared);
        return true;
      };
      const double inverse3 = 1.0 / g.L2L3_squared;
      // (q2, t3) of one elbow.
      const auto arm_of = [&](const Elbow& e, double elbow_sign, double* q2, double* t3) {
        const double c3 = (g.A3 * e.C3 - elbow_sign * g.B3 * e.D3) * inverse3;
        const double s3 = (g.B3 * e.C3 + elbow_sign * g.A3 * e.D3) * inverse3;
        const Vector3 v = g.p23_perp + c3 * g.p34_perp + s3 * g.h_x_p34;
        FastAtan2x2(h.dot(v.cross(e.delta_perp)), v.dot(e.delta_perp), s3, c3, q2, t3);
      };
      Elbow elbow{Vector3::Zero(), 0, 0, false};
      if (!singular[w] && !elbow_of(ct, st, &elbow)) continue;
      std::array<double, 2> q2s, t3s, thetas;
      std::array<int8_t, 2> elbow_flags;
      int arm_count = 0;
      for (const double elbow_sign : {-1.0, 1.0}) {
        double q2 = 0, t3 = 0, theta_e = theta;
        if (singular[w]) {
          theta_e = reference[1] + t3_reference + g.sigma4 * reference[3];
          bool ok = true;
          for (int iteration = 0; iteration < kSingularIterations; ++iteration) {
            if (!elbow_of(std::cos(theta_e), std::sin(theta_e), &elbow)) {
              ok = false;
              break;
            }
            arm_of(elbow, elbow_sign, &q2, &t3);
            const double next = q2 + t3 + g.sigma4 * reference[3];
            const double change = Wrap(next - theta_e);
            theta_e = next;
            if (std::abs(change) < kSingularConvergence) break;
          }
          if (!ok) continue;
        } else {
          if (skip_duplicates && elbow.one && elbow_sign > 0) continue;
          arm_of(elbow, elbow_sign, &q2, &t3);
        }
        q2s[arm_count] = q2;
        t3s[arm_count] = t3;
        thetas[arm_count] = theta_e;
        elbow_flags[arm_count] = Sign(-elbow_sign);
        ++arm_count;
      }
      // Path following: the elbow whose t3 is nearest the reference's.
      if (nearest && arm_count == 2 && SecondIsNearer(t3s[0], t3s[1], t3_reference)) {
        q2s[0] = q2s[1];
        t3s[0] = t3s[1];
        thetas[0] = thetas[1];
        elbow_flags[0] = elbow_flags[1];
      }
      if (nearest) arm_count = std::min(arm_count, 1);
      for (int a = 0; a < arm_count; ++a) {
        double q6 = q6s[w];
        if (singular[w]) {
          const Vector3 target =
              Rotate(g.h5, c5, -s5, Rotate(h, std::cos(thetas[a]), -std::sin(thetas[a]), s.nu));
          q6 = FastAtan2(g.h6_x_u6.dot(target), g.u6.dot(target));
        }
        IkSolution& solution = out->solutions[out->count++];
        solution.q << q1, q2s[a], WrapNear(g.sigma3 * t3s[a]),
            g.sigma4 * Wrap(thetas[a] - q2s[a] - t3s[a]), q5, q6;
        solution.configuration.shoulder = s.flag;
        solution.configuration.wrist = wrist_flag;
        solution.configuration.elbow = elbow_flags[a];
      }
    }
  }
}

void ThreeParallelSolver::SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const {
  solutions->count = 0;
  BaseSolutions base;
  SolveBranches(X_BF, Joints::Zero(), false, true, &base);
  copies_.Emit(base, solutions);
}

bool ThreeParallelSolver::SolveNearest(const Isometry3& X_BF, const Joints& q_previous,
                                       const Joints& /*q_seed*/, IkSolution* solution) const {
  BaseSolutions base;
  double best_distance = std::numeric_limits<double>::infinity();
  Joints best_q = q_previous;
  int best = -1;
  SolveBranches(X_BF, q_previous, true, false, &base);
  copies_.Nearest(base, 0, q_previous, &best_distance, &best_q, &best);
  if (best < 0 || (best_q - q_previous).cwiseAbs().maxCoeff() > kBranchJump) {
    const int from = base.count;
    SolveBranches(X_BF, q_previous, false, false, &base);
    copies_.Nearest(base, from, q_previous, &best_distance, &best_q, &best);
  }
  if (best < 0) return false;
  solution->q = best_q;
  solution->configuration = base.solutions[best].configuration;
  return true;
}

}  // namespace cellpath::core
