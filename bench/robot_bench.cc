// Kinematics benchmarks: FK, Jacobian + bias, SolveAll, SolveNearest along a path, for a KUKA
// KR6 R900 sixx-like arm (URDF below) and the ABB IRB 2400 fixture when shared/ is present
// (OPW), and a UR5-like arm with its three-parallel analytic solver and with the numeric
// solver forced.
// Build in Release; see bench/README.md for the command.

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/robot/ik_solver.h"
#include "core/robot/robot_model.h"

namespace cellpath::core {
namespace {

// Axes 1, 4, 6 negative; tool0 pitched 90°; limits in rad and rad/s.
constexpr const char* kKr6Urdf = R"(<?xml version="1.0"?>
<robot name="kr6_like">
  <link name="base_link"/><link name="link_1"/><link name="link_2"/><link name="link_3"/>
  <link name="link_4"/><link name="link_5"/><link name="link_6"/><link name="tool0"/>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/><child link="link_1"/><origin xyz="0 0 0.400" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="6.283185307179586"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/><child link="link_2"/><origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" effort="0" velocity="5.235987755982989"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/><child link="link_3"/><origin xyz="0.455 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.722713633111154" effort="0" velocity="6.283185307179586"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/><child link="link_4"/><origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.2288591161895095" upper="3.2288591161895095" effort="0" velocity="6.649704450098396"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/><child link="link_5"/><origin xyz="0.420 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0" velocity="6.771877497737998"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/><child link="link_6"/><origin xyz="0.080 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" effort="0" velocity="10.733774899765127"/>
  </joint>
  <joint name="joint_a6-tool0" type="fixed">
    <parent link="link_6"/><child link="tool0"/><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
)";

// UR5-like: axes 2, 3, 4 parallel, wrist not spherical: the numeric solver applies.
constexpr const char* kUr5Urdf = R"(<?xml version="1.0"?>
<robot name="ur5_like">
  <link name="base_link"/><link name="shoulder_link"/><link name="upper_arm_link"/>
  <link name="forearm_link"/><link name="wrist_1_link"/><link name="wrist_2_link"/>
  <link name="wrist_3_link"/><link name="tool0"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.15"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.2"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="3.2"/>
  </joint>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
</robot>
)";

constexpr int kSamples = 4096;

struct Setup {
  std::unique_ptr<RobotModel> robot;
  std::unique_ptr<IkSolver> ik;
  std::vector<Joints> random_q;     // uniform within limits
  std::vector<Isometry3> random_x;  // their flange poses
  std::vector<Joints> path_q;       // a closed smooth joint path, ≤ 1.5 mrad per sample
  std::vector<Isometry3> path_x;
};

std::unique_ptr<Setup> MakeSetup(absl::StatusOr<RobotModel> loaded, bool numeric = false) {
  if (!loaded.ok()) return nullptr;
  auto setup = std::make_unique<Setup>();
  setup->robot = std::make_unique<RobotModel>(*std::move(loaded));
  setup->ik = numeric ? MakeNumericIkSolver(*setup->robot) : MakeIkSolver(*setup->robot);
  const RobotModel& robot = *setup->robot;
  std::mt19937 engine(7);
  for (int n = 0; n < kSamples; ++n) {
    Joints q;
    for (int i = 0; i < kDof; ++i) {
      const JointLimits& l = robot.joints()[i].limits;
      q[i] = std::uniform_real_distribution<double>(l.lower, l.upper)(engine);
    }
    setup->random_q.push_back(q);
    setup->random_x.push_back(robot.ForwardKinematics(q));
  }
  // q(t) = centre + amplitude·sin(2πt + phase): closed, so the benchmark loops without a jump.
  // Amplitudes stay clear of the arm's singularities for these three arms.
  const Joints centre = (Joints() << 0.2, -0.9, 0.6, 0.3, 0.8, 0.1).finished();
  const Joints amplitude = (Joints() << 0.5, 0.25, 0.25, 0.6, 0.3, 1.0).finished();
  const Joints phase = (Joints() << 0.0, 1.0, 2.0, 3.0, 4.0, 5.0).finished();
  for (int n = 0; n < kSamples; ++n) {
    const double t = 2.0 * 3.141592653589793 * n / kSamples;
    const Joints q = centre + (amplitude.array() * (phase.array() + t).sin()).matrix();
    setup->path_q.push_back(q);
    setup->path_x.push_back(robot.ForwardKinematics(q));
  }
  return setup;
}

const Setup* Kr6() {
  static const std::unique_ptr<Setup> setup =
      MakeSetup(RobotModel::FromUrdfString(kKr6Urdf, "kr6_like"));
  return setup.get();
}

const Setup* Irb2400() {
  static const std::unique_ptr<Setup> setup = [] {
    const std::string path =
        std::string(CELLPATH_SHARED_DIR) + "/fixtures/robots/abb_irb2400_support/urdf/irb2400.urdf";
    if (!std::filesystem::exists(path)) return std::unique_ptr<Setup>();
    return MakeSetup(RobotModel::FromUrdfFile(path));
  }();
  return setup.get();
}

// The UR5-like arm with its analytic (three-parallel) solver.
const Setup* Ur5() {
  static const std::unique_ptr<Setup> setup =
      MakeSetup(RobotModel::FromUrdfString(kUr5Urdf, "ur5_like"));
  return setup.get();
}

