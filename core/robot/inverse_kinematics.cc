#include "core/robot/inverse_kinematics.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Cholesky>
#include "absl/strings/str_cat.h"
#include "core/robot/fast_math_internal.h"

namespace cellpath::core {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInverseTwoPi = 0.5 * std::numbers::inv_pi;
// Geometry checks at q = 0 (unit vectors and metres).
constexpr double kGeometryTolerance = 1e-9;
// A joint value this far outside its limit is clamped onto it instead of dropped [rad].
constexpr double kLimitTolerance = 1e-10;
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
// SolveNearest evaluates every branch when the branch of q_previous would move some joint by
// more than this [rad] (or has no solution within limits).
constexpr double kBranchJump = 0.5;
// Numeric solver.
constexpr double kNumericTolerance = 1e-12;  // position [m] and orientation [rad] error
constexpr double kNumericStallTolerance = 1e-10;
constexpr int kNumericSeedCount = 64;
constexpr int kNearestIterations = 30;
constexpr int kAllIterations = 200;
constexpr double kDedupe = 1e-6;  // [rad]

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

inline double Wrap(double angle) {
  // Inputs stay within a few turns; fmod only for the unusual.
  if (angle > kPi) {
    angle -= kTwoPi;
    if (angle > kPi) angle = std::remainder(angle, kTwoPi);
  } else if (angle <= -kPi) {
    angle += kTwoPi;
    if (angle <= -kPi) angle = std::remainder(angle, kTwoPi);
  }
  return angle;
}

inline int8_t Sign(double value) { return value >= 0 ? int8_t{1} : int8_t{-1}; }

// The range of k for which value + 2πk lies in [lower, upper] (with kLimitTolerance).
inline bool CopyRange(double value, const JointLimits& limits, int* k_min, int* k_max) {
  *k_min = static_cast<int>(std::ceil((limits.lower - kLimitTolerance - value) * kInverseTwoPi));
  *k_max = static_cast<int>(std::floor((limits.upper + kLimitTolerance - value) * kInverseTwoPi));
  return *k_min <= *k_max;
}

inline double Clamp(double value, const JointLimits& limits) {
  return std::clamp(value, limits.lower, limits.upper);
}

// The 2π copy of `value` nearest `reference` inside the limits; false when there is none.
inline bool NearestCopy(double value, double reference, const JointLimits& limits, double* out) {
  int k_min, k_max;
  if (!CopyRange(value, limits, &k_min, &k_max)) return false;
  // floor(x + 0.5) inlines; std::lround is a library call.
  const int nearest = static_cast<int>(std::floor((reference - value) * kInverseTwoPi + 0.5));
  const int k = std::clamp(nearest, k_min, k_max);
  *out = Clamp(value + kTwoPi * k, limits);
  return true;
}

// The rotation vector (axis·angle) of R, accurate near 0 and π.
Vector3 LogRotation(const Matrix3& R) {
  const Vector3 s =
      0.5 * Vector3(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // sin θ · axis
  const double c = 0.5 * (R.trace() - 1.0);
  const double sin_theta = s.norm();
  if (c > 0.5) {
    // θ < 60°: θ / sin θ is well conditioned from the skew part.
    if (sin_theta < 1e-300) return Vector3::Zero();
    return s * (std::atan2(sin_theta, c) / sin_theta);
  }
  const Eigen::AngleAxisd angle_axis(R);
  return angle_axis.axis() * angle_axis.angle();
}

}  // namespace

InverseKinematics::InverseKinematics(const RobotModel& robot) : robot_(&robot) {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  robot.InternalFrames(Joints::Zero(), &R, &p);
  std::array<Vector3, kDof> z;
  for (int i = 0; i < kDof; ++i) z[i] = R[i].col(2);
  const Matrix3 R_BF0 = R[5] * robot.flange_step_.R;
  const Vector3 p_BF0 = p[5] + R[5] * robot.flange_step_.p;

  const std::string prefix =
      absl::StrCat("not an ortho-parallel arm with a spherical wrist (checked at q = 0 to ",
                   kGeometryTolerance, "): ");
  std::string reason;
  Vector3 p_BW = Vector3::Zero();
  const double dot12 = std::abs(z[0].dot(z[1]));
  const double cross23 = z[1].cross(z[2]).norm();
  const double dot45 = std::abs(z[3].dot(z[4]));
  const double dot56 = std::abs(z[4].dot(z[5]));
  if (dot12 > kGeometryTolerance) {
    reason = absl::StrCat("axes 1 and 2 are not perpendicular: |z1·z2| = ", dot12);
  } else if (cross23 > kGeometryTolerance) {
    reason = absl::StrCat("axes 2 and 3 are not parallel: |z2×z3| = ", cross23);
  } else if (dot45 > kGeometryTolerance) {
    reason = absl::StrCat("axes 4 and 5 are not perpendicular: |z4·z5| = ", dot45);
  } else if (dot56 > kGeometryTolerance) {
    reason = absl::StrCat("axes 5 and 6 are not perpendicular: |z5·z6| = ", dot56);
  } else {
    // Closest points of axes 4 and 5 (not parallel: they are perpendicular).
    const Vector3 w0 = p[3] - p[4];
    const double b45 = z[3].dot(z[4]);
    const double d = z[3].dot(w0);
    const double e = z[4].dot(w0);
    const double denominator = 1.0 - b45 * b45;
    const Vector3 on4 = p[3] + z[3] * ((b45 * e - d) / denominator);
    const Vector3 on5 = p[4] + z[4] * ((e - b45 * d) / denominator);
    const double distance45 = (on4 - on5).norm();
    p_BW = 0.5 * (on4 + on5);
    const Vector3 from6 = p_BW - p[5];
    const double distance6 = (from6 - from6.dot(z[5]) * z[5]).norm();
    if (distance45 > kGeometryTolerance) {
      reason =
          absl::StrCat("axes 4, 5, 6 do not intersect: axes 4 and 5 are ", distance45, " m apart");
    } else if (distance6 > kGeometryTolerance) {
      reason =
          absl::StrCat("axes 4, 5, 6 do not intersect: axis 6 passes ", distance6,
                       " m from the intersection of axes 4 and 5 (the wrist is not spherical)");
    }
  }

  OpwGeometry& g = opw_;
  if (reason.empty()) {
    // Frame A.
    const Vector3 z_A = z[0];
    Vector3 x_A = z[1].cross(z[0]).normalized();
    const Vector3 p_BO = p[0];
    const auto x_of = [&](const Vector3& point) { return (point - p_BO).dot(x_A); };
    if (x_of(p_BW) < -kGeometryTolerance ||
        (std::abs(x_of(p_BW)) <= kGeometryTolerance && x_of(p[1]) < -kGeometryTolerance)) {
      x_A = -x_A;
    }
    const Vector3 y_A = z_A.cross(x_A);
    g.R_BA.col(0) = x_A;
    g.R_BA.col(1) = y_A;
    g.R_BA.col(2) = z_A;
    g.p_BO = p_BO;
    const Vector3 S = g.R_BA.transpose() * (p[1] - p_BO);
    const Vector3 E = g.R_BA.transpose() * (p[2] - p_BO);
    const Vector3 W = g.R_BA.transpose() * (p_BW - p_BO);
    g.b = W.y();
    g.sigma2 = z[1].dot(y_A) > 0 ? 1.0 : -1.0;
    g.sigma3 = z[2].dot(y_A) > 0 ? 1.0 : -1.0;
    g.up = p[1].dot(z_A) < 0 ? -1.0 : 1.0;
    g.shoulder = {S.z(), S.x()};
    g.upper_arm = {E.z() - S.z(), E.x() - S.x()};
    g.forearm = {W.z() - E.z(), W.x() - E.x()};
    g.upper_arm_length = std::hypot(g.upper_arm.re, g.upper_arm.im);
    g.forearm_length = std::hypot(g.forearm.re, g.forearm.im);
    if (g.upper_arm_length < 1e-6) {
      reason = absl::StrCat("axes 2 and 3 coincide (", g.upper_arm_length, " m apart)");
    } else if (g.forearm_length < 1e-6) {
      reason = absl::StrCat("the wrist centre lies on axis 3 (", g.forearm_length, " m from it)");
    } else {
      // e^{iδ} = forearm·conj(upper arm) / (|forearm|·|upper arm|).
      const Planar u = g.upper_arm, v = g.forearm;
      const double n = g.upper_arm_length * g.forearm_length;
      g.e_i_delta = {(v.re * u.re + v.im * u.im) / n, (v.im * u.re - v.re * u.im) / n};
      g.delta = std::atan2(g.e_i_delta.im, g.e_i_delta.re);
      g.inverse_two_l2_l3 = 1.0 / (2.0 * n);
      g.p_FW = R_BF0.transpose() * (p_BW - p_BF0);

      // Wrist: M = R_B3·T4 is the frame before joint 4 turns; in it axis 4 is e_z, axis 5 at
      // q4 = 0 is w5 = T5·e_z and axis 6 at q4 = q5 = 0 is w6 = T5·T6·e_z. In frame C (columns
      // x_C = w5 × e_z, y_C = w5, z_C = e_z) w6 = (sin λ, 0, cos λ), and
      // Mᵀ·R_BF·TFᵀ = Rz(q4)·T5·Rz(q5)·T6·Rz(q6) turns into H = Rz(q4)·Ry(q5 + λ)·Rz(q6).
      const Matrix3& T4 = robot.step_[3].R;
      const Matrix3& T5 = robot.step_[4].R;
      const Matrix3& T6 = robot.step_[5].R;
      const Matrix3& TF = robot.flange_step_.R;
      Matrix3 P;
      Vector3 w5 = T5.col(2);
      w5.z() = 0;
      w5.normalize();
      P.col(2) = Vector3::UnitZ();
      P.col(1) = w5;
      P.col(0) = w5.cross(Vector3::UnitZ());
      const Vector3 w6 = T5 * T6.col(2);
      g.lambda = std::atan2(w6.dot(P.col(0)), w6.dot(P.col(2)));
      const Matrix3 R_y_lambda = Eigen::AngleAxisd(g.lambda, Vector3::UnitY()).toRotationMatrix();
      g.wrist_left = P.transpose() * T4.transpose();
      g.wrist_right = TF.transpose() * (T5 * T6).transpose() * P * R_y_lambda;
      const Matrix3& S2 = robot.step_[2].R;
      g.axis3_flipped = S2(2, 2) < 0;
      const double phi0 = std::atan2(S2(1, 0), S2(0, 0));
      g.e_i_phi0 = {std::cos(phi0), std::sin(phi0)};
      g.wrist_left_f = g.wrist_left;
      if (g.axis3_flipped) {
        g.wrist_left_f.col(1) = -g.wrist_left_f.col(1);
        g.wrist_left_f.col(2) = -g.wrist_left_f.col(2);
      }
    }
  }
  if (reason.empty()) {
    analytic_ = true;
  } else {
    analytic_ = false;
    numeric_reason_ = prefix + reason;
  }

  for (int i = 0; i < kDof; ++i) {
    const JointLimits& limits = robot.joints()[i].limits;
    narrow_[i] = limits.upper - limits.lower + 2 * kLimitTolerance < kTwoPi;
    lower_[i] = limits.lower - kLimitTolerance;
    upper_[i] = limits.upper + kLimitTolerance;
    k_first_[i] = std::ceil((lower_[i] - kPi) / kTwoPi);
    k_last_[i] = std::floor((upper_[i] + kPi) / kTwoPi);
    offset_first_[i] = kTwoPi * k_first_[i];
    offset_last_[i] = kTwoPi * k_last_[i];
    limit_lower_[i] = limits.lower;
    limit_upper_[i] = limits.upper;
    if (!narrow_[i]) wide_joints_[wide_count_++] = i;
  }

  // A fixed seed set for the numeric SolveAll: the zero pose, then uniform samples inside
  // the limits (clamped to one turn around zero).
  std::mt19937 engine(20240611);
  numeric_seeds_.push_back(Joints::Zero());
  for (int s = 1; s < kNumericSeedCount; ++s) {
    Joints seed;
    for (int i = 0; i < kDof; ++i) {
      const JointLimits& limits = robot.joints()[i].limits;
      std::uniform_real_distribution<double> uniform(std::max(limits.lower, -kPi),
                                                     std::min(limits.upper, kPi));
      seed[i] = uniform(engine);
    }
    numeric_seeds_.push_back(seed);
  }
}

InverseKinematics::PoseTarget InverseKinematics::MakeTarget(const Isometry3& X_BF) const {
  PoseTarget target;
  const Matrix3& R = X_BF.linear();
  const Vector3 p_BW = X_BF.translation() + R * opw_.p_FW;
  target.p_AW = opw_.R_BA.transpose() * (p_BW - opw_.p_BO);
  const Matrix3& S0 = robot_->step_[0].R;
  target.m0.noalias() = S0.transpose() * (R * opw_.wrist_right.col(0));
  target.m2.noalias() = S0.transpose() * (R * opw_.wrist_right.col(2));
  return target;
}

namespace {

// v ← Rz(−angle)·v given cos and sin: mixes the first two entries.
inline Vector3 RotateMinusZ(double c, double s, const Vector3& v) {
  return Vector3(c * v.x() + s * v.y(), c * v.y() - s * v.x(), v.z());
}

// Wrap for angles in (−3π, 3π], without branches (the sums of the wrist's second solution
// fall on either side of ±π at random).
inline double WrapNear(double angle) {
  angle -= angle > kPi ? kTwoPi : 0.0;
  angle += angle <= -kPi ? kTwoPi : 0.0;
  return angle;
}

}  // namespace

bool InverseKinematics::SolveShoulder(const PoseTarget& target, int shoulder, double q1_reference,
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
  const Planar d = {Z - g.shoulder.re, x_w - g.shoulder.im};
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
  const Matrix3& S1 = robot_->step_[1].R;
  out->n0.noalias() = S1.transpose() * RotateMinusZ(c1, s1, target.m0);
  out->n2.noalias() = S1.transpose() * RotateMinusZ(c1, s1, target.m2);
  return true;
}

void InverseKinematics::SolveArm(const ShoulderSolution& shoulder, int elbow,
                                 ArmSolution* arm) const {
  const OpwGeometry& g = opw_;
  const Planar& d = shoulder.d;
  // e^{i(β+δ)} with sin(β+δ) of sign up·elbow; e^{iβ} = e^{i(β+δ)}·conj(e^{iδ}).
  const double k = shoulder.k;
  arm->elbow_sign = g.up * elbow;
  const double sin_bd = arm->elbow_sign * shoulder.sin_abs;
  const Planar e_b = {k * g.e_i_delta.re + sin_bd * g.e_i_delta.im,
                      sin_bd * g.e_i_delta.re - k * g.e_i_delta.im};
  // m = upper + e^{iβ}·forearm; e^{iα} = d·conj(m) / |d·conj(m)|.
  const Planar m = {g.upper_arm.re + e_b.re * g.forearm.re - e_b.im * g.forearm.im,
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

void InverseKinematics::SolveWrist(const ShoulderSolution& shoulder, double q4_reference,
                                   ArmSolution* arm) const {
  const OpwGeometry& g = opw_;
  const double c2 = arm->c2, s2 = arm->s2, c3 = arm->c3, s3 = arm->s3;
  // V = Rz(γ)·N: e^{iγ} = conj(e^{i(q2 + q3 + φ0)}) or e^{iq3}·conj(e^{i(q2 + φ0)}).
  const Planar& f = g.e_i_phi0;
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

void InverseKinematics::SolveBranches(const PoseTarget& target, const int (*branches)[2], int count,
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
    const bool q1_ok = shoulders[arm.shoulder_index].q1_free || HasCopy(0, q1[arm.shoulder_index]);
    kept[m] = i;
    // Bitwise on purpose: no branch. As ints, so that clang's -Wbitwise-instead-of-logical agrees.
    m += static_cast<int>(q1_ok) & static_cast<int>(HasCopy(1, q2[i])) &
         static_cast<int>(HasCopy(2, q3[i]));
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

void InverseKinematics::CopyRangeOf(int i, double value, double* low, double* high) const {
  // CopyStage's computation for one joint.
  *low = k_first_[i] + (value + offset_first_[i] >= lower_[i] ? 0.0 : 1.0);
  *high = k_last_[i] - (value + offset_last_[i] <= upper_[i] ? 0.0 : 1.0);
}

bool InverseKinematics::HasCopy(int i, double value) const {
  double low, high;
  CopyRangeOf(i, value, &low, &high);
  return low <= high;
}

void InverseKinematics::ArmConfiguration(const Joints& q, Configuration* configuration, double* x_w,
                                         double* sin_elbow) const {
  const OpwGeometry& g = opw_;
  const double alpha = g.sigma2 * q[1];
  const double beta = g.sigma3 * q[2];
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cb = std::cos(beta), sb = std::sin(beta);
  // wrist = shoulder + e^{iα}·(upper + e^{iβ}·forearm); x_w is its imaginary part.
  const Planar m = {g.upper_arm.re + cb * g.forearm.re - sb * g.forearm.im,
                    g.upper_arm.im + cb * g.forearm.im + sb * g.forearm.re};
  *x_w = g.shoulder.im + sa * m.re + ca * m.im;
  // sin(β + δ) = Im(e^{iβ}·e^{iδ}).
  *sin_elbow = sb * g.e_i_delta.re + cb * g.e_i_delta.im;
  configuration->shoulder = Sign(*x_w);
  configuration->elbow = Sign(g.up * *sin_elbow);
}

Configuration InverseKinematics::ConfigurationOf(const Joints& q) const {
  Configuration configuration;
  if (!analytic_) return configuration;  // no branch definitions for other arms: {0, 0, 0}
  double x_w, sin_elbow;
  ArmConfiguration(q, &configuration, &x_w, &sin_elbow);
  configuration.wrist = Sign(std::sin(q[4] + opw_.lambda));
  return configuration;
}

void InverseKinematics::CopyStage(const Joints& q, Joints* primary, std::array<double, kDof>* k_low,
                                  std::array<double, kDof>* k_high, bool* valid,
                                  bool* multiple) const {
  // k_low = k_first_ + [q + 2π·k_first_ < lower], k_high = k_last_ − [q + 2π·k_last_ > upper],
  // primary = clamp(q + 2π·clamp(0, k_low, k_high)) onto the limits; all in doubles.
#if defined(__GNUC__)
  using V = double __attribute__((vector_size(16)));
  using M = long long __attribute__((vector_size(16)));
  const auto load = [](const double* p) {
    V v;
    std::memcpy(&v, p, sizeof(v));
    return v;
  };
  const auto store = [](V v, double* p) { std::memcpy(p, &v, sizeof(v)); };
  const auto select = [](M mask, V a, V b) {
    return reinterpret_cast<V>((mask & reinterpret_cast<M>(a)) | (~mask & reinterpret_cast<M>(b)));
  };
  const V one = {1.0, 1.0}, zero = {0.0, 0.0}, two_pi = {kTwoPi, kTwoPi};
  M any_invalid = {0, 0}, any_multiple = {0, 0};
  for (int i = 0; i < kDof; i += 2) {
    const V value = load(q.data() + i);
    const V first = load(k_first_.data() + i), last = load(k_last_.data() + i);
    const V low = first + select(value + load(offset_first_.data() + i) >= load(lower_.data() + i),
                                 zero, one);
    const V high =
        last - select(value + load(offset_last_.data() + i) <= load(upper_.data() + i), zero, one);
    any_invalid |= low > high;
    any_multiple |= high > low;
    V k = select(low > zero, low, zero);
    k = select(k > high, high, k);
    V x = value + two_pi * k;
    const V limit_lower = load(limit_lower_.data() + i),
            limit_upper = load(limit_upper_.data() + i);
    x = select(x < limit_lower, limit_lower, x);
    x = select(x > limit_upper, limit_upper, x);
    store(x, primary->data() + i);
    store(low, k_low->data() + i);
    store(high, k_high->data() + i);
  }
  *valid = (any_invalid[0] | any_invalid[1]) == 0;
  *multiple = (any_multiple[0] | any_multiple[1]) != 0;
#else
  *valid = true;
  *multiple = false;
  for (int i = 0; i < kDof; ++i) {
    const double value = q[i];
    double low, high;
    CopyRangeOf(i, value, &low, &high);
    *valid &= low <= high;
    *multiple |= high > low;
    const double k = std::min(std::max(0.0, low), high);
    (*primary)[i] = std::clamp(value + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
    (*k_low)[i] = low;
    (*k_high)[i] = high;
  }
#endif
}

void InverseKinematics::SolveAll(const Isometry3& X_BF, IkSolutions* solutions) const {
  solutions->count = 0;
  const auto& joints = robot_->joints();
  if (!analytic_) {
    for (const Joints& seed : numeric_seeds_) {
      Joints q;
      if (!SolveNumeric(X_BF, seed, kAllIterations, &q)) continue;
      bool valid = true;
      for (int i = 0; i < kDof && valid; ++i) {
        valid = NearestCopy(Wrap(q[i]), 0.0, joints[i].limits, &q[i]);
      }
      if (!valid) continue;
      bool duplicate = false;
      for (int s = 0; s < solutions->count && !duplicate; ++s) {
        duplicate = (solutions->solutions[s].q - q).cwiseAbs().maxCoeff() <= kDedupe;
      }
      if (duplicate) continue;
      IkSolution& out = solutions->solutions[solutions->count++];
      out.q = q;
      out.configuration = ConfigurationOf(q);
      if (solutions->count == IkSolutions::kCapacity) return;
    }
    return;
  }

  const PoseTarget target = MakeTarget(X_BF);
  const Joints reference = Joints::Zero();
  BaseSolutions base;
  const double r2 = target.p_AW.x() * target.p_AW.x() + target.p_AW.y() * target.p_AW.y();
  // At x_w = 0 both shoulder branches coincide (and at sin(β + δ) = 0 both elbows).
  const bool one_shoulder = r2 - opw_.b * opw_.b <= kDuplicate * kDuplicate;
  static constexpr int kAllBranches[4][2] = {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
  SolveBranches(target, kAllBranches, one_shoulder ? 2 : 4, reference, true, true, &base);

  // Pass 1 emits, per branch, the copy of every joint nearest zero; pass 2 the other
  // combinations while capacity lasts, so every branch is present even when copies overflow
  // IkSolutions. For a value v in [−π, π] the copies v + 2πk inside joint i's limits are
  // k ∈ [k_low, k_high] with k_low ∈ {k_first_, k_first_ + 1} and k_high ∈ {k_last_ − 1,
  // k_last_}: two comparisons per joint, no loop and no branch. The copy nearest zero is
  // k = clamp(0, k_low, k_high) (|v + 2πk| is convex in k with its minimum at k = 0).
  // Every branch's copies first (independent of each other), then the valid ones compacted
  // without branches.
  std::array<Joints, 8> primary;
  std::array<std::array<double, kDof>, 8> k_low, k_high;  // [base solution][joint]
  std::array<bool, 8> valid, multiple;
  for (int s = 0; s < base.count; ++s) {
    CopyStage(base.solutions[s].q, &primary[s], &k_low[s], &k_high[s], &valid[s], &multiple[s]);
  }
  std::array<int, 8> source_of;  // base solution of each emitted one
  int emitted = 0;
  for (int s = 0; s < base.count; ++s) {
    IkSolution& out = solutions->solutions[emitted];  // kept only when valid
    out.q = primary[s];
    out.configuration = base.solutions[s].configuration;
    source_of[emitted] = s;
    emitted += valid[s] ? 1 : 0;
  }
  solutions->count = emitted;  // base.count ≤ 8 < kCapacity
  for (int e = 0; e < emitted; ++e) {
    const int s = source_of[e];
    if (!multiple[s]) continue;
    const Joints& value = base.solutions[s].q;
    const auto copy = [&](int i, int k) {
      return std::clamp(value[i] + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
    };
    // The joints with more than one copy (usually one: axis 6), counted like an odometer.
    std::array<int, kDof> joint, index, primary_k, low, high;
    int count = 0;
    for (int w = 0; w < wide_count_; ++w) {
      const int i = wide_joints_[w];
      if (k_high[s][i] <= k_low[s][i]) continue;
      joint[count] = i;
      low[count] = static_cast<int>(k_low[s][i]);
      high[count] = static_cast<int>(k_high[s][i]);
      index[count] = low[count];
      primary_k[count] = std::min(std::max(0, low[count]), high[count]);
      ++count;
    }
    if (count == 1) {
      const int i = joint[0];
      for (int k = low[0]; k <= high[0]; ++k) {
        if (k == primary_k[0]) continue;
        if (solutions->count == IkSolutions::kCapacity) return;
        IkSolution& out = solutions->solutions[solutions->count++];
        out = solutions->solutions[e];
        out.q[i] = copy(i, k);
      }
      continue;
    }
    while (true) {
      bool is_primary = true;
      for (int w = 0; w < count; ++w) is_primary &= index[w] == primary_k[w];
      if (!is_primary) {
        if (solutions->count == IkSolutions::kCapacity) return;
        IkSolution& out = solutions->solutions[solutions->count++];
        out = solutions->solutions[e];
        for (int w = 0; w < count; ++w) out.q[joint[w]] = copy(joint[w], index[w]);
      }
      int w = 0;
      while (w < count && index[w] == high[w]) {
        index[w] = low[w];
        ++w;
      }
      if (w == count) break;
      ++index[w];
    }
  }
}

bool InverseKinematics::SolveNearestAnalytic(const Isometry3& X_BF, const Joints& q_previous,
                                             IkSolution* solution) const {
  const auto& joints = robot_->joints();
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
    for (; evaluated < base.count; ++evaluated) {
      const IkSolution& candidate = base.solutions[evaluated];
      Joints q;
      bool ok = true;
      for (int i = 0; i < kDof && ok; ++i) {
        if (narrow_[i]) {  // at most one copy: k_low when there is one
          double low, high;
          CopyRangeOf(i, candidate.q[i], &low, &high);
          ok = low <= high;
          q[i] = Clamp(candidate.q[i] + kTwoPi * low, joints[i].limits);
        } else {
          ok = NearestCopy(candidate.q[i], q_previous[i], joints[i].limits, &q[i]);
        }
      }
      if (!ok) continue;
      const double distance = (q - q_previous).squaredNorm();
      if (distance < best_distance) {
        best_distance = distance;
        best_q = q;
        best = evaluated;
      }
    }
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

bool InverseKinematics::SolveNearest(const Isometry3& X_BF, const Joints& q_previous,
                                     const Joints& q_seed, IkSolution* solution) const {
  if (analytic_) return SolveNearestAnalytic(X_BF, q_previous, solution);
  const auto& joints = robot_->joints();
  Joints q;
  bool converged = SolveNumeric(X_BF, q_seed, kNearestIterations, &q);
  if (!converged && q_seed != q_previous) {
    converged = SolveNumeric(X_BF, q_previous, kNearestIterations, &q);
  }
  if (!converged) return false;
  for (int i = 0; i < kDof; ++i) {
    if (!NearestCopy(q[i], q_previous[i], joints[i].limits, &q[i])) return false;
  }
  solution->q = q;
  solution->configuration = ConfigurationOf(q);
  return true;
}

bool InverseKinematics::SolveNumeric(const Isometry3& X_BF, const Joints& seed, int max_iterations,
                                     Joints* q_out) const {
  const RobotModel& robot = *robot_;
  const Matrix3& R_target = X_BF.linear();
  const Vector3& p_target = X_BF.translation();
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  // Error [p_target − p; log(R_target·Rᵀ)] and the flange Jacobian at q.
  const auto evaluate = [&](const Joints& q, Vector6* error, Jacobian* J) {
    robot.InternalFrames(q, &R, &p);
    const Matrix3 R_BF = R[5] * robot.flange_step_.R;
    const Vector3 p_BF = p[5] + R[5] * robot.flange_step_.p;
    error->head<3>() = p_target - p_BF;
    error->tail<3>() = LogRotation(R_target * R_BF.transpose());
    for (int i = 0; i < kDof; ++i) {
      const Vector3 z = R[i].col(2);
      J->col(i).head<3>() = z.cross(p_BF - p[i]);
      J->col(i).tail<3>() = z;
    }
  };
  const auto converged = [](const Vector6& e) {
    return e.head<3>().norm() <= kNumericTolerance && e.tail<3>().norm() <= kNumericTolerance;
  };

  Joints q = seed;
  Vector6 error;
  Jacobian J;
  evaluate(q, &error, &J);
  if (!error.allFinite()) return false;
  double cost = error.squaredNorm();
  double damping = 1e-6;
  for (int iteration = 0; iteration < max_iterations && !converged(error); ++iteration) {
    Matrix6 A;
    A.noalias() = J.transpose() * J;
    A.diagonal().array() += damping;
    const Vector6 g = J.transpose() * error;
    const Joints step = A.llt().solve(g);
    const Joints q_trial = q + step;
    Vector6 error_trial;
    Jacobian J_trial;
    evaluate(q_trial, &error_trial, &J_trial);
    const double cost_trial = error_trial.squaredNorm();
    if (std::isfinite(cost_trial) && cost_trial < cost) {
      q = q_trial;
      error = error_trial;
      J = J_trial;
      cost = cost_trial;
      damping = std::max(damping * 1e-2, 1e-15);
    } else {
      damping *= 10.0;
      if (damping > 1e6) break;  // stalled: a local minimum or the floor of rounding
    }
  }
  const bool ok = converged(error) || (error.head<3>().norm() <= kNumericStallTolerance &&
                                       error.tail<3>().norm() <= kNumericStallTolerance);
  if (!ok || !q.allFinite()) return false;
  *q_out = q;
  return true;
}

}  // namespace cellpath::core
