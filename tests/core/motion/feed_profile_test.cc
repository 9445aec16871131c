#include "core/motion/feed_profile.h"

#include <cmath>

#include <gtest/gtest.h>

namespace cellpath::core {
namespace {

TEST(FeedProfileTest, RampStartsAndStopsAtRestAndCruisesAtOne) {
  const FeedProfile f(2.0, 10.0, 100.0);
  double tau, v, a;
  f.Evaluate(0.0, &tau, &v, &a);
  EXPECT_EQ(tau, 0.0);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(a, 0.0);
  f.Evaluate(f.duration(), &tau, &v, &a);
  EXPECT_NEAR(tau, 2.0, 1e-12);
  EXPECT_NEAR(v, 0.0, 1e-12);
  EXPECT_NEAR(a, 0.0, 1e-12);
  f.Evaluate(f.duration() / 2, &tau, &v, &a);
  EXPECT_NEAR(v, 1.0, 1e-12);
  EXPECT_NEAR(f.peak(), 1.0, 1e-15);
  // The ramp costs half its duration: duration = τ_total + T_ramp.
  EXPECT_NEAR(f.duration(), 2.0 + f.ramp_duration(), 1e-12);
}

TEST(FeedProfileTest, ContinuousAndJerkLimited) {
  const double a_max = 10.0, j_max = 100.0;
  const FeedProfile f(1.0, a_max, j_max);
  const double dt = 1e-5;
  double tau0, v0, acc0;
  f.Evaluate(0, &tau0, &v0, &acc0);
  for (double t = dt; t <= f.duration(); t += dt) {
    double tau, v, a;
    f.Evaluate(t, &tau, &v, &a);
    ASSERT_LE(std::abs(a), a_max + 1e-9);
    ASSERT_LE(std::abs(a - acc0) / dt, j_max * (1 + 1e-6));
    ASSERT_NEAR(tau - tau0, 0.5 * (v + v0) * dt, 1e-9);
    ASSERT_NEAR(v - v0, 0.5 * (a + acc0) * dt, 1e-8);
    tau0 = tau, v0 = v, acc0 = a;
  }
}

TEST(FeedProfileTest, ShortPathPeaksBelowFullFeed) {
  const FeedProfile f(0.05, 10.0, 100.0);  // full ramps would need τ = 0.2
  EXPECT_LT(f.peak(), 1.0);
  EXPECT_GT(f.peak(), 0.0);
  double tau, v, a;
  f.Evaluate(f.duration(), &tau, &v, &a);
  EXPECT_NEAR(tau, 0.05, 1e-12);
  f.Evaluate(f.duration() / 2, &tau, &v, &a);
  EXPECT_NEAR(v, f.peak(), 1e-12);
  EXPECT_NEAR(tau, 0.025, 1e-12);
}

TEST(FeedProfileTest, TimeAtInvertsTau) {
  for (double total : {0.05, 0.3, 3.0}) {
    const FeedProfile f(total, 10.0, 100.0);
    for (int i = 0; i <= 200; ++i) {
      const double t = f.duration() * i / 200;
      double tau, v, a;
      f.Evaluate(t, &tau, &v, &a);
      ASSERT_NEAR(f.TimeAt(tau), t, v > 1e-3 ? 1e-9 : 2e-3) << "total " << total << " t " << t;
    }
  }
}

TEST(SCurveRampTest, PeakForDistanceInvertsDistance) {
  for (double peak : {0.01, 0.5, 1.0, 3.0}) {
    const SCurveRamp r(peak, 10.0, 100.0);
    EXPECT_NEAR(SCurveRamp::PeakForDistance(r.distance(), 10.0, 100.0), peak, 1e-12);
  }
}

}  // namespace
}  // namespace cellpath::core
