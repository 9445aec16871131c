#pragma once
/// Triangle meshes for collision checking: loaded with assimp (STL ASCII and binary, OBJ,
/// PLY, COLLADA with node transforms and its <unit> applied), or made as primitives (URDF
/// box, cylinder, sphere). Always in metres, in the frame of the file's root (COLLADA: after
/// its node matrices).
///
/// COLLADA <up_axis> is not applied: like rviz and MoveIt (the URDF convention), a mesh is used
/// in its file frame with its node matrices and its unit. (assimp 5.2 would turn Z_UP and X_UP
/// files to Y_UP; that turn is switched off. Y_UP files were never turned.)

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/pose.h"

namespace cellpath::core {

class Interrupt;
class MeshSandbox;

struct TriangleMesh {
  std::vector<Vector3> vertices;              ///< [m]
  std::vector<std::array<int, 3>> triangles;  ///< indices into vertices
  std::string source;                         ///< file name or primitive description

  /// Axis-aligned bounds of the vertices (min, max) [m]; both zero for an empty mesh.
  std::array<Vector3, 2> Bounds() const;
  /// The mesh with every vertex mapped by X.
  TriangleMesh Transformed(const Isometry3& X) const;
};

struct MeshLoadOptions {
  /// Metres per file unit for formats that state none (STL, OBJ, PLY), e.g. 0.001 for mm.
  /// COLLADA states its own unit (<unit meter="…">, default 1 m) and ignores this unless
  /// `override_collada_unit` is set.
  double unit = 1.0;
  bool override_collada_unit = false;
  /// Per-axis scale applied after the unit (URDF <mesh scale="…">).
  Vector3 scale = Vector3::Ones();

  /// Caps: the file's size [bytes], and the mesh's vertices and triangles (what the file
  /// declares where it does, PLY and binary STL, checked before parsing; what the parse gives,
  /// after welding and triangulation, in every case). More is an InvalidArgumentError.
  std::uint64_t max_bytes = std::uint64_t{256} << 20;
  std::size_t max_vertices = 10'000'000;
  std::size_t max_triangles = 10'000'000;

  /// Parses the file in a worker process under limits (core/scene/mesh_sandbox.h) instead of
  /// in this one, where a hostile file can crash, hang or exhaust the caller (assimp has no
  /// limits of its own). The format checks (core/scene/mesh_precheck.h) run here either way.
  /// Null: in this process. Not owned; outlives the call.
  const MeshSandbox* sandbox = nullptr;
  /// Stops the load once it fires (null: never): a sandboxed parse is killed within about
  /// 10 ms, and the load returns the interrupt's DeadlineExceededError or CancelledError,
  /// prefixed with the mesh's name. An in-process parse is checked before it starts only.
  const Interrupt* interrupt = nullptr;
};

/// Loads a mesh file. Errors (InvalidArgumentError / NotFoundError) name the file: missing,
/// empty, truncated or corrupt, no triangles, non-finite vertices, unsupported format.
/// Cameras, lights, points and lines in the file are ignored.
///
/// The format comes from the extension (case-insensitive): .stl (ASCII or binary; binary when
/// the size is exactly 84 + 50 · facet count, whatever the header says), .obj, .ply, .dae.
/// Identical vertices are welded (per mesh of the file, with normals, UVs and colours dropped),
/// polygons triangulated, and triangles that name one vertex twice dropped; the winding of the
/// file is kept (and restored where a node matrix or `options.scale` mirrors). A mesh that
/// several COLLADA nodes instance appears once per instance.
/// The format checks of core/scene/mesh_precheck.h run first, so that most malformed files
/// never reach assimp, and `options.max_*` cap the file and the mesh.
/// @returns the mesh with `source` = the file name (no directory); NotFoundError if the file
///          does not exist; InvalidArgumentError, "<file name>: <reason>", for the rest,
///          including options.unit not finite and > 0 or a zero or non-finite options.scale,
///          and a sandboxed parse that crashed or was stopped by its limits ("<file name>: the
///          mesh parser crashed (SIGSEGV; …)"); the interrupt's DeadlineExceededError or
///          CancelledError; InternalError when the sandbox's worker cannot be started.
absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options = {});

/// As LoadMesh, from the bytes of a mesh file in memory (e.g. a mesh a client sends); `name`
/// is a file name whose extension gives the format (.stl, .obj, .ply, .dae) and which names
/// the mesh in messages. COLLADA files that reference other files cannot be read this way.
/// @returns InvalidArgumentError, "<name>: <reason>", as LoadMesh (no NotFoundError).
absl::StatusOr<TriangleMesh> LoadMeshFromMemory(std::string_view data, const std::string& name,
                                                const MeshLoadOptions& options = {});

/// Closed primitives centred at the origin, as URDF defines them: a box of full side
/// lengths, a cylinder of radius and length along z, a sphere. `segments` sets the
/// tessellation of round surfaces.
///
/// Triangles wind counter-clockwise seen from outside (outward normals); every edge is shared
/// by exactly two triangles. Vertices lie on the true surface, so round shapes are inscribed.
/// Sizes in [m], finite and > 0 (asserted: the caller validates input). The cylinder has
/// `segments` sides (at least 3); the sphere `segments` meridians (at least 3) and
/// max(segments / 2, 2) bands between its poles.
TriangleMesh MakeBox(const Vector3& size);
TriangleMesh MakeCylinder(double radius, double length, int segments = 32);
TriangleMesh MakeSphere(double radius, int segments = 24);

}  // namespace cellpath::core
