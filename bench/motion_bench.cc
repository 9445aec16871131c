// Planning + sampling + IK + joint velocities and accelerations, end to end, on the paper
// cell: Table 3 and a generated 10,000-move path. Reports samples per second (one core).
//
//   build/bench/motion_bench --benchmark_counters_tabular=true

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include <benchmark/benchmark.h>
#include "bench/dense_path.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Fixture {
  std::unique_ptr<Cell> cell;
  std::unique_ptr<IkSolver> ik;
  PlanContext context;
  Fixture() {
    absl::StatusOr<Cell> c = LoadCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
    if (!c.ok()) return;
    cell = std::make_unique<Cell>(std::move(*c));
    ik = MakeIkSolver(cell->robot);
    context = {&cell->robot, ik.get(), cell->tool.X_FT};
  }
};

const Fixture& GetFixture() {
  static const Fixture* f = new Fixture;
  return *f;
}

// The dense zig-zag of bench/dense_path.h: `moves` chords of `chord_mm` at `feed_mm_per_s`.
Toolpath DensePath(int moves, double chord_mm, double feed_mm_per_s) {
  Toolpath t;
  t.source = "dense";
  for (int i = 0; i <= moves; ++i) {
    const bench::DensePose pose = bench::DensePathPose(i, moves, chord_mm);
    Waypoint w;
    w.p = Vector3(pose.x_mm, pose.y_mm, pose.z_mm) * 1e-3;
    w.R =
        RotationFromPaperAngles(pose.alpha_deg * kDeg, pose.beta_deg * kDeg, pose.gamma_deg * kDeg);
    w.source_line = i + 1;
    t.waypoints.push_back(w);
  }
  t.feed = feed_mm_per_s * 1e-3;
  t.tolerance = 0.05e-3;
  return t;
}

// `as_programmed`: the paper's plan (no feed schedule, no dense-stretch joining), for the
// side-by-side comparison with the default plan in one process.
void Run(benchmark::State& state, const Toolpath& toolpath, bool as_programmed = false) {
  const Fixture& f = GetFixture();
  if (!f.cell) {
    state.SkipWithError("cells/paper did not load");
    return;
  }
  MotionOptions options = f.cell->motion;
  if (toolpath.tolerance) options.tolerance = *toolpath.tolerance;
  if (toolpath.feed) options.feed = *toolpath.feed;
  options.as_programmed = as_programmed;
  size_t samples = 0, blends = 0, shrinks = 0;
  double cycle = 0;
  std::vector<JointSample> out;
  for (auto _ : state) {
    absl::StatusOr<MotionPlan> plan = PlanToolpath(f.context, toolpath, options);
    if (!plan.ok()) {
      state.SkipWithError(std::string(plan.status().message()).c_str());
      return;
    }
    TrajectorySampler sampler(*plan, options.period);
    out.resize(sampler.size());
    for (JointSample& s : out) sampler.Next(&s);
    samples += out.size();
    benchmark::DoNotOptimize(out.data());
    blends = plan->blends.size();
    cycle = plan->duration();
    shrinks = 0;
    for (const CornerBlend& b : plan->blends) shrinks += b.shrink_steps;
  }
  state.counters["samples"] = static_cast<double>(out.size());
  state.counters["cycle_s"] = cycle;
  state.counters["blends"] = static_cast<double>(blends);
  // Memory: what the caller keeps (samples) and what the plan holds, per item.
  state.counters["sample_bytes"] = static_cast<double>(sizeof(JointSample));
  state.counters["plan_bytes_per_move"] =
      static_cast<double>(sizeof(LinearMove) + sizeof(PlanWaypoint) +
                          sizeof(CornerBlend) * static_cast<double>(blends) /
                              std::max<size_t>(1, toolpath.waypoints.size()));
  state.counters["shrink_steps"] = static_cast<double>(shrinks);
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}

void BM_Table3PlanAndSample(benchmark::State& state) {
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!t.ok()) {
    state.SkipWithError("table3.csv did not load");
    return;
  }
  Run(state, *t);
}
BENCHMARK(BM_Table3PlanAndSample)->Unit(benchmark::kMillisecond);

// 10,000 moves of 2 mm at 50 mm/s: 10 samples per move at 4 ms.
void BM_Dense10kPlanAndSample(benchmark::State& state) { Run(state, DensePath(10000, 2.0, 50)); }
BENCHMARK(BM_Dense10kPlanAndSample)->Unit(benchmark::kMillisecond)->UseRealTime();

// The extreme: 10,000 moves of 1 mm at 100 mm/s, a corner every 2.5 samples, so the
// planner's per-corner work (two IK boundary states, the FK tolerance check) dominates.
void BM_Dense10kShortChordsPlanAndSample(benchmark::State& state) {
  Run(state, DensePath(10000, 1.0, 100));
}
BENCHMARK(BM_Dense10kShortChordsPlanAndSample)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same three as the paper plans them (MotionOptions::as_programmed), side by side.
void BM_Table3PlanAndSampleAsProgrammed(benchmark::State& state) {
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!t.ok()) {
    state.SkipWithError("table3.csv did not load");
    return;
  }
  Run(state, *t, true);
}
BENCHMARK(BM_Table3PlanAndSampleAsProgrammed)->Unit(benchmark::kMillisecond);
void BM_Dense10kPlanAndSampleAsProgrammed(benchmark::State& state) {
  Run(state, DensePath(10000, 2.0, 50), true);
}
BENCHMARK(BM_Dense10kPlanAndSampleAsProgrammed)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_Dense10kShortChordsPlanAndSampleAsProgrammed(benchmark::State& state) {
  Run(state, DensePath(10000, 1.0, 100), true);
}
BENCHMARK(BM_Dense10kShortChordsPlanAndSampleAsProgrammed)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Table3SampleOnly(benchmark::State& state) {
  const Fixture& f = GetFixture();
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!f.cell || !t.ok()) {
    state.SkipWithError("fixture did not load");
    return;
  }
  MotionOptions options = f.cell->motion;
  options.tolerance = t->tolerance.value_or(options.tolerance);
  absl::StatusOr<MotionPlan> plan = PlanToolpath(f.context, *t, options);
  if (!plan.ok()) {
    state.SkipWithError("plan failed");
    return;
  }
  std::vector<JointSample> out;
  size_t samples = 0;
  for (auto _ : state) {
    TrajectorySampler sampler(*plan, options.period);
    out.resize(sampler.size());
    for (JointSample& s : out) sampler.Next(&s);
    samples += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Table3SampleOnly)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cellpath::core
