// Writes the scanned environment of the cells/violations fixture: an OctoMap (OcTree, 10 mm
// voxels) of a square pillar standing on the floor, as a scanner would see it: occupied
// voxels filling the pillar and a shell of free voxels around its sides and top (the space
// the scan saw through). Frame: origin at the centre of the pillar's foot, z up; cell.yaml
// places it in the world (environment.placement).
//
//   build-viol/tools/gen_octomap cells/violations/environment/obstacle.bt
//
// Deterministic: the same file every run.

#include <cstdio>
#include <string>

#include <octomap/OcTree.h>

namespace {

constexpr double kResolution = 0.01;  // [m]
constexpr double kHalfWidth = 0.06;   // pillar 120 x 120 mm [m]
constexpr double kHeight = 1.2;       // [m]
constexpr double kFreeShell = 0.03;   // free space seen around the pillar [m]

// Voxel centres of a 10 mm grid from lo to hi (inclusive of cells whose centre is inside).
template <typename F>
void ForGrid(double lo, double hi, F&& f) {
  for (int i = 0;; ++i) {
    const double c = lo + (i + 0.5) * kResolution;
    if (c > hi) break;
    f(c);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT.bt\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  octomap::OcTree tree(kResolution);
  const double outer = kHalfWidth + kFreeShell;
  int occupied = 0, free = 0;
  ForGrid(-outer, outer, [&](double x) {
    ForGrid(-outer, outer, [&](double y) {
      ForGrid(0.0, kHeight + kFreeShell, [&](double z) {
        const bool inside =
            x > -kHalfWidth && x < kHalfWidth && y > -kHalfWidth && y < kHalfWidth && z < kHeight;
        tree.updateNode(
            octomap::point3d(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)),
            inside);
        ++(inside ? occupied : free);
      });
    });
  });
  tree.updateInnerOccupancy();
  tree.toMaxLikelihood();
  tree.prune();
  if (!tree.writeBinary(path)) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    return 1;
  }
  std::printf("wrote %s: %d occupied and %d free voxels of %.0f mm, %zu leaves\n", path.c_str(),
              occupied, free, kResolution * 1e3, tree.getNumLeafNodes());
  return 0;
}
