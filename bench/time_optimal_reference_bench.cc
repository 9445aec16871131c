// The time-optimal reference (bench/time_optimal_reference.h): its cost on long grids, and
// its figure for Table 3 of the paper as today's planner plans it on cells/paper.
//
//   build/bench/time_optimal_reference_bench --benchmark_counters_tabular=true

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include "bench/time_optimal_reference.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::bench {
namespace {

using core::Joints;

// A smooth six-joint path of `points` grid points: sums of three sines per joint (seeded),
// s from 0 to points·4 ms, as the samples of a trajectory of that length would be.
std::vector<PathPoint> RandomSmoothPath(int points) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  std::array<std::array<double, 3>, core::kDof> c, phi, omega;
  for (int j = 0; j < core::kDof; ++j) {
    for (int k = 0; k < 3; ++k) {
      c[j][k] = 0.5 * (unit(rng) - 0.5);
      phi[j][k] = 6.283 * unit(rng);
      omega[j][k] = 0.05 + 2 * unit(rng);
    }
  }
  std::vector<PathPoint> path(static_cast<size_t>(points));
  for (int i = 0; i < points; ++i) {
    PathPoint& p = path[static_cast<size_t>(i)];
    p.s = 0.004 * i;
    for (int j = 0; j < core::kDof; ++j) {
      for (int k = 0; k < 3; ++k) {
        const double angle = omega[j][k] * p.s + phi[j][k];
        p.dq[j] += c[j][k] * omega[j][k] * std::cos(angle);
        p.ddq[j] -= c[j][k] * omega[j][k] * omega[j][k] * std::sin(angle);
      }
    }
    p.max_sdot = 1.5 + std::sin(0.01 * i);
  }
  return path;
}

constexpr std::array<double, core::kDof> kVelocity = {2.0, 2.0, 2.5, 4.0, 4.0, 6.0};
constexpr std::array<double, core::kDof> kAcceleration = {5.0, 5.0, 6.0, 10.0, 10.0, 15.0};

void BM_TimeOptimalDuration(benchmark::State& state) {
  const std::vector<PathPoint> path = RandomSmoothPath(static_cast<int>(state.range(0)));
  double duration = 0;
  for (auto _ : state) {
    absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(path, kVelocity, kAcceleration);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    duration = r->duration;
    benchmark::DoNotOptimize(r->sdot.data());
  }
  state.counters["duration_s"] = duration;
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(path.size()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TimeOptimalDuration)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

// Table 3 at its own feeds and at 200 mm/s, planned and sampled by today's planner: the
// plan's cycle time, the reference on the same joint path with and without the programmed
// feed as the cap, and the ratio. One iteration is the reference with the feed cap.
void BM_Table3Reference(benchmark::State& state) {
  absl::StatusOr<core::Cell> cell =
      core::LoadCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
  absl::StatusOr<core::Toolpath> toolpath =
      core::ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!cell.ok() || !toolpath.ok()) {
    state.SkipWithError("cells/paper or table3.csv did not load");
    return;
  }
  const std::unique_ptr<core::IkSolver> ik_owner = core::MakeIkSolver(cell->robot);
  const core::IkSolver& ik = *ik_owner;
  const core::PlanContext context{&cell->robot, &ik, cell->tool.X_FT};
  core::MotionOptions options = cell->motion;
  if (toolpath->tolerance) options.tolerance = *toolpath->tolerance;
  if (toolpath->feed) options.feed = *toolpath->feed;
  if (state.range(0) > 0) options.feed_override = static_cast<double>(state.range(0)) * 1e-3;
  absl::StatusOr<core::MotionPlan> plan = core::PlanToolpath(context, *toolpath, options);
  if (!plan.ok()) {
    state.SkipWithError(std::string(plan.status().message()).c_str());
    return;
  }
  core::TrajectorySampler sampler(*plan, options.period);
  std::vector<core::JointSample> samples(sampler.size());
  for (core::JointSample& s : samples) sampler.Next(&s);
  std::vector<double> feed_cap(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) feed_cap[i] = plan->move(samples[i].move).feed;
  std::array<double, core::kDof> velocity, acceleration;
  for (int j = 0; j < core::kDof; ++j) {
    velocity[j] = cell->robot.joints()[j].limits.velocity;
    acceleration[j] = cell->robot.joints()[j].limits.acceleration;
  }
  absl::StatusOr<std::vector<PathPoint>> uncapped = PathFromSamples(samples, {});
  absl::StatusOr<std::vector<PathPoint>> capped = PathFromSamples(samples, feed_cap);
  if (!uncapped.ok() || !capped.ok()) {
    state.SkipWithError("PathFromSamples failed");
    return;
  }
  absl::StatusOr<ReferenceResult> joints_only =
      TimeOptimalDuration(*uncapped, velocity, acceleration);
  absl::StatusOr<ReferenceResult> with_feed;
  for (auto _ : state) {
    with_feed = TimeOptimalDuration(*capped, velocity, acceleration);
    benchmark::DoNotOptimize(with_feed);
  }
  if (!joints_only.ok() || !with_feed.ok()) {
    state.SkipWithError("TimeOptimalDuration failed");
    return;
  }
  state.counters["samples"] = static_cast<double>(samples.size());
  state.counters["plan_s"] = plan->duration();
  state.counters["reference_s"] = with_feed->duration;
  state.counters["ratio"] = plan->duration() / with_feed->duration;
  state.counters["joints_only_s"] = joints_only->duration;
}
// 0: the feeds of table3.csv; else the feed in mm/s.
BENCHMARK(BM_Table3Reference)->Arg(0)->Arg(200)->Arg(400)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cellpath::bench
