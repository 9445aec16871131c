#pragma once
// Test helper: whether a collision world checks the pair of bodies named a and b (in either
// order), for tests of the pair rules.

#include <string>

#include "core/scene/collision_world.h"

namespace cellpath::core::testing {

inline bool IsCheckedPair(const CollisionWorld& world, const std::string& a, const std::string& b) {
  const int ia = world.FindBody(a), ib = world.FindBody(b);
  for (const auto& [x, y] : world.checked_pairs()) {
    if ((x == ia && y == ib) || (x == ib && y == ia)) return true;
  }
  return false;
}

}  // namespace cellpath::core::testing
