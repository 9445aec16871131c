#include "bench/time_optimal_reference.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include "tests/common/allocation_counter.h"

namespace cellpath::bench {
namespace {

using core::Joints;
using Limits = std::array<double, core::kDof>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// dq/ds and d²q/ds² of a path at s.
using PathDerivatives = std::function<void(double s, Joints* dq, Joints* ddq)>;

std::vector<PathPoint> SamplePath(const std::vector<double>& grid, const PathDerivatives& f) {
  std::vector<PathPoint> path(grid.size());
  for (size_t i = 0; i < grid.size(); ++i) {
    path[i].s = grid[i];
    f(grid[i], &path[i].dq, &path[i].ddq);
  }
  return path;
}

std::vector<double> UniformGrid(double s0, double s1, int intervals) {
  std::vector<double> grid(intervals + 1);
  for (int i = 0; i <= intervals; ++i) grid[i] = s0 + (s1 - s0) * i / intervals;
  grid.back() = s1;
  return grid;
}

// A grid whose spacing varies by a factor of up to 4 from one interval to the next.
std::vector<double> RandomGrid(double s0, double s1, int intervals, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> spacing(0.25, 1.0);
  std::vector<double> grid(intervals + 1, 0.0);
  for (int i = 1; i <= intervals; ++i) grid[i] = grid[i - 1] + spacing(rng);
  for (double& s : grid) s = s0 + (s1 - s0) * s / grid.back();
  grid.back() = s1;
  return grid;
}

// Rest-to-rest minimum time over a distance L with speed ≤ v and acceleration ≤ a.
double BangBangTime(double L, double v, double a) {
  if (v * v / a >= L) return 2 * std::sqrt(L / a);  // triangular
  return L / v + v / a;                             // trapezoidal
}

// A straight line q = q0 + d·s in joint space; joint 1 (index 1) binds both limits:
// v_j / |d_j| and a_j / |d_j| are smallest there.
const Joints kDirection = (Joints() << 0.3, -1.2, 0.5, 0.0, 0.1, -0.4).finished();
const Limits kVelocity = {2.0, 1.5, 2.0, 3.0, 3.0, 3.0};
const Limits kAcceleration = {8.0, 6.0, 8.0, 10.0, 10.0, 10.0};
constexpr double kLineSpeed = 1.5 / 1.2;  // the binding joint's v / |d|
constexpr double kLineAcceleration = 6.0 / 1.2;

void Line(double, Joints* dq, Joints* ddq) {
  *dq = kDirection;
  ddq->setZero();
}

TEST(TimeOptimalReferenceTest, StraightLineMatchesTriangularBangBang) {
  // v² / a = 0.3125 > L = 0.2: the speed limit is never reached.
  const double L = 0.2;
  const double expected = BangBangTime(L, kLineSpeed, kLineAcceleration);
  ASSERT_GE(kLineSpeed * kLineSpeed / kLineAcceleration, L);  // triangular
  for (const std::vector<double>& grid :
       {UniformGrid(0, L, 2000), UniformGrid(0, L, 2001), RandomGrid(0, L, 2000, 11)}) {
    absl::StatusOr<ReferenceResult> r =
        TimeOptimalDuration(SamplePath(grid, Line), kVelocity, kAcceleration);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->feasible);
    EXPECT_NEAR(r->duration, expected, 0.005 * expected);
    EXPECT_EQ(r->sdot.front(), 0.0);
    EXPECT_EQ(r->sdot.back(), 0.0);
    EXPECT_DOUBLE_EQ(r->t.back(), r->duration);
    const double peak = *std::max_element(r->sdot.begin(), r->sdot.end());
    EXPECT_NEAR(peak, std::sqrt(kLineAcceleration * L), 0.005 * peak);
  }
  // An even uniform grid puts the switch on a grid point: exact to rounding.
  absl::StatusOr<ReferenceResult> r =
      TimeOptimalDuration(SamplePath(UniformGrid(0, L, 2000), Line), kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->duration, expected, 1e-9 * expected);
}

TEST(TimeOptimalReferenceTest, StraightLineMatchesTrapezoidalBangBang) {
  const double L = 3.0;
  const double expected = BangBangTime(L, kLineSpeed, kLineAcceleration);
  ASSERT_GT(L, kLineSpeed * kLineSpeed / kLineAcceleration);  // cruises
  for (const std::vector<double>& grid : {UniformGrid(0, L, 3000), RandomGrid(0, L, 3000, 12)}) {
    absl::StatusOr<ReferenceResult> r =
        TimeOptimalDuration(SamplePath(grid, Line), kVelocity, kAcceleration);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_NEAR(r->duration, expected, 0.005 * expected);
    // The cruise is at the binding joint's limit, no faster.
    for (double sdot : r->sdot) ASSERT_LE(std::abs(kDirection[1]) * sdot, 1.5 * (1 + 1e-12));
    EXPECT_NEAR(*std::max_element(r->sdot.begin(), r->sdot.end()), kLineSpeed, 1e-12);
  }
}

TEST(TimeOptimalReferenceTest, VelocityCapGivesLengthOverCapPlusRamps) {
  const double L = 3.0, cap = 0.5;  // below the joints' own speed bound 1.25
  ASSERT_LT(cap, kLineSpeed);
  std::vector<PathPoint> path = SamplePath(RandomGrid(0, L, 3000, 13), Line);
  for (PathPoint& p : path) p.max_sdot = cap;
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok()) << r.status();
  const double expected = L / cap + cap / kLineAcceleration;
  EXPECT_NEAR(r->duration, expected, 0.005 * expected);
  for (double sdot : r->sdot) ASSERT_LE(sdot, cap);
  // A cap over part of the path only: the ramps down to it and back up.
  path = SamplePath(UniformGrid(0, L, 3000), Line);
  for (PathPoint& p : path) p.max_sdot = p.s >= 1.0 && p.s <= 2.0 ? cap : kInf;
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok());
  // Outside [1, 2]: 0 → v → cap on [0, 1], cap → v → 0 on [2, 3], each a stretch
  // of length 1 with ramps of v²/(2a) = 0.156 and (v² − cap²)/(2a) = 0.131.
  const double v = kLineSpeed, a = kLineAcceleration;
  const double ramp_up = v / a, ramp_down = (v - cap) / a;
  const double cruise = 1.0 - v * v / (2 * a) - (v * v - cap * cap) / (2 * a);
  ASSERT_GT(cruise, 0);
  const double outer = ramp_up + ramp_down + cruise / v;
  EXPECT_NEAR(r->duration, 2 * outer + 1.0 / cap, 0.005 * r->duration);
}

