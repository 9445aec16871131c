#include "core/motion/jerk_profile.h"

#include <limits>

namespace cellpath::core {

// Derivation of Eq. 11 (T = T_C / 3, D = S_E − S_S). A jerk j held on [a, a + T] adds to the
// state at t_end: j·T to the acceleration, j·[(t_end − a)² − (t_end − a − T)²]/2 to the
// velocity and j·[(t_end − a)³ − (t_end − a − T)³]/6 to the position. With t_end = 3T:
//   A_E − A_S               = T  (J1 + J2 + J3)
//   V_E − V_S − 3T·A_S      = T² (5/2 J1 + 3/2 J2 + 1/2 J3)
//   D − 3T·V_S − 9/2 T²·A_S = T³ (19/6 J1 + 7/6 J2 + 1/6 J3)
// With a = (A_E − A_S)/T, b = (V_E − V_S − 3T A_S)/T², c = (D − 3T V_S − 9/2 T² A_S)/T³:
//   J1 = c − b + a/3,  J2 = 3b − 2c − 7a/6,  J3 = c − 2b + 11a/6,
// which in T_C is the form in jerk_profile.h. The tests check Eq. 10 on random cases.

double MidCornerDeviation(double velocity_change, double T_C) {
  return 13.0 / 144.0 * velocity_change * T_C;
}

double CornerDurationForTolerance(double velocity_change, double tolerance) {
  if (velocity_change <= 0.0) return std::numeric_limits<double>::infinity();
  return 144.0 * tolerance / (13.0 * velocity_change);
}

}  // namespace cellpath::core
