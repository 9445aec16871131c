// The spin map (core/spin/spin_map.h) on cells/paper: the dense 5-axis finishing pass of
// bench/dense_path.h, 10,000 moves (10,001 waypoints) at 5° spin steps, 720,072 states, each
// with IK of every branch, the joint limits, the singularity rule and the discrete collision
// check of the cell's checked pairs. Arg: the tool's tilt off the flange axis [deg] (0: the
// cell's straight tool, where a spin turns axis 6 only; 60: an angle head, where the spins move
// the whole wrist). One thread. Issue 15 asks ≤ 10 s on one core; Descartes (ROS-Industrial)
// reports 54.5 s for a 1,200-point graph (descartes #55), a different task but the one users
// compare against.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/dense_path.h"
#include "core/cell/prepared_cell.h"
#include "core/geometry/pose.h"
#include "core/spin/spin_map.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

const PreparedCell* PaperCell() {
  static const PreparedCell* cell = [] {
    auto loaded = PreparedCell::Load(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().ToString().c_str());
      std::abort();
    }
    return loaded->release();
  }();
  return cell;
}

void BM_SpinMap(benchmark::State& state) {
  const PreparedCell& cell = *PaperCell();
  constexpr int kMoves = 10000;
  std::vector<Waypoint> waypoints;
  for (int i = 0; i <= kMoves; ++i) {
    const bench::DensePose d = bench::DensePathPose(i, kMoves, 0.5);
    Waypoint w;
    w.p = Vector3(d.x_mm, d.y_mm, d.z_mm) * 1e-3;
    w.R = RotationFromPaperAngles(d.alpha_deg * kDeg, d.beta_deg * kDeg, d.gamma_deg * kDeg);
    waypoints.push_back(w);
  }
  PlanContext context = cell.context();
  context.X_FT = context.X_FT *
                 Eigen::AngleAxisd(static_cast<double>(state.range(0)) * kDeg, Vector3::UnitY());
  SpinMapper mapper(context, &cell.world(), cell.validation_options());
  SpinMapOptions options;
  options.step = 5 * kDeg;
  size_t states = 0;
  std::map<SpinBlock, int> counts;
  for (auto _ : state) {
    absl::StatusOr<SpinMap> map = mapper.Map(waypoints, options);
    if (!map.ok()) return state.SkipWithError(std::string(map.status().message()).c_str());
    states += map->cells.size();
    counts.clear();
    for (const SpinCell& c : map->cells) ++counts[c.block];
  }
  state.counters["states_per_s"] =
      benchmark::Counter(static_cast<double>(states), benchmark::Counter::kIsRate);
  state.counters["states"] = static_cast<double>(states) / static_cast<double>(state.iterations());
  for (const auto& [block, n] : counts) state.counters[SpinBlockName(block)] = n;
}
BENCHMARK(BM_SpinMap)->ArgName("tilt_deg")->Arg(0)->Arg(60)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace cellpath::core
