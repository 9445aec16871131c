// The feed schedule on its own: random limit curves, checked densely against their bounds
// (between samples too, since the warp is analytic and evaluated at 0.1 ms), planned whole
// and stretch by stretch (bit for bit the same), slowing down only near a dip.

#include "core/motion/feed_schedule.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace cellpath::core {
namespace {

struct Curve {
  std::vector<FeedLimit> limits;
  double at_cap(double x) const { return Find(x).cap; }
  const FeedLimit& Find(double x) const {
    for (const FeedLimit& l : limits) {
      if (x < l.x_end) return l;
    }
    return limits.back();
  }
};

Curve RandomCurve(std::mt19937* rng, int cells) {
  std::uniform_real_distribution<double> width(0.0005, 0.02), u(0, 1);
  Curve c;
  double x = 0;
  for (int i = 0; i < cells; ++i) {
    FeedLimit l;
    x += width(*rng);
    l.x_end = x;
    l.cap = u(*rng) < 0.15 ? 0.05 + 0.9 * u(*rng) : 1.0;
    l.acceleration = 2 + 60 * u(*rng);
    l.jerk = 50 + 3000 * u(*rng);
    l.binding = l.cap < 1 ? FeedBinding::kJerk : FeedBinding::kNone;
    l.joint = l.cap < 1 ? 3 : -1;
    c.limits.push_back(l);
  }
  return c;
}

// Max ratio of |ẋ|, |ẍ|, |x⃛| to the bounds at x over a dense evaluation.
void ExpectWithin(const FeedSchedule& s, const Curve& c) {
  const double T = s.duration();
  ASSERT_TRUE(std::isfinite(T));
  double previous = 0;
  for (double t = 0; t <= T + 1e-4; t += 1e-4) {
    double x, v, a, j;
    s.Evaluate(t, &x, &v, &a, &j);
    ASSERT_GE(x, previous - 1e-12) << t;
    previous = x;
    const FeedLimit& l = c.Find(x);
    const double A = std::min(l.acceleration, 0.5 * l.jerk * s.window());
    EXPECT_LE(v, l.cap * (1 + 1e-9) + 1e-12) << "t " << t << " x " << x;
    EXPECT_LE(std::abs(a), A * (1 + 1e-9) + 1e-9) << "t " << t << " x " << x;
    EXPECT_LE(std::abs(j), l.jerk * (1 + 1e-9) + 1e-9) << "t " << t << " x " << x;
    if (::testing::Test::HasFailure()) return;
  }
  double x, v, a;
  s.Evaluate(0, &x, &v, &a);
  EXPECT_EQ(x, 0);
  EXPECT_EQ(v, 0);
  EXPECT_EQ(a, 0);
  s.Evaluate(T, &x, &v, &a);
  EXPECT_NEAR(x, c.limits.back().x_end, 1e-9);
  EXPECT_NEAR(v, 0, 1e-12);
  EXPECT_NEAR(a, 0, 1e-9);
}

TEST(FeedScheduleTest, RandomLimitCurvesHoldEverywhereBetweenSamples) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 12; ++trial) {
    SCOPED_TRACE(trial);
    const Curve c = RandomCurve(&rng, 150);
    FeedSchedule s(0.05);
    for (const FeedLimit& l : c.limits) s.Append(l);
    s.Plan(true);
    ExpectWithin(s, c);
    if (HasFailure()) return;
  }
}

TEST(FeedScheduleTest, StretchByStretchIsTheWholePlanBitForBit) {
  std::mt19937 rng(5);
  const Curve c = RandomCurve(&rng, 2000);
  FeedSchedule whole(0.05), parts(0.05);
  for (const FeedLimit& l : c.limits) whole.Append(l);
  whole.Plan(true);
  std::vector<double> times;
  for (double t = 0; t < whole.duration(); t += 0.0137) times.push_back(t);
  size_t next = 0, appended = 0;
  int commits = 0;
  while (next < times.size()) {
    if (times[next] < parts.covered()) {
      double x1, v1, a1, j1, x2, v2, a2, j2;
      whole.Evaluate(times[next], &x1, &v1, &a1, &j1);
      parts.Evaluate(times[next], &x2, &v2, &a2, &j2);
      ASSERT_EQ(x1, x2) << times[next];
      ASSERT_EQ(v1, v2);
      ASSERT_EQ(a1, a2);
      ASSERT_EQ(j1, j2);
      parts.Release(times[next]);
      ++next;
      continue;
    }
    const size_t chunk = std::min<size_t>(37, c.limits.size() - appended);
    for (size_t k = 0; k < chunk; ++k) parts.Append(c.limits[appended++]);
    parts.Plan(appended == c.limits.size());
    ++commits;
  }
  EXPECT_GT(commits, 20);
  EXPECT_EQ(whole.duration(), parts.duration());
}

TEST(FeedScheduleTest, ADipSlowsOnlyItsNeighbourhoodAndIsReportedOnce) {
  FeedSchedule s(0.05);
  const int cells = 400;  // 4 s of nominal time
  for (int i = 0; i < cells; ++i) {
    FeedLimit l;
    l.x_end = 0.01 * (i + 1);
    l.acceleration = 20;
    l.jerk = 2000;
    if (i == 200) {
      l.cap = 0.25;
      l.binding = FeedBinding::kAcceleration;
      l.joint = 2;
    }
    s.Append(l);
  }
  s.Plan(true);
  std::vector<FeedSlowdown> slowdowns;
  s.TakeSlowdowns(&slowdowns);
  ASSERT_EQ(slowdowns.size(), 1u);
  const FeedSlowdown& d = slowdowns[0];
  EXPECT_EQ(d.binding, FeedBinding::kAcceleration);
  EXPECT_EQ(d.joint, 2);
  EXPECT_NEAR(d.min_speed, 0.25, 1e-9);
  EXPECT_GT(d.time_lost, 0);
  // The feed is back to programmed within a second of nominal time of the dip.
  EXPECT_GT(d.x_begin, 1.0);
  EXPECT_LT(d.x_end, 3.0);
  // Besides the dip, only the start and stop ramps lose time: 1/(2A) each at A = 20, and
  // at most a stretch each where the ramp meets the cap.
  EXPECT_LE(s.time_lost() - d.time_lost, 2 * 1.0 / (2 * 20.0) + 2 * 0.01);
  EXPECT_NEAR(s.duration(), 4.0 + s.time_lost() + s.window(), 1e-9);
}

}  // namespace
}  // namespace cellpath::core
