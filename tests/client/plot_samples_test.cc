// The plot's bounded selection of a streamed trajectory (client/plot_samples.h): whatever
// the length, it keeps a bounded number of samples, and among them every curve's extreme in
// each pixel column's worth of time, the first and last sample, the samples where
// validation flags turn on, and the whole of the blend that deviates most.

#include "client/plot_samples.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace cellpath::client {
namespace {

// A seeded random trajectory at 4 ms: joint curves with noise, blends every 200 samples
// lasting 20, one of them deviating most; flags turning on now and then.
struct Stream {
  std::mt19937 random{1234};
  std::normal_distribution<double> noise{0, 1};
  int blend_with_worst = 0;

  PlotSample At(std::size_t i, std::size_t n) {
    PlotSample s;
    s.t_s = 0.004 * static_cast<double>(i);
    for (int j = 0; j < kPlotJoints; ++j) {
      s.joint_positions_deg[j] = 30 * std::sin(0.001 * static_cast<double>(i) * (j + 1));
      s.joint_velocities_deg_per_s[j] = 5 * noise(random);
      s.joint_accelerations_deg_per_s2[j] = 50 * noise(random);
    }
    s.x_mm = 500 + 100 * std::sin(1e-4 * static_cast<double>(i));
    s.y_mm = 100 * std::cos(3e-4 * static_cast<double>(i));
    s.z_mm = 700;
    s.feed_mm_per_s = 50 + noise(random);
    s.programmed_feed_mm_per_s = 50;
    s.in_blend = i % 200 >= 180;
    s.deviation_mm = s.in_blend ? 0.01 * std::abs(noise(random)) : 0.0;
    if (s.in_blend && i / 200 == n / 400) {
      s.deviation_mm = 0.5 + 0.01 * static_cast<double>(i % 200);  // the worst blend
      blend_with_worst = static_cast<int>(i / 200);
    }
    s.move = static_cast<int>(i / 200);
    return s;
  }
};

double Curve(const PlotSample& s, int c) {
  if (c < kPlotJoints) return s.joint_positions_deg[c];
  if (c < 2 * kPlotJoints) return s.joint_velocities_deg_per_s[c - kPlotJoints];
  if (c < 3 * kPlotJoints) return s.joint_accelerations_deg_per_s2[c - 2 * kPlotJoints];
  return c == 3 * kPlotJoints ? s.feed_mm_per_s : s.deviation_mm;
}
constexpr int kCurves = 3 * kPlotJoints + 2;

TEST(PlotSampleReducerTest, KeepsABoundedSelectionWithEveryColumnsExtremes) {
  constexpr std::size_t n = 1'500'000;  // 100 min at 4 ms
  constexpr int kColumns = 860;         // the plot's time panels (client/plot.cc)
  Stream stream;
  PlotSampleReducer reducer;
  const double duration = 0.004 * static_cast<double>(n - 1);
  // Per column and curve, the extremes of all samples.
  std::vector<double> lo(kColumns * kCurves, INFINITY), hi(kColumns * kCurves, -INFINITY);
  std::vector<double> flagged;  // times where a flag turns on
  std::size_t most_kept = 0, most_bytes = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const PlotSample s = stream.At(i, n);
    const std::uint32_t flags = (i % 100'003 < 50) ? (1u << 6) : 0;  // collision spans
    if (flags != 0 && i % 100'003 == 0) flagged.push_back(s.t_s);
    reducer.Add(s, flags);
    const int column = std::min(kColumns - 1, static_cast<int>(s.t_s / duration * kColumns));
    for (int c = 0; c < kCurves; ++c) {
      lo[column * kCurves + c] = std::min(lo[column * kCurves + c], Curve(s, c));
      hi[column * kCurves + c] = std::max(hi[column * kCurves + c], Curve(s, c));
    }
    if (i % 10'000 == 0) {
      most_kept = std::max(most_kept, reducer.kept());
      most_bytes = std::max(most_bytes, reducer.memory_bytes());
    }
  }
  EXPECT_EQ(reducer.seen(), n);
  const std::vector<PlotSample> kept = reducer.Finish();
  most_kept = std::max(most_kept, kept.size());
  // Bounded: far fewer than the samples (the bound of plot_samples.h, about 60 MB at most).
  EXPECT_LT(most_kept, 300'000u);
  EXPECT_LT(kept.size(), n / 5);
  // Noisy curves are the worst case (each curve's extremes in different samples): still
  // well within the bound plot_samples.h states (30 MB here).
  EXPECT_LT(most_bytes, std::size_t{40} << 20) << most_bytes;
  std::printf("kept at most %zu samples, %.1f MB\n", most_kept, most_bytes / 1048576.0);
  ASSERT_TRUE(
      std::is_sorted(kept.begin(), kept.end(),
                     [](const PlotSample& a, const PlotSample& b) { return a.t_s < b.t_s; }));
  EXPECT_EQ(kept.front().t_s, 0.0);
  EXPECT_DOUBLE_EQ(kept.back().t_s, duration);
  // Every column's extremes are kept, up to the columns a time bucket straddles (at least
  // 2048 buckets over the trajectory, 860 columns): there the bucket's extreme may lie in the
  // neighbour column, which then shows the higher peak. So each column's extreme is shown in
  // it or in a neighbour (at most one pixel off), and most are exact.
  std::vector<double> klo(kColumns * kCurves, INFINITY), khi(kColumns * kCurves, -INFINITY);
  for (const PlotSample& s : kept) {
    const int column = std::min(kColumns - 1, static_cast<int>(s.t_s / duration * kColumns));
    for (int c = 0; c < kCurves; ++c) {
      klo[column * kCurves + c] = std::min(klo[column * kCurves + c], Curve(s, c));
      khi[column * kCurves + c] = std::max(khi[column * kCurves + c], Curve(s, c));
    }
  }
  int exact = 0, total = 0;
  for (int column = 0; column < kColumns; ++column) {
    for (int c = 0; c < kCurves; ++c) {
      const std::size_t k = static_cast<std::size_t>(column * kCurves + c);
      total += 2;
      exact += (klo[k] == lo[k]) + (khi[k] == hi[k]);
      double near_lo = klo[k], near_hi = khi[k];
      for (int other : {column - 1, column + 1}) {
        if (other < 0 || other >= kColumns) continue;
        near_lo = std::min(near_lo, klo[static_cast<std::size_t>(other * kCurves + c)]);
        near_hi = std::max(near_hi, khi[static_cast<std::size_t>(other * kCurves + c)]);
      }
      EXPECT_LE(near_lo, lo[k]) << "column " << column << " curve " << c;
      EXPECT_GE(near_hi, hi[k]) << "column " << column << " curve " << c;
    }
  }
  EXPECT_GT(exact, total * 85 / 100) << exact << " of " << total;
  // The global extremes of every curve are exact.
  for (int c = 0; c < kCurves; ++c) {
    double all_lo = INFINITY, all_hi = -INFINITY, kept_lo = INFINITY, kept_hi = -INFINITY;
    for (int column = 0; column < kColumns; ++column) {
      all_lo = std::min(all_lo, lo[column * kCurves + c]);
      all_hi = std::max(all_hi, hi[column * kCurves + c]);
      kept_lo = std::min(kept_lo, klo[column * kCurves + c]);
      kept_hi = std::max(kept_hi, khi[column * kCurves + c]);
    }
    EXPECT_EQ(kept_lo, all_lo) << "curve " << c;
    EXPECT_EQ(kept_hi, all_hi) << "curve " << c;
  }
  // The worst blend whole (20 samples), for the zoom on it.
  int in_worst = 0;
  for (const PlotSample& s : kept) in_worst += s.in_blend && s.move == stream.blend_with_worst;
  EXPECT_EQ(in_worst, 20);
  // Where each event starts (a flag turns on), its sample is kept for its marker.
  for (double t : flagged) {
    EXPECT_TRUE(
        std::any_of(kept.begin(), kept.end(), [t](const PlotSample& s) { return s.t_s == t; }))
        << "t = " << t;
  }
}

TEST(PlotSampleReducerTest, AShortTrajectoryIsKeptWhole) {
  Stream stream;
  PlotSampleReducer reducer;
  for (std::size_t i = 0; i < 2000; ++i) reducer.Add(stream.At(i, 2000), 0);
  const std::vector<PlotSample> kept = reducer.Finish();
  EXPECT_EQ(kept.size(), 2000u);
}

}  // namespace
}  // namespace cellpath::client
