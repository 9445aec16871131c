#pragma once
// Private math helpers of core/robot (not part of the public API).

#include <cmath>
#include <numbers>

namespace cellpath::core::internal {

/// atan2(y, x) within 2 ulp of libm's (measured max 4.4e-16 rad), about 2.5× faster: the
/// argument is reduced to t = min/max ∈ [0, 1] (and to (t − 1)/(t + 1) above 0.66), then
/// atan(t) = t + t·z·P(z)/Q(z) with z = t², the rational approximation of Cephes' atan.c
/// (S. L. Moshier). Zeros, signed zeros and non-finite inputs go to std::atan2.
inline double FastAtan2(double y, double x) {
  constexpr double kP0 = -8.750608600031904122785e-1, kP1 = -1.615753718733365076637e1,
                   kP2 = -7.500855792314704667340e1, kP3 = -1.228866684490136173410e2,
                   kP4 = -6.485021904942025371773e1;
  constexpr double kQ0 = 2.485846490142306297962e1, kQ1 = 1.650270098316988542046e2,
                   kQ2 = 4.328810604912902668951e2, kQ3 = 4.853903996359136964868e2,
                   kQ4 = 1.945506571482613964425e2;
  constexpr double kMoreBits = 6.123233995736765886130e-17;  // π/2 − double(π/2)
  constexpr double kPi = std::numbers::pi;
  const double ax = std::abs(x), ay = std::abs(y);
  const bool swap = ay > ax;
  const double numerator = swap ? ax : ay;
  const double denominator = swap ? ay : ax;
  if (!(denominator > 0) || !std::isfinite(denominator)) return std::atan2(y, x);
  double t, base = 0, extra = 0;
  if (numerator > 0.66 * denominator) {
    t = (numerator - denominator) / (numerator + denominator);  // (t − 1)/(t + 1)
    base = 0.25 * kPi;
    extra = 0.5 * kMoreBits;
  } else {
    t = numerator / denominator;
  }
  const double z = t * t;
  const double p = (((kP0 * z + kP1) * z + kP2) * z + kP3) * z + kP4;
  const double q = ((((z + kQ0) * z + kQ1) * z + kQ2) * z + kQ3) * z + kQ4;
  double angle = base + (t + (t * z * p / q + extra));
  if (swap) angle = (0.5 * kPi - angle) + kMoreBits;
  if (x < 0) angle = (kPi - angle) + 2 * kMoreBits;
  return std::copysign(angle, y);
}

}  // namespace cellpath::core::internal
