// Collision benchmarks on the paper cell: the KUKA KR6 R900 (cells/paper/robot/kr6_r900.urdf,
// link meshes meshes/kr6_r900/*.stl, 4,600–16,500 triangles each), the spindle holder and
// cutter (meshes/tools), a box workpiece and a vise-like fixture. CheckMotion over 10,000
// states at 4 ms of a machining-like joint motion (axis 1 sweeping ±0.8 rad with the tool
// pointing down, wrist axes oscillating), once with everything ≥ 50 mm away, once with the
// holder running 2 mm above the workpiece, and once 1–5 mm over a 127k-triangle relief.
// Reports states per second (items_per_second),
// the query counters and memory_bytes. Build in Release; see bench/README.md.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/discrete_comparison.h"
#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"
#include "core/scene/mesh.h"

namespace cellpath::core {
namespace {

constexpr int kStates = 10000;
constexpr double kPeriod = 0.004;  // [s]
constexpr double kPi = std::numbers::pi;

// q(t) of the benchmark motion: tool pointing down (q2 = −90°, q3 = +90°, q5 = +90°), axis 1
// sweeping, axis 6 turning the tool about its own axis; `wrist` adds axis 2–5 oscillations
// (which change the tool height) for the clearance case.
struct Motion {
  bool wrist = false;
  Joints At(double t) const {
    Joints q;
    q << 0.8 * std::sin(2 * kPi * t / 20.0), -kPi / 2, kPi / 2, 0, kPi / 2,
        1.5 * std::sin(2 * kPi * t / 9.0);
    if (wrist) {
      q[1] += 0.10 * std::sin(2 * kPi * t / 11.0);
      q[2] += 0.10 * std::sin(2 * kPi * t / 7.0);
      q[3] += 0.30 * std::sin(2 * kPi * t / 13.0);
      q[4] += 0.20 * std::sin(2 * kPi * t / 5.0);
    }
    return q;
  }
};

Joints MotionState(const void* context, double t) {
  return static_cast<const Motion*>(context)->At(t);
}

Isometry3 Translation(const Vector3& p) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = p;
  return X;
}

struct Cell {
  std::unique_ptr<RobotModel> robot;
  std::vector<BodyDescription> robot_bodies;  // links and tool parts
};

const Cell& PaperCell() {
  static const Cell* cell = [] {
    auto* c = new Cell;
    const std::string root = CELLPATH_SOURCE_DIR;
    auto robot = RobotModel::FromUrdfFile(root + "/cells/paper/robot/kr6_r900.urdf");
    if (!robot.ok()) {
      std::fprintf(stderr, "%s\n", robot.status().ToString().c_str());
      std::abort();
    }
    c->robot = std::make_unique<RobotModel>(*std::move(robot));
    auto load = [&](const std::string& path) {
      auto mesh = LoadMesh(path);
      if (!mesh.ok()) {
        std::fprintf(stderr, "%s\n", mesh.status().ToString().c_str());
        std::abort();
      }
      return *std::move(mesh);
    };
    for (const LinkAttachment& link : c->robot->links()) {
      BodyDescription body;
      body.name = link.name;
      body.kind = BodyKind::kRobotLink;
      body.frame = link.frame < 0 ? kBaseFrame : link.frame;
      body.X_FB = link.X_FL;
      body.mesh = load(root + "/meshes/kr6_r900/" + link.name + ".stl");
      c->robot_bodies.push_back(std::move(body));
    }
    for (const auto& [name, kind] :
         {std::pair{"holder", BodyKind::kToolHolder}, std::pair{"cutter", BodyKind::kToolCutter}}) {
      BodyDescription body;
      body.name = std::string("tool/") + name;
      body.kind = kind;
      body.frame = kDof - 1;
      body.X_FB = c->robot->X_6F();
      body.mesh = load(root + "/meshes/tools/spindle_" + name + ".stl");
      c->robot_bodies.push_back(std::move(body));
    }
    return c;
  }();
  return *cell;
}

// Lowest world z of the holder over the motion [m].
double HolderLowestZ(const Cell& cell, const Motion& motion) {
  const BodyDescription* holder = nullptr;
  for (const auto& b : cell.robot_bodies) {
    if (b.name == "tool/holder") holder = &b;
  }
  double lowest = 1e9;
  std::array<Isometry3, kDof> X_B;
  for (int k = 0; k < kStates; k += 5) {
    cell.robot->JointFrames(motion.At(k * kPeriod), &X_B);
    const Isometry3 X = X_B[kDof - 1] * holder->X_FB;
    for (const Vector3& v : holder->mesh.vertices) lowest = std::min(lowest, (X * v).z());
  }
  return lowest;
}

struct Case {
  std::unique_ptr<CollisionWorld> world;
  std::vector<CheckedState> states;
  Motion motion;
  double margin = 0;
};

// The case's world from `scene`, and its states along its motion.
void FinishCase(const SceneDescription& scene, Case* c) {
  auto world = CollisionWorld::Create(*PaperCell().robot, scene);
  if (!world.ok()) {
    std::fprintf(stderr, "%s\n", world.status().ToString().c_str());
    std::abort();
  }
  c->world = *std::move(world);
  for (int k = 0; k < kStates; ++k) c->states.push_back({k * kPeriod, c->motion.At(k * kPeriod)});
}

// The workpiece top `clearance` [m] below the holder's lowest point over the motion, a
// fixture block beside the robot.
Case MakeCase(bool wrist, double clearance, double margin) {
  const Cell& cell = PaperCell();
  Case c;
  c.motion.wrist = wrist;
  c.margin = margin;
  SceneDescription scene;
  scene.bodies = cell.robot_bodies;
  const double top = HolderLowestZ(cell, c.motion) - clearance;
  BodyDescription workpiece;
  workpiece.name = "workpiece";
  workpiece.kind = BodyKind::kWorkpiece;
  workpiece.X_FB = Translation(Vector3(0.45, 0.0, top - 0.05));
  workpiece.mesh = MakeBox(Vector3(0.4, 1.0, 0.1));
  scene.bodies.push_back(workpiece);
  BodyDescription fixture;
  fixture.name = "fixture/vise";
  fixture.kind = BodyKind::kFixture;
  fixture.X_FB = Translation(Vector3(0.45, 0.0, top - 0.15));
  fixture.mesh = MakeBox(Vector3(0.3, 0.3, 0.1));
  scene.bodies.push_back(fixture);
  FinishCase(scene, &c);
  return c;
}

// A relief (heightfield) workpiece of about 127k triangles under the same motion at constant
// tool height: the surface undulates so that the holder's lowest point runs 1–5 mm over it
// all along (a 20 mm wave in x and y over a 2.5 mm grid), and the cutter dips into it (cutter
// against workpiece is machining, not a checked pair). Margin 0.5 mm.
Case MakeReliefCase() {
  const Cell& cell = PaperCell();
  Case c;
  c.motion.wrist = false;
  c.margin = 0.0005;
  SceneDescription scene;
  scene.bodies = cell.robot_bodies;
  const double top = HolderLowestZ(cell, c.motion) - 0.001;
  constexpr int kNx = 160, kNy = 400;
  constexpr double kX0 = 0.25, kY0 = -0.5, kStep = 0.0025, kWave = 0.020;
  BodyDescription relief;
  relief.name = "workpiece";
  relief.kind = BodyKind::kWorkpiece;
  for (int j = 0; j < kNy; ++j) {
    for (int i = 0; i < kNx; ++i) {
      const double x = kX0 + i * kStep, y = kY0 + j * kStep;
      const double bump = 0.5 + 0.5 * std::sin(2 * kPi * x / kWave) * std::sin(2 * kPi * y / kWave);
      relief.mesh.vertices.emplace_back(x, y, top - 0.004 * bump);
    }
  }
  for (int j = 0; j + 1 < kNy; ++j) {
    for (int i = 0; i + 1 < kNx; ++i) {
      const int a = j * kNx + i, b = a + 1, d = a + kNx, e = d + 1;
      relief.mesh.triangles.push_back({a, b, e});
      relief.mesh.triangles.push_back({a, e, d});
    }
  }
  relief.mesh.source = "relief heightfield";
  scene.bodies.push_back(std::move(relief));
  FinishCase(scene, &c);
  return c;
}

// state.range(0), range(1): the clearance horizons of the cell pairs and of the robot's own
// pairs [mm] (0, 0: the default, the check alone).
void RunMotion(benchmark::State& state, const Case& c) {
  CollisionChecker checker(*c.world);
  MotionCheckResult result;
  const ClearanceHorizons horizons{1e-3 * static_cast<double>(state.range(0)),
                                   1e-3 * static_cast<double>(state.range(1))};
  for (auto _ : state) {
    checker.CheckMotion(c.states, &MotionState, &c.motion, c.margin, &result, nullptr, horizons);
    // Not DoNotOptimize(result.closest.distance): with this GCC and Google Benchmark its
    // "+m,r" constraint on a double member corrupted the value; a memory clobber suffices.
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kStates);
  state.counters["pairs"] = static_cast<double>(c.world->checked_pairs().size());
  state.counters["exact_per_state"] = static_cast<double>(result.exact_queries) / kStates;
  state.counters["skipped_per_state"] = static_cast<double>(result.skipped_by_bound) / kStates;
  state.counters["subdivisions"] = static_cast<double>(result.subdivisions);
  state.counters["findings"] = static_cast<double>(result.findings.size());
  state.counters["closest_mm"] = 1e3 * result.closest.distance;
  state.counters["memory_MB"] = static_cast<double>(c.world->memory_bytes()) / 1e6;
  state.SetLabel(c.world->bodies()[std::max(0, result.closest.body_a)].name + " / " +
                 c.world->bodies()[std::max(0, result.closest.body_b)].name);
}

// Everything ≥ 50 mm away (workpiece 60 mm below the holder's lowest point), margin 10 mm.
void BM_CheckMotionClear50mm(benchmark::State& state) {
  static const Case c = MakeCase(/*wrist=*/true, 0.060, 0.010);
  RunMotion(state, c);
}
BENCHMARK(BM_CheckMotionClear50mm)
    ->ArgNames({"cell_mm", "self_mm"})
    ->Args({0, 0})
    ->Args({25, 0})
    ->Args({50, 50})
    ->Unit(benchmark::kMillisecond);

// The holder 2 mm above the workpiece all along (constant tool height), margin 1 mm.
void BM_CheckMotionWithin2mm(benchmark::State& state) {
  static const Case c = MakeCase(/*wrist=*/false, 0.002, 0.001);
  RunMotion(state, c);
}
BENCHMARK(BM_CheckMotionWithin2mm)
    ->ArgNames({"cell_mm", "self_mm"})
    ->Args({0, 0})
    ->Args({25, 0})
    ->Args({50, 50})
    ->Unit(benchmark::kMillisecond);

// The guaranteed check against FCL's discrete collide, side by side (bench/
// discrete_comparison.h). Arg: the case (0: 50 mm clear, margin 10 mm; 1: 2 mm over the
// workpiece, margin 1 mm).
void BM_GuaranteedAgainstDiscrete(benchmark::State& state) {
  static const Case clear = MakeCase(/*wrist=*/true, 0.060, 0.010);
  static const Case close = MakeCase(/*wrist=*/false, 0.002, 0.001);
  const Case& c = state.range(0) == 0 ? clear : close;
  bench::CompareWithDiscrete(state, *c.world, c.states, &MotionState, &c.motion, c.margin);
}
BENCHMARK(BM_GuaranteedAgainstDiscrete)
    ->ArgName("close")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

// The relief of MakeReliefCase: 127k triangles with the holder 1–5 mm over them all along,
// against FCL's discrete collide of the same pairs.
void BM_ReliefAgainstDiscrete(benchmark::State& state) {
  static const Case c = MakeReliefCase();
  bench::CompareWithDiscrete(state, *c.world, c.states, &MotionState, &c.motion, c.margin);
}
BENCHMARK(BM_ReliefAgainstDiscrete)->Unit(benchmark::kMillisecond);

// The cost of a call: CheckMotion over two states 4 ms apart, at states spread over the motion
// (the first state measures every pair the bounds cannot clear). Arg: the case (0: 50 mm
// clear, 1: 2 mm over the workpiece).
void BM_CheckMotionCall(benchmark::State& state) {
  static const Case clear = MakeCase(/*wrist=*/true, 0.060, 0.010);
  static const Case close = MakeCase(/*wrist=*/false, 0.002, 0.001);
  const Case& c = state.range(0) == 0 ? clear : close;
  CollisionChecker checker(*c.world);
  MotionCheckResult result;
  std::vector<CheckedState> two(2);
  size_t k = 0;
  int64_t queries = 0;
  for (auto _ : state) {
    two[0] = c.states[k];
    two[1] = c.states[k + 1];
    checker.CheckMotion(two, &MotionState, &c.motion, c.margin, &result, nullptr, {});
    benchmark::ClobberMemory();
    queries += result.exact_queries;
    k = (k + 997) % (c.states.size() - 1);
  }
  state.counters["queries_per_call"] =
      static_cast<double>(queries) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CheckMotionCall)->ArgName("close")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// One state, everything exact within 50 mm (no bounds carried between states).
void BM_CheckState(benchmark::State& state) {
  static const Case c = MakeCase(/*wrist=*/true, 0.060, 0.010);
  CollisionChecker checker(*c.world);
  std::vector<Contact> contacts;
  size_t k = 0;
  for (auto _ : state) {
    checker.CheckState(c.states[k].q, 0.05, &contacts);
    benchmark::ClobberMemory();
    k = (k + 97) % c.states.size();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_CheckState)->Unit(benchmark::kMicrosecond);

void BM_CreateWorld(benchmark::State& state) {
  const Cell& cell = PaperCell();
  SceneDescription scene;
  scene.bodies = cell.robot_bodies;
  size_t bytes = 0;
  for (auto _ : state) {
    auto world = CollisionWorld::Create(*cell.robot, scene);
    bytes = (*world)->memory_bytes();
    benchmark::ClobberMemory();
  }
  state.counters["memory_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_CreateWorld)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cellpath::core
