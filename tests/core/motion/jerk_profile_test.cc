#include "core/motion/jerk_profile.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace cellpath::core {
namespace {

using State1 = AxisState<1>;

State1 Make(double s, double v, double a) {
  State1 x;
  x.s << s;
  x.v << v;
  x.a << a;
  return x;
}

// The three constraints of Eq. 10 with T1 = T2 = T3 = T_C/3, as printed in the paper.
void Eq10Residuals(const State1& S, const State1& E, double T_C, double J1, double J2, double J3,
                   double* ra, double* rv, double* rs) {
  const double T = T_C / 3, As = S.a[0], Vs = S.v[0], Ss = S.s[0];
  *ra = As + J1 * T + J2 * T + J3 * T - E.a[0];
  *rv = Vs + As * T + J1 / 2 * T * T + (As + J1 * T) * T + J2 / 2 * T * T +
        (As + J1 * T + J2 * T) * T + J3 / 2 * T * T - E.v[0];
  *rs = Ss + Vs * T + As / 2 * T * T + J1 / 6 * T * T * T + (Vs + As * T + J1 / 2 * T * T) * T +
        (As + J1 * T) / 2 * T * T + J2 / 6 * T * T * T +
        (Vs + As * T + J1 / 2 * T * T + (As + J1 * T) * T + J2 / 2 * T * T) * T +
        (As + J1 * T + J2 * T) / 2 * T * T + J3 / 6 * T * T * T - E.s[0];
}

TEST(JerkProfileTest, DerivedEq11MeetsAllThreeConstraintsOfEq10) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> position(-1, 1), velocity(-2, 2), acceleration(-20, 20),
      duration(0.01, 1.0);
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const State1 S = Make(position(rng), velocity(rng), acceleration(rng));
    const State1 E = Make(position(rng), velocity(rng), acceleration(rng));
    const double T_C = duration(rng);
    const Eigen::Matrix<double, 1, 3> J = ThreeSegmentJerks(S, E, T_C);
    double ra, rv, rs;
    Eq10Residuals(S, E, T_C, J(0), J(1), J(2), &ra, &rv, &rs);
    worst = std::max({worst, std::abs(ra), std::abs(rv), std::abs(rs)});
    ASSERT_LT(std::abs(ra), 1e-9) << "case " << i;
    ASSERT_LT(std::abs(rv), 1e-9) << "case " << i;
    ASSERT_LT(std::abs(rs), 1e-9) << "case " << i;
    // The evaluated profile lands on the end state too.
    ThreeSegmentProfile<1> profile(S, E, T_C);
    Eigen::Matrix<double, 1, 1> s, v, a;
    profile.Evaluate(T_C, &s, &v, &a);
    ASSERT_NEAR(s[0], E.s[0], 1e-9);
    ASSERT_NEAR(v[0], E.v[0], 1e-9);
    ASSERT_NEAR(a[0], E.a[0], 1e-9);
    profile.Evaluate(0, &s, &v, &a);
    ASSERT_NEAR(s[0], S.s[0], 1e-15);
    ASSERT_NEAR(v[0], S.v[0], 1e-15);
    ASSERT_NEAR(a[0], S.a[0], 1e-15);
  }
  RecordProperty("worst_residual", std::to_string(worst));
}

