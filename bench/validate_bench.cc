// Whole-path validation on the paper cell (realistic link meshes, the spindle, the workpiece
// and the vise): joint limits, singularities, collisions and clearance along the motion with
// nothing missed between samples. Reports trajectory states per second (one core).
//
//   build/bench/validate_bench --benchmark_counters_tabular=true

#include <cmath>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include "bench/discrete_comparison.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/validation.h"

namespace cellpath::core {
namespace {

struct Fixture {
  std::unique_ptr<Cell> cell;
  std::unique_ptr<IkSolver> ik;
  std::unique_ptr<CollisionWorld> world;
  PlanContext context;
  std::string error;
  Fixture() {
    absl::StatusOr<Cell> c = LoadCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
    if (!c.ok()) {
      error = std::string(c.status().message());
      return;
    }
    cell = std::make_unique<Cell>(std::move(*c));
    ik = MakeIkSolver(cell->robot);
    context.robot = &cell->robot;
    context.ik = ik.get();
    context.X_FT = cell->tool.X_FT;
    absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
    if (!scene.ok()) {
      error = std::string(scene.status().message());
      return;
    }
    absl::StatusOr<std::unique_ptr<CollisionWorld>> w = CollisionWorld::Create(cell->robot, *scene);
    if (!w.ok()) {
      error = std::string(w.status().message());
      return;
    }
    world = std::move(*w);
  }
};

const Fixture& GetFixture() {
  static const Fixture* f = new Fixture;
  return *f;
}

// Table 3 lowered by `drop_mm` toward the workpiece (the paper's path runs about 5 mm above
// the stock; lowered 3 mm the cutter tip passes within 2 mm of it).
void BM_ValidateTable3(benchmark::State& state) {
  const Fixture& f = GetFixture();
  if (!f.world) return state.SkipWithError(f.error.c_str());
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!t.ok()) return state.SkipWithError("table3.csv did not load");
  for (Waypoint& w : t->waypoints) w.p.z() -= state.range(0) * 1e-3;
  MotionOptions options = f.cell->motion;
  options.tolerance = t->tolerance.value_or(options.tolerance);
  options.feed = t->feed.value_or(options.feed);
  absl::StatusOr<MotionPlan> plan = PlanToolpath(f.context, *t, options);
  if (!plan.ok()) return state.SkipWithError("plan failed");
  const std::vector<JointSample> samples = *SampleTrajectory(*plan, options.period);
  ValidationOptions v;
  v.clearance = f.cell->validation.clearance;
  // range(1): the cell pairs' clearance horizon [mm] (0: the default, the check alone).
  v.clearance_horizons.cell = 1e-3 * static_cast<double>(state.range(1));
  size_t states = 0;
  double min_clearance = 0;
  size_t exact = 0, skipped = 0;
  for (auto _ : state) {
    std::vector<JointSample> copy = samples;
    absl::StatusOr<ValidationReport> report = ValidateTrajectory(*plan, &copy, f.world.get(), v);
    if (!report.ok()) return state.SkipWithError("validation failed");
    states += copy.size();
    min_clearance = report->summary.min_clearance;
    exact = report->summary.exact_collision_queries;
    skipped = report->summary.skipped_by_bound;
  }
  state.counters["states"] = static_cast<double>(samples.size());
  state.counters["min_clearance_mm"] = min_clearance * 1e3;
  state.counters["exact_queries"] = static_cast<double>(exact);
  state.counters["skipped_by_bound"] = static_cast<double>(skipped);
  state.counters["states_per_s"] =
      benchmark::Counter(static_cast<double>(states), benchmark::Counter::kIsRate);
  state.counters["collision_model_bytes"] = static_cast<double>(f.world->memory_bytes());
}
// range(0): the path lowered by this [mm]; range(1): the clearance horizon [mm].
BENCHMARK(BM_ValidateTable3)
    ->ArgNames({"lowered_mm", "horizon_mm"})
    ->Args({0, 0})
    ->Args({0, 25})
    ->Args({3, 0})
    ->Args({3, 25})
    ->Unit(benchmark::kMillisecond);

// Table 3's samples (lowered by range(0) mm) through the guaranteed motion check, the joints
// linear between samples, against FCL's discrete collide of the same pairs at the same
// samples, side by side (bench/discrete_comparison.h).
void BM_Table3AgainstDiscrete(benchmark::State& state) {
  const Fixture& f = GetFixture();
  if (!f.world) return state.SkipWithError(f.error.c_str());
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/table3.csv");
  if (!t.ok()) return state.SkipWithError("table3.csv did not load");
  for (Waypoint& w : t->waypoints) w.p.z() -= static_cast<double>(state.range(0)) * 1e-3;
  MotionOptions options = f.cell->motion;
  options.tolerance = t->tolerance.value_or(options.tolerance);
  options.feed = t->feed.value_or(options.feed);
  absl::StatusOr<MotionPlan> plan = PlanToolpath(f.context, *t, options);
  if (!plan.ok()) return state.SkipWithError("plan failed");
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(*plan, options.period);
  if (!samples.ok()) return state.SkipWithError("sampling failed");
  std::vector<CheckedState> states;
  for (const JointSample& s : *samples) states.push_back({s.t, s.joints.q});
  bench::CompareWithDiscrete(state, *f.world, states, nullptr, nullptr,
                             f.cell->validation.clearance);
}
BENCHMARK(BM_Table3AgainstDiscrete)
    ->ArgName("lowered_mm")
    ->Arg(0)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond);

