// The tolerance property on dense stretches (issue 11): on random CAM-like dense paths
// (chords of 0.05–1 mm, curvature that changes, rounding noise, a tool axis that wobbles),
// with random tolerances and feeds, the default plan joins chords and blends corners; by
// forward kinematics of the sampled joints, every tip stays within the tolerance of the
// ORIGINAL polyline (not the joined one) and every tool axis within the angular tolerance of
// the original moves' axis arcs. Measured here independently of the planner's own bounds.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/motion/dense_stretch.h"
#include "core/motion/sampler.h"
#include "paper_cell.h"

namespace cellpath::core {
namespace {

using testing::kDeg;
using testing::PaperCell;
using testing::PaperWaypoint;

double DistanceToSegment(const Vector3& p, const Vector3& a, const Vector3& b) {
  const Vector3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double u = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + u * ab)).norm();
}

// Angle from unit vector o to the shorter great-circle arc from o1 to o2.
double AngleToArc(const Vector3& o, const Vector3& o1, const Vector3& o2) {
  const double end = std::min(std::acos(std::clamp(o.dot(o1), -1.0, 1.0)),
                              std::acos(std::clamp(o.dot(o2), -1.0, 1.0)));
  Vector3 n = o1.cross(o2);
  if (n.norm() < 1e-12) return end;
  n.normalize();
  const Vector3 in_plane = o - o.dot(n) * n;
  if (in_plane.norm() < 1e-12) return end;
  const Vector3 p = in_plane.normalized();
  // p on the arc: between o1 and o2 seen about n.
  if (o1.cross(p).dot(n) >= 0 && p.cross(o2).dot(n) >= 0) {
    return std::min(end, std::asin(std::clamp(std::abs(o.dot(n)), 0.0, 1.0)));
  }
  return end;
}

// A dense path around the paper robot's Table 3 region: a curve whose curvature changes
// (a sum of sines and a triangle wave's sharp corners), chords of `chord` mm with ±20% jitter,
// positions rounded to `round_mm` (the post's digits), a tool axis wobbling by up to `wobble`
// degrees.
Toolpath RandomDensePath(std::mt19937* rng, int n, double chord, double round_mm, double wobble) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double a1 = 5 + 10 * u(*rng), a2 = 2 * u(*rng), k1 = 0.02 + 0.1 * u(*rng),
               k2 = 0.2 * u(*rng), dz = u(*rng) - 0.5;
  const double w1 = wobble * u(*rng), w2 = wobble * u(*rng), kw = 0.02 + 0.2 * u(*rng);
  const double period = chord * (10 + 40 * u(*rng)), kink = 2.0 * u(*rng);
  Toolpath t;
  t.source = "random_dense";
  double s = 0;
  for (int i = 0; i <= n; ++i) {
    const double x = 555 + s * 0.6;
    // Plus a triangle wave: sharp corners of a feature edge every `period` mm, dense chords
    // between them.
    const double phase = std::fmod(s / period, 1.0);
    const double y = 20 + a1 * std::sin(k1 * s) + a2 * std::sin(k2 * s + 1) +
                     kink * period * (phase < 0.5 ? phase : 1.0 - phase);
    const double z = 704 + dz * std::sin(0.05 * s);
    const auto r = [&](double v) { return std::round(v / round_mm) * round_mm; };
    t.waypoints.push_back(PaperWaypoint(r(x), r(y), r(z), 5 + w1 * std::sin(kw * s),
                                        -30 + w2 * std::cos(kw * s), 10, i + 1));
    s += chord * (0.8 + 0.4 * u(*rng));
  }
  return t;
}

TEST(DenseToleranceTest, RandomDensePathsStayWithinTheToleranceOfTheOriginalPolyline) {
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int joined_cases = 0;
  double worst_ratio = 0, worst_angle_ratio = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const double chord = 0.05 + 0.95 * u(rng) * u(rng);  // 0.05–1 mm, mostly short
    const double round_mm = u(rng) < 0.5 ? 1e-3 : 1e-4;
    const Toolpath toolpath = RandomDensePath(&rng, 300, chord, round_mm, 6.0);
    MotionOptions options = PaperCell().cell->motion;
    options.tolerance = std::exp(std::log(0.02e-3) + (std::log(1e-3) - std::log(0.02e-3)) * u(rng));
    options.angular_tolerance = (0.2 + 2.0 * u(rng)) * kDeg;
    options.feed = (20 + 180 * u(rng)) * 1e-3;
    SCOPED_TRACE(::testing::Message()
                 << "trial " << trial << " chord " << chord << " mm, tol "
                 << options.tolerance * 1e3 << " mm, angular " << options.angular_tolerance / kDeg
                 << " deg, feed " << options.feed * 1e3 << " mm/s");
    absl::StatusOr<MotionPlan> plan = PlanToolpath(PaperCell().context, toolpath, options);
    ASSERT_TRUE(plan.ok()) << plan.status();
    if (plan->waypoint_count < static_cast<int>(toolpath.waypoints.size()) * 3 / 4) {
      ++joined_cases;
    }
    for (const CornerBlend& b : plan->blends) EXPECT_TRUE(b.within_tolerance) << b.waypoint;
    absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, 0.5e-3);
    ASSERT_TRUE(samples.ok()) << samples.status();
    const auto& w = toolpath.waypoints;
    const int last = static_cast<int>(w.size()) - 1;
    double worst = 0, worst_angle = 0;
    for (const JointSample& s : *samples) {
      if (s.flags & kSampleUnreachable) continue;
      const Isometry3 X =
          PaperCell().cell->robot.ForwardKinematics(s.joints.q) * PaperCell().context.X_FT;
      const Vector3 p = X.translation(), o = X.linear().col(2);
      // The original moves around the sample's (a joined chord replaces at most 128).
      const int lo = std::max(1, s.source_index - 2 * kMaxJoined);
      const int hi = std::min(last, s.source_index + 2 * kMaxJoined);
      double d = std::numeric_limits<double>::infinity(), e = d;
      for (int k = lo; k <= hi; ++k) {
        d = std::min(d, DistanceToSegment(p, w[k - 1].p, w[k].p));
        e = std::min(e, AngleToArc(o, w[k - 1].R.col(2), w[k].R.col(2)));
      }
      worst = std::max(worst, d);
      worst_angle = std::max(worst_angle, e);
    }
    EXPECT_LE(worst, options.tolerance * (1 + 1e-6));
    EXPECT_LE(worst_angle, options.angular_tolerance * (1 + 1e-6));
    worst_ratio = std::max(worst_ratio, worst / options.tolerance);
    worst_angle_ratio = std::max(worst_angle_ratio, worst_angle / options.angular_tolerance);
  }
  // The property is not vacuous: chords were joined in several trials, and some corner used
  // a good part of its tolerance.
  EXPECT_GE(joined_cases, 3);
  EXPECT_GT(std::max(worst_ratio, worst_angle_ratio), 0.3);
  RecordProperty("worst_tolerance_ratio", std::to_string(worst_ratio));
  RecordProperty("worst_angular_tolerance_ratio", std::to_string(worst_angle_ratio));
}

}  // namespace
}  // namespace cellpath::core
