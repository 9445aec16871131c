#include "core/geometry/pose.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace cellpath::core {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(PoseTest, ToolAxisIsThirdColumnOfPaperRotation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 1000; ++i) {
    const double a = angle(rng), b = angle(rng) / 2, g = angle(rng);
    const Vector3 O = RotationFromPaperAngles(a, b, g).col(2);
    EXPECT_LT((O - ToolAxisFromPaperAngles(a, b)).norm(), 1e-14);
  }
}

TEST(PoseTest, PaperAnglesRoundTrip) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 10000; ++i) {
    const double a = angle(rng), b = angle(rng) / 2, g = angle(rng);
    const Matrix3 R = RotationFromPaperAngles(a, b, g);
    const Vector3 r = PaperAnglesFromRotation(R);
    EXPECT_LT((RotationFromPaperAngles(r[0], r[1], r[2]) - R).norm(), 1e-12);
    EXPECT_NEAR(r[0], a, 1e-9);
    EXPECT_NEAR(r[1], b, 1e-9);
    EXPECT_NEAR(r[2], g, 1e-9);
  }
}

TEST(PoseTest, PaperAnglesAtGimbalLockStillReproduceRotation) {
  for (double b : {kPi / 2, -kPi / 2}) {
    const Matrix3 R = RotationFromPaperAngles(0.7, b, -0.3);
    const Vector3 r = PaperAnglesFromRotation(R);
    EXPECT_LT((RotationFromPaperAngles(r[0], r[1], r[2]) - R).norm(), 1e-12);
  }
}

TEST(PoseTest, Eq6RecoversAlphaBetaFromToolAxis) {
  // Table 1 pose 1: α = 30°, β = −25°.
  const double a = 30 * kPi / 180, b = -25 * kPi / 180;
  const Vector3 O = ToolAxisFromPaperAngles(a, b);
  EXPECT_NEAR(std::atan2(-O.y(), O.z()), a, 1e-15);
  EXPECT_NEAR(std::asin(O.x()), b, 1e-15);
}

TEST(PoseTest, SlerpMovesAtConstantAngularRateOnTheGreatCircle) {
  const Vector3 O1 = ToolAxisFromPaperAngles(0.5, -0.4);
  const Vector3 O2 = ToolAxisFromPaperAngles(-0.3, -0.5);
  const double phi = AngleBetween(O1, O2);
  const Vector3 n = O1.cross(O2).normalized();
  for (int i = 0; i <= 100; ++i) {
    const double u = i / 100.0;
    const Vector3 O = Slerp(O1, O2, u);
    EXPECT_NEAR(O.norm(), 1.0, 1e-15);
    EXPECT_NEAR(AngleBetween(O1, O), u * phi, 1e-12);
    EXPECT_NEAR(n.dot(O), 0.0, 1e-15);
  }
}

TEST(PoseTest, DistanceToSegmentAndArc) {
  const Vector3 a(0, 0, 0), b(1, 0, 0);
  EXPECT_DOUBLE_EQ(DistanceToSegment(Vector3(0.5, 2, 0), a, b), 2.0);
  EXPECT_DOUBLE_EQ(DistanceToSegment(Vector3(-3, 4, 0), a, b), 5.0);
  EXPECT_DOUBLE_EQ(DistanceToSegment(Vector3(0, 1, 0), a, a), 1.0);
  // Arc from +x toward +y over 90°, normal +z.
  const Vector3 x = Vector3::UnitX(), z = Vector3::UnitZ();
  EXPECT_NEAR(AngleToArc(Vector3(1, 1, 0).normalized(), x, z, kPi / 2), 0.0, 1e-15);
  EXPECT_NEAR(AngleToArc(Vector3(1, 0, 1).normalized(), x, z, kPi / 2), kPi / 4, 1e-15);
  EXPECT_NEAR(AngleToArc(-Vector3::UnitY(), x, z, kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(AngleToArc(Vector3(-1, 0, 0), x, z, kPi / 2), kPi / 2, 1e-15);
}

TEST(PoseTest, RotationAngleAccurateNearZeroAndPi) {
  const Matrix3 I = Matrix3::Identity();
  EXPECT_NEAR(RotationAngle(I, AxisAngle(Vector3::UnitY(), 1e-9)), 1e-9, 1e-20);
  EXPECT_NEAR(RotationAngle(I, AxisAngle(Vector3::UnitY(), kPi - 1e-7)), kPi - 1e-7, 1e-12);
}

TEST(PoseTest, WrapAngle) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * kPi, 1e-15);
}

TEST(PoseTest, UrdfRpyConvention) {
  const Isometry3 X = TransformFromXyzRpy(Vector3(1, 2, 3), Vector3(0.1, 0.2, 0.3));
  const Matrix3 expected =
      (Eigen::AngleAxisd(0.3, Vector3::UnitZ()) * Eigen::AngleAxisd(0.2, Vector3::UnitY()) *
       Eigen::AngleAxisd(0.1, Vector3::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((X.linear() - expected).norm(), 1e-15);
  EXPECT_EQ(X.translation(), Vector3(1, 2, 3));
}

}  // namespace
}  // namespace cellpath::core
