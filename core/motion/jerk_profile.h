#pragma once
/// The paper's 3-segment constant-jerk profile (Eq. 8–11), for one axis or for all joints at
/// once: on [0, T_C] the jerk is J1, J2, J3 on three equal thirds, chosen so that position,
/// velocity and acceleration meet given values at both ends (Eq. 10).
///
/// Eq. 11 as printed has the wrong sign on the velocity and acceleration terms of J1 and J3.
/// Derived again (T = T_C/3, D = S_E − S_S; see DeriveJerks in jerk_profile.cc):
///   J1 = [54 D − 18(2V_S + V_E) T_C + (2A_E − 11A_S) T_C²] / (2 T_C³)
///   J2 = [−108 D + 54(V_S + V_E) T_C + 7(A_S − A_E) T_C²] / (2 T_C³)
///   J3 = [54 D − 18(V_S + 2V_E) T_C + (11A_E − 2A_S) T_C²] / (2 T_C³)
/// (J2 agrees with the paper.) With A_S = A_E = 0 and D = (V_S + V_E) T_C / 2 this gives
/// J2 = 0, J3 = −J1 and the trapezoidal acceleration of Eq. 12 with A_peak = 3ΔV / (2 T_C).

#include <Eigen/Core>

namespace cellpath::core {

/// Boundary state of one axis (or of every joint, with N > 1): position, velocity,
/// acceleration in the axis' units (m or rad, per s, per s²).
template <int N>
struct AxisState {
  Eigen::Matrix<double, N, 1> s, v, a;
};

/// Jerks J1, J2, J3 (Eq. 11 corrected) for duration T_C > 0.
/// @returns the jerks as columns 0, 1, 2.
template <int N>
Eigen::Matrix<double, N, 3> ThreeSegmentJerks(const AxisState<N>& start, const AxisState<N>& end,
                                              double T_C) {
  const Eigen::Matrix<double, N, 1> D = end.s - start.s;
  const double T2 = T_C * T_C;
  const double k = 1.0 / (2.0 * T2 * T_C);
  Eigen::Matrix<double, N, 3> J;
  J.col(0) =
      k * (54.0 * D - 18.0 * T_C * (2.0 * start.v + end.v) + T2 * (2.0 * end.a - 11.0 * start.a));
  J.col(1) = k * (-108.0 * D + 54.0 * T_C * (start.v + end.v) + 7.0 * T2 * (start.a - end.a));
  J.col(2) =
      k * (54.0 * D - 18.0 * T_C * (start.v + 2.0 * end.v) + T2 * (11.0 * end.a - 2.0 * start.a));
  return J;
}

/// A solved 3-segment profile: the state at the start of each third and its jerk, so that
/// evaluation is one cubic per axis (Eq. 9).
template <int N>
class ThreeSegmentProfile {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  ThreeSegmentProfile() = default;
  /// @param T_C total duration [s], > 0.
  ThreeSegmentProfile(const AxisState<N>& start, const AxisState<N>& end, double T_C)
      : duration_(T_C), third_(T_C / 3.0) {
    jerks_ = ThreeSegmentJerks(start, end, T_C);
    s_[0] = start.s;
    v_[0] = start.v;
    a_[0] = start.a;
    const double h = third_;
    for (int i = 0; i < 2; ++i) {
      const Vector& j = jerks_.col(i);
      s_[i + 1] = s_[i] + v_[i] * h + a_[i] * (h * h / 2) + j * (h * h * h / 6);
      v_[i + 1] = v_[i] + a_[i] * h + j * (h * h / 2);
      a_[i + 1] = a_[i] + j * h;
    }
  }

  double duration() const { return duration_; }
  const Eigen::Matrix<double, N, 3>& jerks() const { return jerks_; }

  /// Position, velocity, acceleration at t ∈ [0, T_C] (clamped), and the jerk in force.
  void Evaluate(double t, Vector* s, Vector* v, Vector* a, Vector* j = nullptr) const {
    // Clamped to [0, duration]; NaN counts as 0, so that the segment index below is always
    // 0, 1 or 2 (a NaN cast to int indexed far outside the arrays).
    t = t > 0 ? (t < duration_ ? t : duration_) : 0;
    const double segment = third_ > 0 ? t / third_ : 0;
    const int i = segment >= 2 ? 2 : (segment >= 1 ? 1 : 0);
    const double h = t - i * third_;
    const auto jerk = jerks_.col(i);
    *s = s_[i] + v_[i] * h + a_[i] * (h * h / 2) + jerk * (h * h * h / 6);
    *v = v_[i] + a_[i] * h + jerk * (h * h / 2);
    *a = a_[i] + jerk * h;
    if (j != nullptr) *j = jerk;
  }

 private:
  double duration_ = 0, third_ = 0;
  Eigen::Matrix<double, N, 3> jerks_ = Eigen::Matrix<double, N, 3>::Zero();
  Vector s_[3], v_[3], a_[3];
};

/// Eq. 16: the distance of the mid-corner point from the corner for a Cartesian blend of
/// duration T_C between constant velocities V1 (before) and V2 (after): 13/144·‖V2 − V1‖·T_C.
double MidCornerDeviation(double velocity_change, double T_C);

/// Eq. 17: the blend duration whose mid-corner deviation is `tolerance`:
/// T_C = 144·ε / (13·‖V2 − V1‖). Infinite when the velocity does not change.
double CornerDurationForTolerance(double velocity_change, double tolerance);

}  // namespace cellpath::core