TEST(JerkProfileTest, PrintedEq11ViolatesEq10) {
  // Eq. 11 as printed: + signs on the velocity and acceleration terms of J1 and J3.
  const State1 S = Make(0.0, 0.1, 0.5), E = Make(0.03, 0.2, -0.4);
  const double T_C = 0.2, D = E.s[0] - S.s[0], T3 = 2 * T_C * T_C * T_C;
  const double J1 =
      (54 * D + 18 * (2 * S.v[0] + E.v[0]) * T_C + (11 * S.a[0] - 2 * E.a[0]) * T_C * T_C) / T3;
  const double J2 = (108 * (S.s[0] - E.s[0]) + 54 * (S.v[0] + E.v[0]) * T_C +
                     (7 * S.a[0] - 7 * E.a[0]) * T_C * T_C) /
                    T3;
  const double J3 =
      (54 * D + 18 * (S.v[0] + 2 * E.v[0]) * T_C + (2 * S.a[0] - 11 * E.a[0]) * T_C * T_C) / T3;
  double ra, rv, rs;
  Eq10Residuals(S, E, T_C, J1, J2, J3, &ra, &rv, &rs);
  EXPECT_GT(std::abs(ra) + std::abs(rv) + std::abs(rs), 1e-3);
  // J2 as printed is right.
  EXPECT_NEAR(J2, ThreeSegmentJerks(S, E, T_C)(1), 1e-9);
}

TEST(JerkProfileTest, ConstantVelocityCornerIsTheTrapezoidOfEq12) {
  const double V_S = 0.08, V_E = -0.05, T_C = 0.3;
  const State1 S = Make(0, V_S, 0), E = Make((V_S + V_E) * T_C / 2, V_E, 0);
  const auto J = ThreeSegmentJerks(S, E, T_C);
  EXPECT_NEAR(J(1), 0.0, 1e-12);
  EXPECT_NEAR(J(2), -J(0), 1e-12);
  const double A_peak = J(0) * T_C / 3;
  EXPECT_NEAR(A_peak, 3 * (V_E - V_S) / (2 * T_C), 1e-12);  // Eq. 12
}

TEST(JerkProfileTest, CartesianBlendMidPointIsAtEq16Distance) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> component(-1, 1), feed(0.01, 0.3), duration(0.01, 0.5);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d C(component(rng), component(rng), component(rng));
    const Eigen::Vector3d t1 =
        Eigen::Vector3d(component(rng), component(rng), component(rng)).normalized();
    const Eigen::Vector3d t2 =
        Eigen::Vector3d(component(rng), component(rng), component(rng)).normalized();
    const double F1 = feed(rng), F2 = feed(rng), T_C = duration(rng);
    const Eigen::Vector3d V1 = F1 * t1, V2 = F2 * t2;
    AxisState<3> start{C - V1 * T_C / 2, V1, Eigen::Vector3d::Zero()};
    AxisState<3> end{C + V2 * T_C / 2, V2, Eigen::Vector3d::Zero()};
    ThreeSegmentProfile<3> blend(start, end, T_C);
    Eigen::Vector3d s, v, a;
    blend.Evaluate(T_C / 2, &s, &v, &a);
    const double expected = 13.0 / 144.0 * (V2 - V1).norm() * T_C;  // Eq. 16
    ASSERT_NEAR((s - C).norm(), expected, 1e-12) << "case " << i;
    ASSERT_NEAR(MidCornerDeviation((V2 - V1).norm(), T_C), expected, 1e-15);
    // Eq. 17 inverts Eq. 16.
    ASSERT_NEAR(CornerDurationForTolerance((V2 - V1).norm(), expected), T_C, 1e-12);
  }
}

TEST(JerkProfileTest, ProfileIsContinuousInPositionVelocityAcceleration) {
  const State1 S = Make(0.1, -0.3, 2.0), E = Make(-0.2, 0.4, -1.0);
  const double T_C = 0.15;
  ThreeSegmentProfile<1> p(S, E, T_C);
  for (double boundary : {T_C / 3, 2 * T_C / 3}) {
    Eigen::Matrix<double, 1, 1> s1, v1, a1, s2, v2, a2;
    p.Evaluate(boundary - 1e-12, &s1, &v1, &a1);
    p.Evaluate(boundary + 1e-12, &s2, &v2, &a2);
    EXPECT_NEAR(s1[0], s2[0], 1e-9);
    EXPECT_NEAR(v1[0], v2[0], 1e-9);
    EXPECT_NEAR(a1[0], a2[0], 1e-7);
  }
}

}  // namespace
}  // namespace cellpath::core
