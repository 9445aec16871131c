// What the mesh sandbox (core/scene/mesh_sandbox.h) costs, side by side with parsing in
// process, on the paper cell (cells/paper: 12 STL meshes, 1.2 k–16.5 k triangles, 6.8 MB):
//   BM_PaperCellLoad/...     PreparedCell::Load: in process, and sandboxed (one worker for the
//                            cell's meshes);
//   BM_PaperMeshes/...       the cell's 12 mesh files alone: in process, in one session, and
//                            one worker per mesh (what batching saves);
//   BM_RequestMesh/...       one request mesh from memory (LoadMeshFromMemory), the paper
//                            blank (12 triangles) and link_1 (15 k triangles): in process and
//                            sandboxed (a worker per request);
//   BM_WorkerStart           posix_spawn, limits, hello and reap of one worker, no mesh.
// Wall-clock time (the work is in another process). Build in Release; see bench/README.md.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/cell/cell.h"
#include "core/cell/prepared_cell.h"
#include "core/scene/mesh.h"
#include "core/scene/mesh_sandbox.h"

namespace cellpath::core {
namespace {

const std::string kSource = CELLPATH_SOURCE_DIR;

const MeshSandbox& Sandbox() {
  static const MeshSandbox* sandbox = [] {
    absl::StatusOr<std::unique_ptr<MeshSandbox>> created =
        MeshSandbox::Create(DefaultMeshWorkerPath());
    if (!created.ok()) {
      std::fprintf(stderr, "%s\n", created.status().ToString().c_str());
      std::abort();
    }
    return created->release();
  }();
  return *sandbox;
}

template <typename T>
void Check(const absl::StatusOr<T>& result) {
  if (!result.ok()) {
    std::fprintf(stderr, "%s\n", result.status().ToString().c_str());
    std::abort();
  }
}

// The paper cell's mesh files with the options BuildScene gives them.
struct MeshFile {
  std::string path;
  MeshLoadOptions options;
};
const std::vector<MeshFile>& PaperMeshes() {
  static const std::vector<MeshFile>* files = [] {
    auto* out = new std::vector<MeshFile>;
    absl::StatusOr<Cell> cell = LoadCell(kSource + "/cells/paper");
    Check(cell);
    for (const LinkAttachment& link : cell->robot.links()) {
      for (const CollisionGeometry& g : link.collisions) {
        if (g.type != CollisionGeometry::Type::kMesh) continue;
        absl::StatusOr<std::string> path = ResolveUri(*cell, g.filename);
        Check(path);
        MeshLoadOptions options;
        options.scale = g.scale;
        out->push_back({*path, options});
      }
    }
    for (const ToolPart& part : cell->tool.parts) out->push_back({part.mesh, {}});
    out->push_back({cell->workpiece.mesh, {}});
    for (const Fixture& f : cell->fixtures) out->push_back({f.mesh, {}});
    return out;
  }();
  return *files;
}

enum Mode { kInProcess, kSandboxed, kWorkerPerMesh };

void BM_PaperCellLoad(benchmark::State& state) {
  CellLoadOptions options;
  if (state.range(0) == kSandboxed) options.sandbox = &Sandbox();
  const std::int64_t started = Sandbox().started_workers();
  for (auto _ : state) {
    absl::StatusOr<std::unique_ptr<const PreparedCell>> cell =
        PreparedCell::Load(kSource + "/cells/paper", options);
    Check(cell);
    benchmark::DoNotOptimize(cell);
  }
  state.counters["workers_per_load"] = static_cast<double>(Sandbox().started_workers() - started) /
                                       static_cast<double>(state.iterations());
}
BENCHMARK(BM_PaperCellLoad)
    ->ArgName("mode")
    ->Arg(kInProcess)
    ->Arg(kSandboxed)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_PaperMeshes(benchmark::State& state) {
  const Mode mode = static_cast<Mode>(state.range(0));
  const std::int64_t started = Sandbox().started_workers();
  std::size_t triangles = 0;
  for (auto _ : state) {
    std::unique_ptr<MeshSandbox::Session> session;
    if (mode == kSandboxed) session = std::make_unique<MeshSandbox::Session>(Sandbox());
    for (const MeshFile& file : PaperMeshes()) {
      MeshLoadOptions options = file.options;
      if (mode == kWorkerPerMesh) options.sandbox = &Sandbox();
      absl::StatusOr<TriangleMesh> mesh =
          session ? session->LoadMesh(file.path, options) : LoadMesh(file.path, options);
      Check(mesh);
      triangles += mesh->triangles.size();
    }
  }
  state.counters["meshes"] = static_cast<double>(PaperMeshes().size());
  state.counters["workers_per_run"] = static_cast<double>(Sandbox().started_workers() - started) /
                                      static_cast<double>(state.iterations());
  state.counters["triangles_per_run"] =
      static_cast<double>(triangles) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PaperMeshes)
    ->ArgName("mode")
    ->Arg(kInProcess)
    ->Arg(kSandboxed)
    ->Arg(kWorkerPerMesh)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void BM_RequestMesh(benchmark::State& state) {
  static const std::string kFiles[] = {kSource + "/meshes/workpieces/paper_blank.stl",
                                       kSource + "/meshes/kr6_r900/link_1.stl"};
  const std::string bytes = Bytes(kFiles[state.range(1)]);
  MeshLoadOptions options;
  if (state.range(0) == kSandboxed) options.sandbox = &Sandbox();
  for (auto _ : state) {
    absl::StatusOr<TriangleMesh> mesh = LoadMeshFromMemory(bytes, "workpiece.stl", options);
    Check(mesh);
    benchmark::DoNotOptimize(mesh);
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_RequestMesh)
    ->ArgNames({"mode", "mesh"})
    ->Args({kInProcess, 0})
    ->Args({kSandboxed, 0})
    ->Args({kInProcess, 1})
    ->Args({kSandboxed, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_WorkerStart(benchmark::State& state) {
  for (auto _ : state) {
    absl::StatusOr<std::unique_ptr<MeshSandbox>> sandbox =
        MeshSandbox::Create(DefaultMeshWorkerPath());  // one start, hello and reap
    Check(sandbox);
  }
}
BENCHMARK(BM_WorkerStart)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace cellpath::core
