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
  int q1;  // index into the call's AngleBatch
};

// The angles of one call. No angle feeds another (each branch goes on from cosines and sines
// worked out algebraically), so their atan2s wait until every branch has asked for its own and
// then run two at a time: 24 atan2s in 12 paired calls for all 8 branches, where one pair per
// subproblem and branch took 30 in 15. An angle needed at once (a path-following choice, the
// wrist-singular iteration) is computed on the spot and stored as known.
class AngleBatch {
 public:
  int Add(double y, double x) {
    y_[pending_] = y;
    x_[pending_] = x;
    return pending_++;
  }
  int Known(double angle) {
    const int index = kCapacity - 1 - known_++;
    angle_[index] = angle;
    return index;
  }
  void Resolve() {
    int i = 0;
    for (; i + 1 < pending_; i += 2) {
      FastAtan2x2(y_[i], x_[i], y_[i + 1], x_[i + 1], &angle_[i], &angle_[i + 1]);
    }
    if (i < pending_) angle_[i] = FastAtan2(y_[i], x_[i]);
  }
  double operator[](int index) const { return angle_[index]; }

 private:
  // Per call at most 2 (q1) + 2 · (1 (ψ5) + 2 wrists · 8 (singular: θ, q6, t3, q2 per elbow)).
  static constexpr int kCapacity = 40;
  std::array<double, kCapacity> y_, x_, angle_;
  int pending_ = 0, known_ = 0;
};

// One branch before its angles are known: q5 = φ5 + wrist_sign·ψ5, t3 = t3_base + t3_sign·[t3].
struct PendingBranch {
  int q1, psi5, theta, q6, t3, q2;
  double wrist_sign, t3_base, t3_sign;
  Configuration configuration;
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
  AngleBatch angles;
  std::array<PendingBranch, 8> branches;
  int branch_count = 0;