// A long program: a 2,000-move 5-axis zig-zag of 2 mm chords at 50 mm/s, `lift` mm above the
// paper's poses. At +50 mm the tool keeps ≥ 50 mm from the workpiece and the vise (the
// robot's own wrist links stay ~28 mm apart whatever the path); at −38 mm the cutter is in
// the stock (legal) and the holder passes ~2 mm above it; at −40 mm within 0.1 mm. Its sharp
// row-end reversals at 0.05 mm tolerance exceed joint 6's jerk limit: `errors` counts those
// (real findings of the validator, not part of the timing question). range(1): the threads
// that sweep the collisions (ValidationOptions::threads; wall time, UseRealTime).
void BM_ValidateZigZag(benchmark::State& state) {
  const Fixture& f = GetFixture();
  if (!f.world) return state.SkipWithError(f.error.c_str());
  constexpr double kDeg = 3.14159265358979323846 / 180;
  Toolpath t;
  t.source = "zigzag";
  const int moves = 2000, per_row = 20;
  for (int i = 0; i <= moves; ++i) {
    const int row = i / per_row, col = i % per_row;
    Waypoint w;
    w.p = Vector3(550 + 2.0 * (row % 2 == 0 ? col : per_row - col), 10 + 0.3 * row,
                  704 + static_cast<double>(state.range(0))) *
          1e-3;
    w.R = RotationFromPaperAngles((5 + 10 * std::sin(0.01 * i)) * kDeg,
                                  (-30 + 5 * std::cos(0.013 * i)) * kDeg, 10 * kDeg);
    w.source_line = i + 1;
    t.waypoints.push_back(w);
  }
  MotionOptions options = f.cell->motion;
  options.feed = 0.05;
  options.tolerance = 0.05e-3;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(f.context, t, options);
  if (!plan.ok()) return state.SkipWithError(std::string(plan.status().message()).c_str());
  const std::vector<JointSample> samples = *SampleTrajectory(*plan, options.period);
  ValidationOptions v;
  v.clearance = f.cell->validation.clearance;
  v.threads = static_cast<int>(state.range(1));
  size_t states = 0;
  double min_clearance = 0;
  int errors = 0;
  for (auto _ : state) {
    std::vector<JointSample> copy = samples;
    absl::StatusOr<ValidationReport> report = ValidateTrajectory(*plan, &copy, f.world.get(), v);
    if (!report.ok()) return state.SkipWithError("validation failed");
    states += copy.size();
    min_clearance = report->summary.min_clearance;
    errors = report->summary.errors;
  }
  state.counters["states"] = static_cast<double>(samples.size());
  state.counters["errors"] = errors;
  state.counters["min_clearance_mm"] = min_clearance * 1e3;
  state.counters["states_per_s"] =
      benchmark::Counter(static_cast<double>(states), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ValidateZigZag)
    ->ArgNames({"lift_mm", "threads"})
    ->ArgsProduct({{50, -38, -40}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cellpath::core
