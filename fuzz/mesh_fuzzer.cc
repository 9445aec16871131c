// libFuzzer target: mesh loading, LoadMeshFromMemory (core/scene/mesh.h), as a request's
// workpiece mesh reaches it. The first byte picks the format (its value mod 4: .stl, .obj,
// .ply, .dae; the digits '0'…'3' do so with the default options) and the load options; the rest
// is the file.
//
// This runs the format checks and then assimp in process, so it finds assimp's own crashes,
// hangs and runaway allocations where the checks let them through (deep COLLADA instance
// chains). Those are assimp's to fix: the server parses request and cell meshes in a sandboxed
// child process with limits (issue 10, item 1), so there they cost a refused mesh, not the
// server. What this target holds our own code to is the mesh it returns: finite vertices, every
// triangle three distinct indices in range, no unused vertex, no empty mesh.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/scene/mesh.h"
#include "fuzz/fuzz_check.h"

namespace {

using cellpath::core::MeshLoadOptions;
using cellpath::core::TriangleMesh;
using cellpath::core::Vector3;

// Bits 2–7 of the first byte, XOR 0x0C so that '0'…'3' (0x30…0x33) give the defaults: bits 0–1
// the unit (1, 1e-3, 0.0254, 1e3 m), bit 2 override_collada_unit, bits 3–4 the scale (ones, a
// mirror in x, uneven, tiny).
MeshLoadOptions OptionsFromByte(std::uint8_t byte) {
  const unsigned bits = (static_cast<unsigned>(byte) >> 2) ^ 0x0Cu;
  constexpr double kUnits[4] = {1.0, 1e-3, 0.0254, 1e3};
  const Vector3 kScales[4] = {Vector3::Ones(), Vector3(-1, 1, 1), Vector3(2, 0.5, 3),
                              Vector3::Constant(1e-6)};
  MeshLoadOptions options;
  options.unit = kUnits[bits & 3];
  options.override_collada_unit = (bits & 4) != 0;
  options.scale = kScales[(bits >> 3) & 3];
  return options;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  constexpr const char* kNames[4] = {"fuzz.stl", "fuzz.obj", "fuzz.ply", "fuzz.dae"};
  const std::string name = kNames[data[0] % 4];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  // LoadMeshFromMemory runs the format checks of core/scene/mesh_precheck.h first: they refuse
  // the known assimp 5.2 defects (a PLY without end_header spins for ever, huge counts), so
  // those inputs exercise our checks, not assimp.
  absl::StatusOr<TriangleMesh> mesh =
      cellpath::core::LoadMeshFromMemory(bytes, name, OptionsFromByte(data[0]));
  cellpath::fuzz::CheckOutcome(mesh.status());
  if (!mesh.ok()) return 0;
  FUZZ_CHECK(mesh->source == name);
  FUZZ_CHECK(!mesh->triangles.empty());
  std::vector<bool> used(mesh->vertices.size(), false);
  for (const Vector3& p : mesh->vertices) FUZZ_CHECK(p.allFinite());
  const int count = static_cast<int>(mesh->vertices.size());
  for (const std::array<int, 3>& triangle : mesh->triangles) {
    for (int v : triangle) {
      FUZZ_CHECK(v >= 0 && v < count);
      used[static_cast<std::size_t>(v)] = true;
    }
    FUZZ_CHECK(triangle[0] != triangle[1] && triangle[1] != triangle[2] &&
               triangle[2] != triangle[0]);
  }
  for (bool u : used) FUZZ_CHECK(u);
  const std::array<Vector3, 2> bounds = mesh->Bounds();
  FUZZ_CHECK(bounds[0].allFinite() && bounds[1].allFinite());
  FUZZ_CHECK((bounds[0].array() <= bounds[1].array()).all());
  return 0;
}
