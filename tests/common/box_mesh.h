#pragma once
// Test helper: a closed box mesh of full side lengths `size` centred at the origin (12
// triangles, outward), for collision tests whose exact answers are known.

#include "core/scene/mesh.h"

namespace cellpath::core::testing {

inline TriangleMesh BoxMesh(const Vector3& size) {
  TriangleMesh mesh;
  const Vector3 h = 0.5 * size;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(),
                               i & 4 ? h.z() : -h.z());
  }
  mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  mesh.source = "test box";
  return mesh;
}

}  // namespace cellpath::core::testing