// q1 = sin s, q2 = cos s over a full turn: both joints bind, each by velocity and by
// acceleration in turn, and the controllable sets shape the profile everywhere.
void Circle(double s, Joints* dq, Joints* ddq) {
  dq->setZero();
  ddq->setZero();
  (*dq)[0] = std::cos(s);
  (*dq)[1] = -std::sin(s);
  (*ddq)[0] = -std::sin(s);
  (*ddq)[1] = -std::cos(s);
}

// The band of s̈ that joints 0 and 1 admit at (s, x = ṡ²), and the maximum velocity curve.
void AdmissibleAcceleration(const PathDerivatives& f, double s, double x, const Limits& a,
                            double* low, double* high) {
  Joints dq, ddq;
  f(s, &dq, &ddq);
  *low = -kInf;
  *high = kInf;
  for (int j = 0; j < 2; ++j) {
    if (dq[j] == 0) continue;
    const double u1 = (-a[j] - ddq[j] * x) / dq[j], u2 = (a[j] - ddq[j] * x) / dq[j];
    *low = std::max(*low, std::min(u1, u2));
    *high = std::min(*high, std::max(u1, u2));
  }
}

double MaximumVelocityCurve(const PathDerivatives& f, double s, const Limits& v, const Limits& a) {
  Joints dq, ddq;
  f(s, &dq, &ddq);
  double x = kInf;
  for (int j = 0; j < 2; ++j) {
    if (dq[j] != 0) x = std::min(x, std::pow(v[j] / dq[j], 2));
    if (dq[j] == 0 && ddq[j] != 0) x = std::min(x, a[j] / std::abs(ddq[j]));
  }
  const double denominator = std::abs(ddq[1] * dq[0] - ddq[0] * dq[1]);
  if (denominator > 0) {
    x = std::min(x, (a[0] * std::abs(dq[1]) + a[1] * std::abs(dq[0])) / denominator);
  }
  return x;
}

