#include "core/robot/fast_math_internal.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace cellpath::core {
namespace {

TEST(FastAtan2Test, AgreesWithLibmWithinFourUlp) {
  std::mt19937_64 engine(8);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  double max_error = 0;
  for (int n = 0; n < 2000000; ++n) {
    double x = uniform(engine), y = uniform(engine);
    if (n % 4 == 1) x *= 1e-9;                              // near ±π/2
    if (n % 4 == 2) y *= 1e-9;                              // near 0 and ±π
    if (n % 8 == 3) y = x * (1 + 1e-12 * uniform(engine));  // near the ±π/4 diagonals
    max_error = std::max(max_error, std::abs(internal::FastAtan2(y, x) - std::atan2(y, x)));
  }
  EXPECT_LT(max_error, 4 * 4.5e-16);  // 4 ulp of π
}

TEST(FastAtan2Test, KeepsSignedZerosAndAxes) {
  const double cases[][2] = {{0.0, 1.0},   {0.0, -1.0},   {-0.0, -1.0}, {1.0, 0.0},
                             {-1.0, 0.0},  {0.0, 0.0},    {-0.0, 0.0},  {1.0, 1.0},
                             {-1.0, -1.0}, {1e-300, 1.0}, {1.0, 1e-300}};
  for (const auto& c : cases) {
    const double fast = internal::FastAtan2(c[0], c[1]);
    const double libm = std::atan2(c[0], c[1]);
    EXPECT_NEAR(fast, libm, 1e-16) << c[0] << ", " << c[1];
    EXPECT_EQ(std::signbit(fast), std::signbit(libm)) << c[0] << ", " << c[1];
  }
}

TEST(FastAtan2Test, PairedAgreesWithScalar) {
  std::mt19937_64 engine(9);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  double max_difference = 0;
  for (int n = 0; n < 1000000; ++n) {
    double x0 = uniform(engine), y0 = uniform(engine), x1 = uniform(engine), y1 = uniform(engine);
    if (n % 4 == 1) x0 *= 1e-9;
    if (n % 4 == 2) y1 *= 1e-9;
    if (n % 8 == 3) y0 = x0 * (1 + 1e-12 * uniform(engine));
    double a0, a1;
    internal::FastAtan2x2(y0, x0, y1, x1, &a0, &a1);
    max_difference = std::max(max_difference, std::abs(a0 - internal::FastAtan2(y0, x0)));
    max_difference = std::max(max_difference, std::abs(a1 - internal::FastAtan2(y1, x1)));
  }
  EXPECT_LT(max_difference, 4.5e-16);  // identical without FMA contraction
}

TEST(FastAtan2Test, PairedKeepsSignedZerosAxesAndNonFinite) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double cases[][2] = {{0.0, 1.0},    {0.0, -1.0},   {-0.0, -1.0}, {1.0, 0.0},  {-1.0, 0.0},
                             {0.0, 0.0},    {-0.0, 0.0},   {-0.0, -0.0}, {1.0, 1.0},  {-1.0, -1.0},
                             {1e-300, 1.0}, {1.0, 1e-300}, {1.0, kInf},  {kInf, -1.0}};
  for (const auto& c : cases) {
    for (const auto& other : cases) {
      double a0, a1;
      internal::FastAtan2x2(c[0], c[1], other[0], other[1], &a0, &a1);
      EXPECT_NEAR(a0, std::atan2(c[0], c[1]), 1e-16) << c[0] << ", " << c[1];
      EXPECT_EQ(std::signbit(a0), std::signbit(std::atan2(c[0], c[1]))) << c[0] << ", " << c[1];
      EXPECT_NEAR(a1, std::atan2(other[0], other[1]), 1e-16) << other[0] << ", " << other[1];
    }
  }
}

}  // namespace
}  // namespace cellpath::core