// The same arm with every joint within one turn (±180°): its 8 branches without 2π copies,
// the solver's own cost apart from emitting up to 64 copies.
const Setup* Ur5OneTurn() {
  static const std::unique_ptr<Setup> setup = [] {
    std::string urdf = kUr5Urdf;
    const std::string two_turns = R"(lower="-6.283185307179586" upper="6.283185307179586")";
    const std::string one_turn = R"(lower="-3.141592653589793" upper="3.141592653589793")";
    for (std::size_t at = urdf.find(two_turns); at != std::string::npos;
         at = urdf.find(two_turns, at)) {
      urdf.replace(at, two_turns.size(), one_turn);
    }
    return MakeSetup(RobotModel::FromUrdfString(urdf, "ur5_one_turn"));
  }();
  return setup.get();
}

// The same arm with the numeric solver forced, for comparison.
const Setup* Ur5Numeric() {
  static const std::unique_ptr<Setup> setup =
      MakeSetup(RobotModel::FromUrdfString(kUr5Urdf, "ur5_like"), true);
  return setup.get();
}

void ForwardKinematics(benchmark::State& state, const Setup* (*get)()) {
  const Setup* s = get();
  if (s == nullptr) return state.SkipWithError("robot not available");
  int i = 0;
  for (auto _ : state) {
    Isometry3 X = s->robot->ForwardKinematics(s->random_q[i]);
    benchmark::DoNotOptimize(X);
    i = (i + 1) % kSamples;
  }
}

void KinematicsWithBias(benchmark::State& state, const Setup* (*get)()) {
  const Setup* s = get();
  if (s == nullptr) return state.SkipWithError("robot not available");
  Isometry3 X_FT = Isometry3::Identity();
  X_FT.translation() = Vector3(0.01, 0.02, 0.2);
  const Joints v = (Joints() << 0.5, -0.3, 0.7, 1.1, -0.9, 1.3).finished();
  int i = 0;
  for (auto _ : state) {
    Isometry3 X_BT;
    Jacobian J;
    Twist bias;
    s->robot->Kinematics(s->random_q[i], v, X_FT, &X_BT, &J, &bias);
    benchmark::DoNotOptimize(X_BT);
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(bias);
    i = (i + 1) % kSamples;
  }
}

void SolveAll(benchmark::State& state, const Setup* (*get)()) {
  const Setup* s = get();
  if (s == nullptr) return state.SkipWithError("robot not available");
  IkSolutions solutions;
  int i = 0;
  int64_t total = 0;
  for (auto _ : state) {
    s->ik->SolveAll(s->random_x[i], &solutions);
    benchmark::DoNotOptimize(solutions);
    total += solutions.count;
    i = (i + 1) % kSamples;
  }
  state.counters["solutions_per_pose"] =
      benchmark::Counter(static_cast<double>(total) / static_cast<double>(state.iterations()));
}

void SolveNearestPath(benchmark::State& state, const Setup* (*get)()) {
  const Setup* s = get();
  if (s == nullptr) return state.SkipWithError("robot not available");
  IkSolution solution;
  solution.q = s->path_q[0];
  Joints velocity = Joints::Zero();
  int i = 1;
  int64_t failures = 0;
  for (auto _ : state) {
    const Joints previous = solution.q;
    if (!s->ik->SolveNearest(s->path_x[i], previous, previous + velocity, &solution)) {
      ++failures;
      solution.q = s->path_q[i];
    }
    velocity = solution.q - previous;
    benchmark::DoNotOptimize(solution);
    i = (i + 1) % kSamples;
  }
  state.counters["failures"] = benchmark::Counter(static_cast<double>(failures));
}

BENCHMARK_CAPTURE(ForwardKinematics, kr6, &Kr6);
BENCHMARK_CAPTURE(ForwardKinematics, irb2400, &Irb2400);
BENCHMARK_CAPTURE(KinematicsWithBias, kr6, &Kr6);
BENCHMARK_CAPTURE(KinematicsWithBias, irb2400, &Irb2400);
BENCHMARK_CAPTURE(SolveAll, kr6, &Kr6);
BENCHMARK_CAPTURE(SolveAll, irb2400, &Irb2400);
BENCHMARK_CAPTURE(SolveNearestPath, kr6, &Kr6);
BENCHMARK_CAPTURE(SolveNearestPath, irb2400, &Irb2400);
BENCHMARK_CAPTURE(SolveAll, ur5_three_parallel, &Ur5);
BENCHMARK_CAPTURE(SolveNearestPath, ur5_three_parallel, &Ur5);
BENCHMARK_CAPTURE(SolveAll, ur5_three_parallel_one_turn, &Ur5OneTurn);
BENCHMARK_CAPTURE(SolveNearestPath, ur5_three_parallel_one_turn, &Ur5OneTurn);
BENCHMARK_CAPTURE(SolveNearestPath, ur5_numeric, &Ur5Numeric);
BENCHMARK_CAPTURE(ForwardKinematics, ur5, &Ur5);
BENCHMARK_CAPTURE(SolveAll, ur5_numeric, &Ur5Numeric)->Iterations(200);

}  // namespace
}  // namespace cellpath::core