// Rest-to-rest time along a path of joints 0 and 1 on [0, length] by the forward and
// backward integration of the extreme accelerations in s, clamped to the maximum velocity
// curve: no TOPP-RA, no arc length, no controllable sets.
double BruteForceDuration(const PathDerivatives& f, double length, int steps, const Limits& v,
                          const Limits& a) {
  const double ds = length / steps;
  std::vector<double> forward(steps + 1), backward(steps + 1), curve(steps + 1);
  for (int i = 0; i <= steps; ++i) curve[i] = MaximumVelocityCurve(f, i * ds, v, a);
  forward[0] = 0;
  for (int i = 0; i < steps; ++i) {
    double low, high;
    AdmissibleAcceleration(f, i * ds, forward[i], a, &low, &high);
    forward[i + 1] = std::clamp(forward[i] + 2 * ds * high, 0.0, curve[i + 1]);
  }
  backward[steps] = 0;
  for (int i = steps; i > 0; --i) {
    double low, high;
    AdmissibleAcceleration(f, i * ds, backward[i], a, &low, &high);
    backward[i - 1] = std::clamp(backward[i] - 2 * ds * low, 0.0, curve[i - 1]);
  }
  double time = 0;
  for (int i = 0; i < steps; ++i) {
    const double x0 = std::min(forward[i], backward[i]);
    const double x1 = std::min(forward[i + 1], backward[i + 1]);
    time += 2 * ds / (std::sqrt(x0) + std::sqrt(x1));
  }
  return time;
}

TEST(TimeOptimalReferenceTest, CircleProfileHoldsTheLimitsBetweenGridPointsAndIsTight) {
  const Limits v = {0.8, 1.2, kInf, kInf, kInf, kInf};
  const Limits a = {1.0, 0.6, kInf, kInf, kInf, kInf};
  const double turn = 2 * std::numbers::pi;
  const std::vector<double> grid = UniformGrid(0, turn, 20000);
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(SamplePath(grid, Circle), v, a);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->feasible);
  const std::vector<double>& sdot = r->sdot;
  ASSERT_EQ(sdot.size(), grid.size());

  // The profile as the discretization defines it: x = ṡ² linear on each interval, so
  // ṡ·dṡ/ds = u = (x_i+1 − x_i) / 2Δ there; q̇ = dq·ṡ, q̈ = ddq·ṡ² + dq·u, evaluated with the
  // exact derivatives at 8 points inside every interval and at the grid points.
  double duration = 0;
  int active = 0;
  double worst_velocity = 0, worst_acceleration = 0;
  for (size_t i = 0; i + 1 < grid.size(); ++i) {
    const double delta = grid[i + 1] - grid[i];
    const double x0 = sdot[i] * sdot[i], x1 = sdot[i + 1] * sdot[i + 1];
    const double u = (x1 - x0) / (2 * delta);
    duration += 2 * delta / (sdot[i] + sdot[i + 1]);
    bool binds = false;
    for (int k = 0; k < 8; ++k) {
      const double theta = k / 8.0;
      const double s = grid[i] + theta * delta, x = x0 + theta * (x1 - x0);
      Joints dq, ddq;
      Circle(s, &dq, &ddq);
      for (int j = 0; j < 2; ++j) {
        const double qd = std::abs(dq[j]) * std::sqrt(x) / v[j];
        const double qdd = std::abs(ddq[j] * x + dq[j] * u) / a[j];
        worst_velocity = std::max(worst_velocity, qd);
        worst_acceleration = std::max(worst_acceleration, qdd);
        if (k == 0 && (qd > 0.99 || qdd > 0.99)) binds = true;
      }
    }
    active += binds;
  }
  EXPECT_LE(worst_velocity, 1.01);
  EXPECT_LE(worst_acceleration, 1.01);
  // The profile integrates to the duration reported.
  EXPECT_NEAR(duration, r->duration, 1e-6 * duration);  // chords, not arcs, inside
  // Time-optimal: a limit binds at every grid point but a few where the profile switches
  // from accelerating to braking.
  EXPECT_GE(active, static_cast<int>(grid.size()) - 1 - 40);
  // The optimum, by an independent method on a dense grid: the classic forward and backward
  // integration of the fastest acceleration and braking in s (Euler steps, 200,000 of them)
  // below the maximum velocity curve, with the exact derivatives. It bounds every feasible
  // profile from above, so its time is a lower bound of the optimum, and equal to it when
  // the profile is feasible, as it is here.
  EXPECT_NEAR(r->duration, BruteForceDuration(Circle, turn, 200000, v, a), 1e-3 * r->duration);
  // The same circle in another parameter, τ ∈ [0, 1] with s = 2π·(10τ³ − 15τ⁴ + 6τ⁵), so
  // that dq/dτ = d²q/dτ² = 0 at both ends: the same duration.
  auto reparameterized = [&](double tau, Joints* dq, Joints* ddq) {
    const double s = turn * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
    const double ds = turn * (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4));
    const double dds = turn * (60 * tau - 180 * tau * tau + 120 * std::pow(tau, 3));
    Joints q1, q2;
    Circle(s, &q1, &q2);
    *dq = q1 * ds;
    *ddq = q2 * ds * ds + q1 * dds;
  };
  absl::StatusOr<ReferenceResult> by_tau =
      TimeOptimalDuration(SamplePath(UniformGrid(0, 1, 20000), reparameterized), v, a);
  ASSERT_TRUE(by_tau.ok()) << by_tau.status();
  EXPECT_NEAR(by_tau->duration, r->duration, 1e-3 * r->duration);
  // Converged: a grid 8 times coarser gives the same duration within 0.5%.
  absl::StatusOr<ReferenceResult> coarse =
      TimeOptimalDuration(SamplePath(UniformGrid(0, turn, 2500), Circle), v, a);
  ASSERT_TRUE(coarse.ok());
  EXPECT_NEAR(coarse->duration, r->duration, 0.005 * r->duration);
}