  // q1: (e^{ĥ1·q1}·h)·p06 = d1, i.e. A1·c1 + B1·s1 = C1.
  const double h1_p06 = g.h1.dot(p06);
  const double A1 = g.h_perp1.dot(p06), B1 = g.h1_x_h.dot(p06);
  const double C1 = g.d1 - g.h1_h * h1_p06;
  double r1_squared, D1;
  if (!Sinusoid(A1, B1, C1, &r1_squared, &D1)) return;
  std::array<Shoulder, 2> shoulders;
  int shoulder_count = 0;
  if (r1_squared < 1e-24) {
    // The wrist point on axis 1 with the arm's component along h matching: q1 is free.
    if (std::abs(C1) > 1e-12) return;
    Shoulder& s = shoulders[shoulder_count++];
    s.c1 = std::cos(reference[0]);
    s.s1 = std::sin(reference[0]);
    s.q1 = angles.Known(Wrap(reference[0]));
  } else {
    const double inverse = 1.0 / r1_squared;
    const bool one = skip_duplicates && D1 <= kDuplicate * std::sqrt(r1_squared);
    for (const double sign : {-1.0, 1.0}) {
      Shoulder& s = shoulders[sign < 0 ? 0 : 1];
      s.c1 = (A1 * C1 - sign * B1 * D1) * inverse;
      s.s1 = (B1 * C1 + sign * A1 * D1) * inverse;
    }
    shoulder_count = one ? 1 : 2;
    if (nearest && shoulder_count == 2) {
      // Path following: the q1 nearest the reference's.
      double q1s[2];
      FastAtan2x2(shoulders[0].s1, shoulders[0].c1, shoulders[1].s1, shoulders[1].c1, &q1s[0],
                  &q1s[1]);
      const int chosen = SecondIsNearer(q1s[0], q1s[1], reference[0]) ? 1 : 0;
      shoulders[0].c1 = shoulders[chosen].c1;
      shoulders[0].s1 = shoulders[chosen].s1;
      shoulders[0].q1 = angles.Known(q1s[chosen]);
      shoulder_count = 1;
    } else {
      for (int si = 0; si < shoulder_count; ++si) {
        shoulders[si].q1 = angles.Add(shoulders[si].s1, shoulders[si].c1);
      }
    }
  }
  const double t3_reference = g.sigma3 * reference[2];
  const double inverse3 = 1.0 / g.L2L3_squared;
  for (int si = 0; si < shoulder_count; ++si) {
    Shoulder& s = shoulders[si];
    s.v1 = Rotate(g.h1, s.c1, -s.s1, p06);
    s.n6 = Rotate(g.h1, s.c1, -s.s1, m6);
    s.nu = Rotate(g.h1, s.c1, -s.s1, mu);
    s.flag = Sign(g.h1_x_h.dot(s.v1));

    // q5: h·e^{ĥ5·q5}·h6 = h·n6, q5 = φ5 ± ψ5 with ψ5 = atan2(D5, C5) ∈ [0, π].
    const double h_n6 = h.dot(s.n6);
    const double C5 = h_n6 - g.C5;
    double r5_squared, D5;
    if (!Sinusoid(g.A5, g.B5, C5, &r5_squared, &D5)) continue;
    const Vector3 y = s.n6 - h_n6 * h;
    const double inverse5 = 1.0 / r5_squared;
    const bool one_wrist = skip_duplicates && D5 <= kDuplicate * std::sqrt(r5_squared);
    std::array<double, 2> wrist_signs{-1.0, 1.0};
    int wrist_count = one_wrist ? 1 : 2;
    int psi5;
    if (nearest) {
      // Path following: the wrist whose q5 is nearest the reference's.
      const double psi = FastAtan2(D5, C5);
      psi5 = angles.Known(psi);
      if (wrist_count == 2 &&
          SecondIsNearer(WrapNear(g.phi5 - psi), WrapNear(g.phi5 + psi), reference[4])) {
        wrist_signs[0] = 1.0;
      }
      wrist_count = 1;
    } else {
      psi5 = angles.Add(D5, C5);
    }
    for (int w = 0; w < wrist_count; ++w) {
      const double wrist_sign = wrist_signs[w];
      const double c5 = (g.A5 * C5 - wrist_sign * g.B5 * D5) * inverse5;
      const double s5 = (g.B5 * C5 + wrist_sign * g.A5 * D5) * inverse5;
      PendingBranch branch;
      branch.q1 = s.q1;
      branch.psi5 = psi5;
      branch.wrist_sign = wrist_sign;
      branch.configuration.shoulder = s.flag;
      branch.configuration.wrist = Sign(g.B5 * c5 - g.A5 * s5);
      // θ = q2 + t3 + t4 by subproblem 1, e^{ĥ·θ}·x = y; undetermined at the wrist
      // singularity (|x| ≈ 0), where it is iterated per elbow so that t4 = θ − q2 − t3 keeps
      // q4 of the reference.
      const Vector3 w5 = c5 * g.h6_perp5 + s5 * g.h5_x_h6 + g.h5_h6 * g.h5;
      const Vector3 x = w5 - h.dot(w5) * h;
      const bool singular = x.norm() < kWristSingular;
      // q6 by subproblem 1: e^{ĥ6·q6}·u6 = e^{−ĥ5·q5}·e^{−ĥ·θ}·nu.
      const auto q6_of = [&](double ct, double st, double* q6_y, double* q6_x) {
        const Vector3 target = Rotate(g.h5, c5, -s5, Rotate(h, ct, -st, s.nu));
        *q6_y = g.h6_x_u6.dot(target);
        *q6_x = g.u6.dot(target);
      };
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
      // q2's subproblem for one elbow: (y, x) of its atan2.
      const auto q2_of = [&](const Elbow& e, double elbow_sign, double* c3, double* s3,
                             double* q2_y, double* q2_x) {
        *c3 = (g.A3 * e.C3 - elbow_sign * g.B3 * e.D3) * inverse3;
        *s3 = (g.B3 * e.C3 + elbow_sign * g.A3 * e.D3) * inverse3;
        const Vector3 v = g.p23_perp + *c3 * g.p34_perp + *s3 * g.h_x_p34;
        *q2_y = h.dot(v.cross(e.delta_perp));
        *q2_x = v.dot(e.delta_perp);
      };
      if (singular) {
        std::array<double, 2> q2s, t3s, thetas;
        std::array<double, 2> elbow_signs;
        int arm_count = 0;
        Elbow elbow;
        for (const double elbow_sign : {-1.0, 1.0}) {
          double q2 = 0, t3 = 0, theta = reference[1] + t3_reference + g.sigma4 * reference[3];
          bool ok = true;
          for (int iteration = 0; iteration < kSingularIterations; ++iteration) {
            if (!elbow_of(std::cos(theta), std::sin(theta), &elbow)) {
              ok = false;
              break;
            }
            double c3, s3, q2_y, q2_x;
            q2_of(elbow, elbow_sign, &c3, &s3, &q2_y, &q2_x);
            FastAtan2x2(q2_y, q2_x, s3, c3, &q2, &t3);
            const double next = q2 + t3 + g.sigma4 * reference[3];
            const double change = Wrap(next - theta);
            theta = next;
            if (std::abs(change) < kSingularConvergence) break;
          }
          if (!ok) continue;
          q2s[arm_count] = q2;
          t3s[arm_count] = t3;
          thetas[arm_count] = theta;
          elbow_signs[arm_count] = elbow_sign;
          ++arm_count;
        }
        // Path following: the elbow whose t3 is nearest the reference's.
        if (nearest && arm_count == 2 && SecondIsNearer(t3s[0], t3s[1], t3_reference)) {
          q2s[0] = q2s[1];
          t3s[0] = t3s[1];
          thetas[0] = thetas[1];
          elbow_signs[0] = elbow_signs[1];
        }
        if (nearest) arm_count = std::min(arm_count, 1);
        for (int a = 0; a < arm_count; ++a) {
          double q6_y, q6_x;
          q6_of(std::cos(thetas[a]), std::sin(thetas[a]), &q6_y, &q6_x);
          branch.theta = angles.Known(thetas[a]);
          branch.q6 = angles.Known(FastAtan2(q6_y, q6_x));
          branch.q2 = angles.Known(q2s[a]);
          branch.t3 = angles.Known(t3s[a]);
          branch.t3_base = 0;
          branch.t3_sign = 1;
          branch.configuration.elbow = Sign(-elbow_signs[a]);
          branches[branch_count++] = branch;
        }
        continue;
      }
      const double ct0 = x.dot(y), st0 = h.dot(x.cross(y));
      branch.theta = angles.Add(st0, ct0);
      const double n = 1.0 / std::sqrt(ct0 * ct0 + st0 * st0);
      const double ct = ct0 * n, st = st0 * n;
      double q6_y, q6_x;
      q6_of(ct, st, &q6_y, &q6_x);
      branch.q6 = angles.Add(q6_y, q6_x);
      Elbow elbow;
      if (!elbow_of(ct, st, &elbow)) continue;
      // t3 = φ3 ± ψ3, ψ3 = atan2(D3, C3) ∈ [0, π], for both elbows.
      std::array<double, 2> elbow_signs{-1.0, 1.0};
      int arm_count = skip_duplicates && elbow.one ? 1 : 2;
      if (nearest) {
        // Path following: the elbow whose t3 is nearest the reference's.
        const double psi = FastAtan2(elbow.D3, elbow.C3);
        branch.t3 = angles.Known(psi);
        if (SecondIsNearer(g.phi3 - psi, g.phi3 + psi, t3_reference)) elbow_signs[0] = 1.0;
        arm_count = 1;
      } else {
        branch.t3 = angles.Add(elbow.D3, elbow.C3);
      }
      branch.t3_base = g.phi3;
      for (int a = 0; a < arm_count; ++a) {
        double c3, s3, q2_y, q2_x;
        q2_of(elbow, elbow_signs[a], &c3, &s3, &q2_y, &q2_x);
        branch.q2 = angles.Add(q2_y, q2_x);
        branch.t3_sign = elbow_signs[a];
        branch.configuration.elbow = Sign(-elbow_signs[a]);
        branches[branch_count++] = branch;
      }
    }
  }
  angles.Resolve();
  for (int b = 0; b < branch_count; ++b) {
    const PendingBranch& branch = branches[b];
    const double q2 = angles[branch.q2], theta = angles[branch.theta];
    const double t3 = branch.t3_base + branch.t3_sign * angles[branch.t3];
    IkSolution& solution = out->solutions[out->count++];
    solution.q << angles[branch.q1], q2, WrapNear(g.sigma3 * t3), g.sigma4 * Wrap(theta - q2 - t3),
        WrapNear(g.phi5 + branch.wrist_sign * angles[branch.psi5]), angles[branch.q6];
    solution.configuration = branch.configuration;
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
