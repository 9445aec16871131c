#pragma once
// Test helper: an OctoMap of a small occupied block, 4×4×4 voxels of 1 cm filling x 0.58–0.62,
// y 0.08–0.12, z 0.38–0.42 in its own frame (centre (0.6, 0.1, 0.4), half size 2 cm), and a
// temporary file path per process to write it to.

#include <filesystem>
#include <string>

#include <octomap/OcTree.h>
#include <unistd.h>

namespace cellpath::core::testing {

inline octomap::OcTree VoxelBlock() {
  octomap::OcTree tree(0.01);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      for (int k = 0; k < 4; ++k) {
        tree.updateNode(
            octomap::point3d(0.585f + 0.01f * i, 0.085f + 0.01f * j, 0.385f + 0.01f * k), true);
      }
    }
  }
  return tree;
}

/// `<temp>/<stem>_<pid><extension>`.
inline std::string TempPath(const std::string& stem, const std::string& extension) {
  return (std::filesystem::temp_directory_path() /
          (stem + "_" + std::to_string(::getpid()) + extension))
      .string();
}

}  // namespace cellpath::core::testing