// A joint-space reversal inside the path: q1 = s² for s ∈ [−1, 1] goes 1 → 0 → 1, with
// dq = 0 and ddq ≠ 0 at s = 0. The robot must stop there to turn: the time is that of two
// rest-to-rest strokes of length 1.
void Reversal(double s, Joints* dq, Joints* ddq) {
  dq->setZero();
  ddq->setZero();
  (*dq)[0] = 2 * s;
  (*ddq)[0] = 2;
}

TEST(TimeOptimalReferenceTest, ReversalInsideThePathCostsTwoStrokes) {
  const Limits v = {3.0, 1, 1, 1, 1, 1}, a = {2.0, 1, 1, 1, 1, 1};
  absl::StatusOr<ReferenceResult> r =
      TimeOptimalDuration(SamplePath(UniformGrid(-1, 1, 4001), Reversal), v, a);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->feasible);
  const double expected = 2 * BangBangTime(1.0, 3.0, 2.0);
  EXPECT_NEAR(r->duration, expected, 0.005 * expected);
  // It stops at the turn: the grid points either side of s = 0 are at s = ∓0.00025.
  double peak = 0;
  for (size_t i = 0; i < r->sdot.size(); ++i) {
    peak = std::max(peak, std::abs(2 * (-1 + 2.0 * i / 4001)) * r->sdot[i]);
  }
  EXPECT_NEAR(peak, std::sqrt(2.0), 0.01);  // √(a·L) at the middle of each stroke
  EXPECT_LT(2 * 0.00025 * r->sdot[2000], 0.01 * peak);
  EXPECT_LT(2 * 0.00025 * r->sdot[2001], 0.01 * peak);
}

// A trajectory that holds the limits, sampled: a straight joint-space line traversed with
// the quintic smoothstep σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (at rest, zero acceleration at both
// ends, jerk bounded), at `period`. The tip speed is `tip_per_length` times the speed along
// the line.
std::vector<core::JointSample> SmoothstepSamples(double L, double T, double period,
                                                 double tip_per_length) {
  std::vector<core::JointSample> samples;
  const int n = static_cast<int>(std::ceil(T / period));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(i * period, T), tau = t / T;
    const double ds = L / T * (30 * tau * tau - 60 * tau * tau * tau + 30 * std::pow(tau, 4));
    const double dds = L / (T * T) * (60 * tau - 180 * tau * tau + 120 * tau * tau * tau);
    core::JointSample sample;
    sample.t = t;
    sample.joints.v = kDirection * ds;
    sample.joints.a = kDirection * dds;
    sample.feed = tip_per_length * std::abs(ds);
    samples.push_back(sample);
    if (t == T) break;
  }
  return samples;
}

