#pragma once
// Side by side in one benchmark: cellpath's guaranteed motion check (CheckMotion over the
// states, nothing missed between them) against FCL's discrete collide of the same checked
// pairs at the same states (CollisionChecker::CountCollidingPairs), alternating, so that the
// ratio is measured in one run on the same meshes. Reports both rates [states/s] and the
// ratio of the costs per state (guaranteed / discrete).

#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "core/scene/collision_world.h"

namespace cellpath::core::bench {

inline void CompareWithDiscrete(benchmark::State& state, const CollisionWorld& world,
                                const std::vector<CheckedState>& states, StateFunction state_at,
                                const void* context, double margin) {
  using Clock = std::chrono::steady_clock;
  CollisionChecker checker(world);
  MotionCheckResult result;
  double guaranteed_s = 0, discrete_s = 0;
  int colliding = 0;
  for (auto _ : state) {
    const Clock::time_point start = Clock::now();
    checker.CheckMotion(states, state_at, context, margin, &result);
    benchmark::ClobberMemory();
    const Clock::time_point middle = Clock::now();
    colliding = 0;
    for (const CheckedState& s : states) colliding += checker.CountCollidingPairs(s.q);
    benchmark::DoNotOptimize(colliding);
    const Clock::time_point end = Clock::now();
    guaranteed_s += std::chrono::duration<double>(middle - start).count();
    discrete_s += std::chrono::duration<double>(end - middle).count();
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(states.size());
  state.counters["states"] = static_cast<double>(states.size());
  state.counters["pairs"] = static_cast<double>(world.checked_pairs().size());
  state.counters["guaranteed_per_s"] = n / guaranteed_s;
  state.counters["discrete_per_s"] = n / discrete_s;
  state.counters["cost_ratio"] = guaranteed_s / discrete_s;
  state.counters["exact_per_state"] =
      static_cast<double>(result.exact_queries) / static_cast<double>(states.size());
  state.counters["findings"] = static_cast<double>(result.findings.size());
  state.counters["colliding_pairs_per_state"] =
      static_cast<double>(colliding) / static_cast<double>(states.size());
}

}  // namespace cellpath::core::bench