// The same line traversed time-optimally (bang-bang along it, at `period`).
std::vector<core::JointSample> BangBangSamples(double L, double period) {
  const double v = kLineSpeed, a = kLineAcceleration;
  const double ramp = std::min(v / a, std::sqrt(L / a)), peak = a * ramp;
  const double cruise = (L - a * ramp * ramp) / peak, T = 2 * ramp + cruise;
  std::vector<core::JointSample> samples;
  const int n = static_cast<int>(std::ceil(T / period));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(i * period, T);
    const double ds = t < ramp ? a * t : t < ramp + cruise ? peak : a * (T - t);
    const double dds = t < ramp ? a : t < ramp + cruise ? 0 : -a;
    core::JointSample sample;
    sample.t = t;
    sample.joints.v = kDirection * ds;
    sample.joints.a = kDirection * dds;
    samples.push_back(sample);
    if (t == T) break;
  }
  return samples;
}

TEST(TimeOptimalReferenceTest, SampledTrajectoryIsBoundedByItsReference) {
  for (double L : {0.2, 3.0}) {
    const double expected = BangBangTime(L, kLineSpeed, kLineAcceleration);
    // A smooth trajectory at rest at both ends (dq/ds = 0 there with s = t): the reference
    // is the bang-bang time of its line, whatever the parameterization, and shorter than the
    // trajectory. The smoothstep's peak speed is 1.875 L/T and its peak acceleration
    // 5.774 L/T²: T is chosen so that the binding joint reaches 0.999 of one of its limits.
    const double T = std::max(1.875 * L / kLineSpeed, std::sqrt(5.7735 * L / kLineAcceleration));
    std::vector<core::JointSample> samples = SmoothstepSamples(L, T / 0.999, 0.004, 0.0);
    absl::StatusOr<std::vector<PathPoint>> path = PathFromSamples(samples, {});
    ASSERT_TRUE(path.ok()) << path.status();
    ASSERT_EQ(path->size(), samples.size());
    absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(*path, kVelocity, kAcceleration);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_NEAR(r->duration, expected, 1e-4 * expected) << "L = " << L;
    EXPECT_LT(r->duration, samples.back().t);
    // A trajectory that is itself time-optimal: its reference is its own duration.
    samples = BangBangSamples(L, 0.004);
    ASSERT_NEAR(samples.back().t, expected, 1e-12);
    path = PathFromSamples(samples, {});
    ASSERT_TRUE(path.ok()) << path.status();
    r = TimeOptimalDuration(*path, kVelocity, kAcceleration);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_NEAR(r->duration, expected, 1e-4 * expected) << "L = " << L;
    // ds/dt = 1 (the trajectory's own pace) on the cruise.
    EXPECT_NEAR(r->sdot[samples.size() / 2], 1.0, 1e-6) << "L = " << L;
  }
}

TEST(TimeOptimalReferenceTest, FeedCapOfSamplesBoundsTheTipSpeed) {
  // Tip speed = 0.2 m/s per unit of speed along the line; a 0.1 m/s feed caps the speed
  // along the line at 0.5, below the joints' 1.25.
  const double L = 3.0, tip_per_length = 0.2, feed = 0.1;
  const double T = 1.875 * L / 0.4;  // peak speed 0.4 along the line: under every limit
  std::vector<core::JointSample> samples = SmoothstepSamples(L, T, 0.004, tip_per_length);
  const std::vector<double> feed_cap(samples.size(), feed);
  absl::StatusOr<std::vector<PathPoint>> path = PathFromSamples(samples, feed_cap);
  ASSERT_TRUE(path.ok()) << path.status();
  EXPECT_EQ(path->front().max_sdot, kInf);  // feed = 0 at rest: no cap there
  const size_t mid = samples.size() / 2;
  EXPECT_NEAR((*path)[mid].max_sdot, feed / samples[mid].feed, 1e-12);
  EXPECT_NEAR(samples[mid].feed, tip_per_length * 1.875 * L / T, 1e-6);
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(*path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok()) << r.status();
  const double cap = feed / tip_per_length;
  const double expected = L / cap + cap / kLineAcceleration;
  EXPECT_NEAR(r->duration, expected, 0.005 * expected);
  EXPECT_LE(r->duration, samples.back().t);
}

// Random smooth paths q_j(s) = Σ_k c_jk sin(ω_k s + φ_jk) on [0, 1].
struct RandomPath {
  std::array<std::array<double, 3>, core::kDof> c, phi;
  std::array<double, 3> omega;
  void operator()(double s, Joints* dq, Joints* ddq) const {
    for (int j = 0; j < core::kDof; ++j) {
      (*dq)[j] = (*ddq)[j] = 0;
      for (int k = 0; k < 3; ++k) {
        (*dq)[j] += c[j][k] * omega[k] * std::cos(omega[k] * s + phi[j][k]);
        (*ddq)[j] -= c[j][k] * omega[k] * omega[k] * std::sin(omega[k] * s + phi[j][k]);
      }
    }
  }
};

TEST(TimeOptimalReferenceTest, LargerLimitNeverLengthensTheDuration) {
  std::mt19937 rng(20260101);
  std::uniform_real_distribution<double> unit(0, 1);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    RandomPath f;
    for (int k = 0; k < 3; ++k) f.omega[k] = 1 + 9 * unit(rng);
    for (int j = 0; j < core::kDof; ++j) {
      for (int k = 0; k < 3; ++k) {
        f.c[j][k] = 0.5 * (unit(rng) - 0.5);
        f.phi[j][k] = 2 * std::numbers::pi * unit(rng);
      }
    }
    Limits v, a;
    for (int j = 0; j < core::kDof; ++j) {
      v[j] = 0.5 + 2 * unit(rng);
      a[j] = 1 + 10 * unit(rng);
    }
    std::vector<PathPoint> path = SamplePath(UniformGrid(0, 1, 500 + trial * 37), f);
    const double cap = 1 + 3 * unit(rng);
    for (PathPoint& p : path) p.max_sdot = cap;
    absl::StatusOr<ReferenceResult> base = TimeOptimalDuration(path, v, a);
    ASSERT_TRUE(base.ok()) << base.status();
    ASSERT_TRUE(base->feasible);
    // Raise one limit of one kind by 1-3×, or all of them, or the cap.
    const int joint = static_cast<int>(rng() % core::kDof);
    const double factor = 1 + 2 * unit(rng);
    for (int kind = 0; kind < 4; ++kind) {
      Limits v2 = v, a2 = a;
      std::vector<PathPoint> path2 = path;
      if (kind == 0) v2[joint] *= factor;
      if (kind == 1) a2[joint] *= factor;
      if (kind == 2) {
        for (int j = 0; j < core::kDof; ++j) v2[j] *= factor, a2[j] *= factor;
      }
      if (kind == 3) {
        for (PathPoint& p : path2) p.max_sdot = cap * factor;
      }
      absl::StatusOr<ReferenceResult> raised = TimeOptimalDuration(path2, v2, a2);
      ASSERT_TRUE(raised.ok());
      EXPECT_LE(raised->duration, base->duration * (1 + 1e-12))
          << "trial " << trial << " kind " << kind << " joint " << joint << " ×" << factor;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 240);
}

TEST(TimeOptimalReferenceTest, ZeroCapInsideThePathIsInfeasible) {
  std::vector<PathPoint> path = SamplePath(UniformGrid(0, 1, 100), Line);
  path[50].max_sdot = 0;
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->feasible);
  EXPECT_EQ(r->duration, kInf);
  EXPECT_EQ(r->sdot[50], 0.0);
  // dq = 0 with ddq ≠ 0 and a zero cap, as the brief's example: no ṡ > 0 there either.
  path = SamplePath(UniformGrid(-1, 1, 100), Reversal);
  path[50].max_sdot = 0;
  ASSERT_EQ(path[50].dq[0], 0.0);
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->feasible);
  // A zero cap at an end where the path must be at rest anyway changes nothing.
  path = SamplePath(UniformGrid(0, 1, 100), Line);
  const double free_duration = TimeOptimalDuration(path, kVelocity, kAcceleration)->duration;
  path.front().max_sdot = path.back().max_sdot = 0;
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->feasible);
  EXPECT_DOUBLE_EQ(r->duration, free_duration);
}

TEST(TimeOptimalReferenceTest, StandingStillCostsNoTime) {
  // The path stands still on its middle third (dq = ddq = 0): no limit bounds ṡ there, and
  // the line goes on after it in the same direction, so the motion is one stroke of length 2.
  // (dq jumps at s = 1 and 2 here; a sampled dwell comes to rest smoothly instead.)
  std::vector<PathPoint> path =
      SamplePath(UniformGrid(0, 3, 3000), [](double s, Joints* dq, Joints* ddq) {
        Line(s, dq, ddq);
        if (s > 1 && s < 2) dq->setZero();
      });
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_TRUE(r.ok()) << r.status();
  const double expected = BangBangTime(2.0, kLineSpeed, kLineAcceleration);
  EXPECT_NEAR(r->duration, expected, 0.005 * expected);
  EXPECT_EQ(r->sdot[1500], kInf);  // passing at speed where dq = 0: ds/dt = ∞
}

TEST(TimeOptimalReferenceTest, AllocatesNothingPerGridPoint) {
  // The same number of allocations (the result's and the scratch arrays) for 1,000 and for
  // 100,000 grid points, and for their samples.
  long counts[2], sample_counts[2];
  for (int size : {0, 1}) {
    const int points = size == 0 ? 1000 : 100000;
    const std::vector<PathPoint> path = SamplePath(UniformGrid(0, 1, points), Circle);
    const long before = cellpath_allocation::allocations.load();
    absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
    counts[size] = cellpath_allocation::allocations.load() - before;
    ASSERT_TRUE(r.ok());
    const std::vector<core::JointSample> samples = SmoothstepSamples(1, points * 0.004, 0.004, 0);
    const long sample_before = cellpath_allocation::allocations.load();
    absl::StatusOr<std::vector<PathPoint>> p = PathFromSamples(samples, {});
    sample_counts[size] = cellpath_allocation::allocations.load() - sample_before;
    ASSERT_TRUE(p.ok());
  }
  EXPECT_EQ(counts[0], counts[1]);
  EXPECT_LE(counts[1], 10);
  EXPECT_EQ(sample_counts[0], sample_counts[1]);
}

TEST(TimeOptimalReferenceTest, RefusesBadInputNamingTheField) {
  const std::vector<PathPoint> good = SamplePath(UniformGrid(0, 1, 10), Line);
  auto message = [](const absl::Status& status) { return std::string(status.message()); };
  std::vector<PathPoint> path = good;
  path[3].s = path[2].s;
  absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(message(r.status()).find("path[3].s must be greater than path[2].s"), std::string::npos)
      << r.status();
  path = good;
  path[4].ddq[5] = std::nan("");
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  EXPECT_NE(message(r.status()).find("path[4].ddq[5] must be finite"), std::string::npos)
      << r.status();
  path = good;
  path[7].max_sdot = -1;
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  EXPECT_NE(message(r.status()).find("path[7].max_sdot must be >= 0"), std::string::npos)
      << r.status();
  Limits v = kVelocity;
  v[2] = 0;
  r = TimeOptimalDuration(good, v, kAcceleration);
  EXPECT_NE(message(r.status()).find("max_velocity[2] must be > 0"), std::string::npos)
      << r.status();
  Limits a = kAcceleration;
  a[4] = std::nan("");
  r = TimeOptimalDuration(good, kVelocity, a);
  EXPECT_NE(message(r.status()).find("max_acceleration[4] must be > 0"), std::string::npos)
      << r.status();
  r = TimeOptimalDuration(std::span(good).first(2), kVelocity, kAcceleration);
  EXPECT_NE(message(r.status()).find("at least 3 points"), std::string::npos) << r.status();
  // q moves between path[4] and path[5] only: the Hermite chord Δ/2 (dq_i + dq_i+1) +
  // Δ²/12 (ddq_i − ddq_i+1) is 0 from path[3] and Δ·d to path[5].
  path = SamplePath(UniformGrid(0, 1, 10), [](double, Joints* dq, Joints* ddq) {
    dq->setZero();
    ddq->setZero();
  });
  path[4].dq = kDirection;
  path[4].ddq = 6 * kDirection / 0.1;
  r = TimeOptimalDuration(path, kVelocity, kAcceleration);
  EXPECT_NE(message(r.status()).find("single interval (path[4] to path[5])"), std::string::npos)
      << r.status();

  std::vector<core::JointSample> samples = SmoothstepSamples(1, 2, 0.1, 0.1);
  std::vector<double> cap(samples.size(), 0.1);
  absl::StatusOr<std::vector<PathPoint>> p =
      PathFromSamples(samples, std::span(cap).first(cap.size() - 1));
  ASSERT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(message(p.status()).find("feed_cap must hold one value per sample"), std::string::npos)
      << p.status();
  cap[6] = -0.1;
  p = PathFromSamples(samples, cap);
  EXPECT_NE(message(p.status()).find("feed_cap[6] must be >= 0"), std::string::npos) << p.status();
  samples[5].t = samples[4].t;
  p = PathFromSamples(samples, {});
  EXPECT_NE(message(p.status()).find("samples[5].t must be greater than samples[4].t"),
            std::string::npos)
      << p.status();
}

}  // namespace
}  // namespace cellpath::bench
