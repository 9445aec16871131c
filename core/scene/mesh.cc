#include "core/scene/mesh.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>

#include <assimp/config.h>
#include <assimp/matrix4x4.h>
#include <assimp/mesh.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "core/common/input_ranges.h"
#include "core/common/interrupt.h"
#include "core/scene/mesh_precheck.h"
#include "core/scene/mesh_sandbox.h"
#include "core/scene/mesh_sandbox_internal.h"

namespace cellpath::core {
namespace {

// What assimp 5.2 does with a COLLADA file, checked by tests/core/scene/mesh_test.cc:
//  - <unit meter="u"> becomes a uniform scale u in the root node's mTransformation (there is
//    no "UnitScaleFactor" metadata for COLLADA, and aiProcess_GlobalScale does not use it).
//  - <up_axis> Z_UP or X_UP is "converted to Y_UP" by a rotation multiplied into the same root
//    transformation, unless AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION is set.
// We follow rviz and MoveIt (URDF convention): a mesh is used in its file frame with its node
// matrices and its unit, never rotated for <up_axis>. So the up-axis conversion is switched
// off, the root transformation then holds only the unit, and every node matrix is applied by
// our own walk of the node tree (in double precision).
// assimp's error text as one short clause: whitespace collapsed, the full path replaced by the
// file name, no trailing period, at most kMaxReasonChars characters.
std::string BriefReason(const std::string& reason, const std::string& path,
                        const std::string& name) {
  constexpr std::size_t kMaxReasonChars = 160;
  std::string text = absl::StrReplaceAll(reason, {{path, name}});
  std::string brief;
  bool space = false;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = !brief.empty();
      continue;
    }
    if (space) brief.push_back(' ');
    space = false;
    brief.push_back(c);
  }
  while (!brief.empty() && (brief.back() == '.' || brief.back() == ':')) brief.pop_back();
  brief = absl::StrReplaceAll(brief, {{". ", "; "}});  // one sentence
  if (brief.size() > kMaxReasonChars) brief = brief.substr(0, kMaxReasonChars - 3) + "...";
  if (brief.empty()) brief = "unknown assimp error";
  return brief;
}

// " of mesh 'name'" for messages, or "" when the mesh has no name (STL, OBJ).
std::string OfMesh(const aiMesh& mesh) {
  return mesh.mName.length == 0 ? "" : absl::StrCat(" of mesh '", mesh.mName.C_Str(), "'");
}

Eigen::Affine3d FromAssimp(const aiMatrix4x4& m) {
  Eigen::Matrix<ai_real, 4, 4> M;  // widened once below (clang's -Wdouble-promotion)
  M << m.a1, m.a2, m.a3, m.a4,     //
      m.b1, m.b2, m.b3, m.b4,      //
      m.c1, m.c2, m.c3, m.c4,      //
      m.d1, m.d2, m.d3, m.d4;
  return Eigen::Affine3d(M.cast<double>());
}

// The double a float was most likely written as: the shortest decimal that rounds to it
// ("0.001" for 0.001f, not 0.0010000000475). assimp keeps COLLADA's unit as a float.
double ShortestDecimal(float value) {
  char text[32];
  for (int digits = 1; digits <= 9; ++digits) {
    std::snprintf(text, sizeof(text), "%.*g", digits, static_cast<double>(value));
    if (std::strtof(text, nullptr) == value) break;
  }
  return std::strtod(text, nullptr);
}

// The root transform of a COLLADA scene in assimp 5.2 with the up-axis turn off: the unit as a
// uniform scale. Its float unit is widened to the decimal the file states.
Eigen::Affine3d ColladaRootTransform(const aiMatrix4x4& m) {
  const bool uniform_scale = m.a1 == m.b2 && m.b2 == m.c3 && m.a2 == 0 && m.a3 == 0 && m.a4 == 0 &&
                             m.b1 == 0 && m.b3 == 0 && m.b4 == 0 && m.c1 == 0 && m.c2 == 0 &&
                             m.c4 == 0 && m.d1 == 0 && m.d2 == 0 && m.d3 == 0 && m.d4 == 1;
  if (!uniform_scale) return FromAssimp(m);
  return Eigen::Affine3d(Eigen::Scaling(ShortestDecimal(m.a1)));
}

// Appends the triangles of every mesh referenced by the node tree under `root`, each vertex
// mapped by X_out_root · (node matrices down to the mesh). A mesh instanced by several nodes is
// appended once per instance.
absl::Status AppendNodeTree(const aiScene& scene, const aiNode& root,
                            const Eigen::Affine3d& X_out_root, const std::string& name,
                            const MeshLoadOptions& options, TriangleMesh* out) {
  struct Pending {
    const aiNode* node;
    Eigen::Affine3d X_out_parent;
  };
  std::vector<Pending> stack;
  stack.push_back({&root, X_out_root});
  bool root_done = false;
  while (!stack.empty()) {
    Pending pending = std::move(stack.back());
    stack.pop_back();
    const aiNode& node = *pending.node;
    // The root's own matrix is the caller's to apply (it holds the COLLADA unit).
    const Eigen::Affine3d X_out_node =
        root_done ? Eigen::Affine3d(pending.X_out_parent * FromAssimp(node.mTransformation))
                  : pending.X_out_parent;
    root_done = true;
    if (!X_out_node.matrix().allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": node '", node.mName.C_Str(), "' has a non-finite transform"));
    }
    // A mirroring transform turns every triangle inside out; swap two corners to keep the
    // winding (and so the outward normal) of the file.
    const bool mirrored = X_out_node.linear().determinant() < 0;
    for (unsigned int k = 0; k < node.mNumMeshes; ++k) {
      if (node.mMeshes == nullptr || scene.mMeshes == nullptr ||
          node.mMeshes[k] >= scene.mNumMeshes) {
        continue;
      }
      const aiMesh* mesh = scene.mMeshes[node.mMeshes[k]];
      if (mesh == nullptr || mesh->mVertices == nullptr || mesh->mFaces == nullptr ||
          (mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) {
        continue;
      }
      const std::size_t offset = out->vertices.size();
      if (offset + mesh->mNumVertices > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
        return absl::InvalidArgumentError(
            absl::StrCat(name, ": more than ", std::numeric_limits<int>::max(), " vertices"));
      }
      // Node instancing multiplies a file's meshes: the caps hold for what comes out.
      if (offset + mesh->mNumVertices > options.max_vertices) {
        return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has more than ",
                                                       options.max_vertices,
                                                       " vertices, the most allowed"));
      }
      if (out->triangles.size() + mesh->mNumFaces > options.max_triangles) {
        return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has more than ",
                                                       options.max_triangles,
                                                       " triangles, the most allowed"));
      }
      out->vertices.reserve(offset + mesh->mNumVertices);
      for (unsigned int i = 0; i < mesh->mNumVertices; ++i) {
        const aiVector3D& v = mesh->mVertices[i];
        const Vector3 p_file(static_cast<double>(v.x), static_cast<double>(v.y),
                             static_cast<double>(v.z));
        const Vector3 p = X_out_node * p_file;
        if (!p_file.allFinite() || !p.allFinite()) {
          return absl::InvalidArgumentError(
              absl::StrFormat("%s: vertex %d%s overflows in metres: (%g, %g, %g) in the file", name,
                              i, OfMesh(*mesh), p_file.x(), p_file.y(), p_file.z()));
        }
        out->vertices.push_back(p);
      }
      out->triangles.reserve(out->triangles.size() + mesh->mNumFaces);
      for (unsigned int f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3 || face.mIndices == nullptr) continue;  // points, lines
        std::array<int, 3> triangle;
        for (int c = 0; c < 3; ++c) {
          if (face.mIndices[c] >= mesh->mNumVertices) {
            return absl::InvalidArgumentError(absl::StrCat(
                name, ": face ", f, OfMesh(*mesh), " has vertex index ", face.mIndices[c],
                ", but the mesh has ", mesh->mNumVertices, " vertices"));
          }
          triangle[c] = static_cast<int>(offset + face.mIndices[c]);
        }
        // After JoinIdenticalVertices a zero-area sliver may name one vertex twice; it has no
        // area to collide with and would only break edge-manifold checks.
        if (triangle[0] == triangle[1] || triangle[1] == triangle[2] ||
            triangle[2] == triangle[0]) {
          continue;
        }
        if (mirrored) std::swap(triangle[1], triangle[2]);
        out->triangles.push_back(triangle);
      }
    }
    for (unsigned int c = node.mNumChildren; c-- > 0;) {
      if (node.mChildren != nullptr && node.mChildren[c] != nullptr) {
        stack.push_back({node.mChildren[c], X_out_node});
      }
    }
  }
  return absl::OkStatus();
}

// Drops vertices no triangle uses (left by skipped faces), keeping the order of the others.
void RemoveUnusedVertices(TriangleMesh* mesh) {
  std::vector<int> new_index(mesh->vertices.size(), -1);
  for (const std::array<int, 3>& triangle : mesh->triangles) {
    for (int v : triangle) new_index[static_cast<std::size_t>(v)] = 0;
  }
  int count = 0;
  for (std::size_t i = 0; i < new_index.size(); ++i) {
    if (new_index[i] < 0) continue;
    mesh->vertices[static_cast<std::size_t>(count)] = mesh->vertices[i];
    new_index[i] = count++;
  }
  if (static_cast<std::size_t>(count) == mesh->vertices.size()) return;
  mesh->vertices.resize(static_cast<std::size_t>(count));
  for (std::array<int, 3>& triangle : mesh->triangles) {
    for (int& v : triangle) v = new_index[static_cast<std::size_t>(v)];
  }
}

absl::Status CheckOptions(const MeshLoadOptions& options, const std::string& name) {
  if (!std::isfinite(options.unit) || options.unit <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": options.unit must be finite and > 0, got ", options.unit));
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(options.scale[i]) || options.scale[i] == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          name, ": options.scale[", i, "] must be finite and nonzero, got ", options.scale[i]));
    }
  }
  if (options.max_bytes == 0 || options.max_vertices == 0 || options.max_triangles == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": options.max_bytes, max_vertices and max_triangles must be > 0"));
  }
  return absl::OkStatus();
}

// A binary STL (an 80-byte header and a facet count, which an ASCII STL would never hold as a
// NUL or a byte > 127) whose size is not 84 + 50 · count. assimp 5.2 takes an STL as binary only
// at the exact size, and otherwise as ASCII if it starts with "solid", so such a file comes back
// as "no facets" or "storage representation" errors; this says what is wrong with it.
// The mesh bytes: a file, or a buffer in memory (then `path` is assimp's memory file name).
struct MeshInput {
  std::string path;
  bool in_memory = false;
  std::string_view data;  // in_memory only
};

std::optional<std::string> BinaryStlSizeMismatch(const std::array<char, 84>& head,
                                                 std::uint64_t size);

std::optional<std::string> BinaryStlSizeMismatch(const MeshInput& input) {
  std::array<char, 84> head;
  if (input.in_memory) {
    if (input.data.size() < head.size()) return std::nullopt;
    std::memcpy(head.data(), input.data.data(), head.size());
    return BinaryStlSizeMismatch(head, input.data.size());
  }
  std::ifstream in(input.path, std::ios::binary);
  if (!in.read(head.data(), head.size())) return std::nullopt;
  in.seekg(0, std::ios::end);
  return BinaryStlSizeMismatch(head, static_cast<std::uint64_t>(in.tellg()));
}

std::optional<std::string> BinaryStlSizeMismatch(const std::array<char, 84>& head,
                                                 std::uint64_t size) {
  const bool binary = std::any_of(head.begin(), head.end(), [](char c) {
    return c == '\0' || static_cast<unsigned char>(c) > 127;
  });
  if (!binary) return std::nullopt;
  std::uint32_t count = 0;
  std::memcpy(&count, head.data() + 80, sizeof(count));  // little-endian, as STL is
  const std::uint64_t expected = 84 + 50 * static_cast<std::uint64_t>(count);
  if (size == expected) return std::nullopt;
  return absl::StrCat("binary STL header states ", count, " facets (", expected,
                      " bytes), but the file has ", size, " bytes (truncated or corrupt)");
}

absl::Status CannotRead(const std::string& name, MeshFormat format, const MeshInput& input,
                        const std::string& reason) {
  // assimp catches a std::bad_alloc of its loaders and reports its what().
  if (reason == "std::bad_alloc") {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": cannot read the mesh: it needs more memory than the parser may use"));
  }
  std::optional<std::string> stl_reason;
  if (format == MeshFormat::kStl) stl_reason = BinaryStlSizeMismatch(input);
  return absl::InvalidArgumentError(
      absl::StrCat(name, ": cannot read the mesh: ",
                   stl_reason ? *stl_reason : BriefReason(reason, input.path, name)));
}

// Checks the scene as the loader made it, before any post-processing step can weld a NaN
// vertex into another or drop an empty mesh.
absl::Status CheckRawScene(const aiScene& scene, const std::string& name, MeshFormat format,
                           const MeshInput& input) {
  bool any_polygon = false;
  for (unsigned int k = 0; scene.mMeshes != nullptr && k < scene.mNumMeshes; ++k) {
    const aiMesh* mesh = scene.mMeshes[k];
    if (mesh == nullptr || mesh->mVertices == nullptr) continue;
    for (unsigned int i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: vertex %d%s is not finite: (%g, %g, %g)", name, i, OfMesh(*mesh),
            static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)));
      }
    }
    for (unsigned int f = 0; f < mesh->mNumFaces && !any_polygon; ++f) {
      any_polygon = mesh->mFaces != nullptr && mesh->mFaces[f].mNumIndices >= 3;
    }
  }
  if (!any_polygon) {
    if (format == MeshFormat::kStl) {
      if (std::optional<std::string> reason = BinaryStlSizeMismatch(input)) {
        return absl::InvalidArgumentError(absl::StrCat(name, ": cannot read the mesh: ", *reason));
      }
    }
    return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has no triangles"));
  }
  return absl::OkStatus();
}

absl::StatusOr<TriangleMesh> Import(const MeshInput& input, const std::string& name,
                                    MeshFormat format, const MeshLoadOptions& options,
                                    const char* extension) {
  Assimp::Importer importer;  // its logger is assimp's default NullLogger; we never create one
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Only positions matter. Normals must go before JoinIdenticalVertices, or STL's per-face
  // normals keep every corner apart and no edge is shared.
  importer.SetPropertyInteger(
      AI_CONFIG_PP_RVC_FLAGS,
      aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_COLORS |
          aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
          aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS | aiComponent_MATERIALS);
  // SortByPType splits points and lines into meshes of their own, which the node walk skips.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, 0);
  // Read without post-processing first (no validation either, in a release build of assimp),
  // check the raw vertices, then weld and triangulate.
  const aiScene* raw_scene =
      input.in_memory
          ? importer.ReadFileFromMemory(input.data.data(), input.data.size(), 0, extension)
          : importer.ReadFile(input.path, 0);
  if (raw_scene == nullptr) {
    return CannotRead(name, format, input, importer.GetErrorString());
  }
  if (absl::Status raw = CheckRawScene(*importer.GetScene(), name, format, input); !raw.ok()) {
    return raw;
  }
  constexpr unsigned int kSteps = aiProcess_RemoveComponent | aiProcess_Triangulate |
                                  aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                                  aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ApplyPostProcessing(kSteps);
  if (scene == nullptr) return CannotRead(name, format, input, importer.GetErrorString());
  TriangleMesh mesh;
  mesh.source = name;
  if (scene->mRootNode != nullptr) {
    const aiMatrix4x4& root = scene->mRootNode->mTransformation;
    const Eigen::Affine3d X_file_root =
        format == MeshFormat::kCollada ? ColladaRootTransform(root) : FromAssimp(root);
    // Metres per file unit, then the URDF scale. COLLADA's unit is in the root matrix.
    Eigen::Affine3d X_out_root = Eigen::Affine3d(Eigen::Scaling(options.scale));
    if (format == MeshFormat::kCollada && !options.override_collada_unit) {
      const double unit = std::cbrt(X_file_root.linear().determinant());
      if (std::string v = RangeViolation(unit, kMeshUnitRange, kUnitM); !v.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(name, ": COLLADA <unit meter> (metres per file unit) ", v));
      }
      X_out_root = X_out_root * X_file_root;
    } else {
      X_out_root = X_out_root * Eigen::Scaling(options.unit);
      if (format != MeshFormat::kCollada) X_out_root = X_out_root * X_file_root;
    }
    absl::Status status =
        AppendNodeTree(*scene, *scene->mRootNode, X_out_root, name, options, &mesh);
    if (!status.ok()) return status;
  }
  if (mesh.triangles.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh has no triangles"));
  }
  RemoveUnusedVertices(&mesh);
  return mesh;
}

// Orients every triangle of a convex mesh that encloses the origin outward (its normal points
// away from the origin, as the triangle's centroid does).
void OrientOutward(TriangleMesh* mesh) {
  for (std::array<int, 3>& triangle : mesh->triangles) {
    const Vector3& a = mesh->vertices[static_cast<std::size_t>(triangle[0])];
    const Vector3& b = mesh->vertices[static_cast<std::size_t>(triangle[1])];
    const Vector3& c = mesh->vertices[static_cast<std::size_t>(triangle[2])];
    if ((b - a).cross(c - a).dot(a + b + c) < 0) std::swap(triangle[1], triangle[2]);
  }
}

}  // namespace

std::array<Vector3, 2> TriangleMesh::Bounds() const {
  if (vertices.empty()) return {Vector3::Zero(), Vector3::Zero()};
  Vector3 lower = vertices.front(), upper = vertices.front();
  for (const Vector3& p : vertices) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  return {lower, upper};
}

TriangleMesh TriangleMesh::Transformed(const Isometry3& X) const {
  TriangleMesh result;
  result.vertices.reserve(vertices.size());
  for (const Vector3& p : vertices) result.vertices.push_back(X * p);
  result.triangles = triangles;
  result.source = source;
  return result;
}

namespace {

// "<name>: <the interrupt's message>", keeping its code; OK when it has not fired.
absl::Status CheckInterrupt(const MeshLoadOptions& options, const std::string& name) {
  if (options.interrupt == nullptr) return absl::OkStatus();
  absl::Status status = options.interrupt->Check("mesh parse");
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(name, ": ", status.message()));
}

// The parse of a checked file or buffer: in `session`, in a session of options.sandbox, or here.
absl::StatusOr<TriangleMesh> Parse(const internal::MeshRequest& request, MeshFormat format,
                                   const char* extension, MeshSandbox::Session* session) {
  const std::string& name = request.name;
  if (absl::Status s = CheckInterrupt(request.options, name); !s.ok()) return s;
  if (session != nullptr) return internal::SessionAccess::Parse(*session, request);
  if (request.options.sandbox != nullptr) {
    MeshSandbox::Session own(*request.options.sandbox);
    return internal::SessionAccess::Parse(own, request);
  }
  // assimp's memory reader names the buffer AI_MEMORYIO_MAGIC_FILENAME.<hint>; messages get
  // `name` instead.
  const MeshInput input =
      request.in_memory
          ? MeshInput{absl::StrCat("$$$___magic___$$$.", extension), true, request.data}
          : MeshInput{request.path, false, {}};
  // assimp reports import errors through the importer, but a throw from deeper down (a
  // std::bad_alloc, a loader bug) must not leave core.
  try {
    return Import(input, name, format, request.options, request.in_memory ? extension : nullptr);
  } catch (const std::bad_alloc&) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": cannot read the mesh: it needs more memory than the parser may use"));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": cannot read the mesh: ", BriefReason(e.what(), input.path, name)));
  } catch (...) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": cannot read the mesh: unknown exception in assimp"));
  }
}

}  // namespace

namespace internal {

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options,
                                      MeshSandbox::Session* session) {
  namespace fs = std::filesystem;
  if (path.empty()) return absl::InvalidArgumentError("mesh file path is empty");
  const fs::path file(path);
  const std::string name = file.filename().string();
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (!fs::exists(status)) {
    return absl::NotFoundError(absl::StrCat(name, ": mesh file not found"));
  }
  if (!fs::is_regular_file(status)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": is not a regular file"));
  }
  const std::optional<MeshFormat> format = MeshFormatOfName(file.extension().string());
  if (!format) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": unsupported mesh format '",
                                                   file.extension().string(),
                                                   "', expected .stl, .obj, .ply or .dae"));
  }
  const std::uintmax_t size = fs::file_size(file, error);
  if (!error && size == 0) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh file is empty"));
  }
  if (absl::Status checked = CheckOptions(options, name); !checked.ok()) return checked;
  if (absl::Status checked = PrecheckMeshFile(path, name, *format, options); !checked.ok()) {
    return checked;
  }
  MeshRequest request;
  request.path = path;
  request.name = name;
  request.options = options;
  return Parse(request, *format, nullptr, session);
}

absl::StatusOr<TriangleMesh> LoadMeshFromMemory(std::string_view data, const std::string& name,
                                                const MeshLoadOptions& options,
                                                MeshSandbox::Session* session) {
  if (name.empty()) return absl::InvalidArgumentError("mesh name is empty");
  const std::string extension = std::filesystem::path(name).extension().string();
  const std::optional<MeshFormat> format = MeshFormatOfName(extension);
  if (!format) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": unsupported mesh format '", extension,
                                                   "', expected .stl, .obj, .ply or .dae"));
  }
  if (data.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": the mesh is empty"));
  if (absl::Status checked = CheckOptions(options, name); !checked.ok()) return checked;
  if (absl::Status checked = PrecheckMeshData(data, name, *format, options); !checked.ok()) {
    return checked;
  }
  MeshRequest request;
  request.in_memory = true;
  request.name = name;
  request.data = data;
  request.options = options;
  const std::string hint = extension.substr(1);
  return Parse(request, *format, hint.c_str(), session);
}

}  // namespace internal

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  return internal::LoadMesh(path, options, nullptr);
}

absl::StatusOr<TriangleMesh> LoadMeshFromMemory(std::string_view data, const std::string& name,
                                                const MeshLoadOptions& options) {
  return internal::LoadMeshFromMemory(data, name, options, nullptr);
}

TriangleMesh MakeBox(const Vector3& size) {
  assert((size.array() > 0).all() && size.allFinite());
  const Vector3 half = size / 2;
  TriangleMesh mesh;
  mesh.source = absl::StrFormat("box %g x %g x %g m", size.x(), size.y(), size.z());
  // Vertex i has coordinate +half[axis] where bit `axis` of i is set, -half[axis] otherwise.
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                               (i & 4) ? half.z() : -half.z());
  }
  for (int axis = 0; axis < 3; ++axis) {
    const int u = 1 << ((axis + 1) % 3), v = 1 << ((axis + 2) % 3);
    for (int side : {0, 1 << axis}) {
      mesh.triangles.push_back({side, side | u, side | u | v});
      mesh.triangles.push_back({side, side | u | v, side | v});
    }
  }
  OrientOutward(&mesh);
  return mesh;
}

TriangleMesh MakeCylinder(double radius, double length, int segments) {
  assert(radius > 0 && length > 0 && std::isfinite(radius) && std::isfinite(length));
  const int n = std::max(segments, 3);
  TriangleMesh mesh;
  mesh.source = absl::StrFormat("cylinder r %g m, length %g m", radius, length);
  mesh.vertices.reserve(static_cast<std::size_t>(2 * n + 2));
  for (int z_side = 0; z_side < 2; ++z_side) {
    const double z = z_side == 0 ? -length / 2 : length / 2;
    for (int i = 0; i < n; ++i) {
      const double angle = 2 * std::numbers::pi * i / n;
      mesh.vertices.emplace_back(radius * std::cos(angle), radius * std::sin(angle), z);
    }
  }
  const int bottom_centre = 2 * n, top_centre = 2 * n + 1;
  mesh.vertices.emplace_back(0, 0, -length / 2);
  mesh.vertices.emplace_back(0, 0, length / 2);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    mesh.triangles.push_back({i, j, n + j});
    mesh.triangles.push_back({i, n + j, n + i});
    mesh.triangles.push_back({bottom_centre, j, i});
    mesh.triangles.push_back({top_centre, n + i, n + j});
  }
  OrientOutward(&mesh);
  return mesh;
}

TriangleMesh MakeSphere(double radius, int segments) {
  assert(radius > 0 && std::isfinite(radius));
  const int n = std::max(segments, 3);   // around z
  const int rings = std::max(n / 2, 2);  // latitude bands from pole to pole
  TriangleMesh mesh;
  mesh.source = absl::StrFormat("sphere r %g m", radius);
  const int north = 0;
  mesh.vertices.emplace_back(0, 0, radius);
  for (int r = 1; r < rings; ++r) {
    const double polar = std::numbers::pi * r / rings;
    for (int i = 0; i < n; ++i) {
      const double azimuth = 2 * std::numbers::pi * i / n;
      mesh.vertices.emplace_back(radius * std::sin(polar) * std::cos(azimuth),
                                 radius * std::sin(polar) * std::sin(azimuth),
                                 radius * std::cos(polar));
    }
  }
  const int south = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, -radius);
  auto ring_vertex = [n](int r, int i) { return 1 + (r - 1) * n + i % n; };
  for (int i = 0; i < n; ++i) {
    mesh.triangles.push_back({north, ring_vertex(1, i), ring_vertex(1, i + 1)});
    for (int r = 1; r + 1 < rings; ++r) {
      mesh.triangles.push_back(
          {ring_vertex(r, i), ring_vertex(r + 1, i), ring_vertex(r + 1, i + 1)});
      mesh.triangles.push_back(
          {ring_vertex(r, i), ring_vertex(r + 1, i + 1), ring_vertex(r, i + 1)});
    }
    mesh.triangles.push_back({south, ring_vertex(rings - 1, i + 1), ring_vertex(rings - 1, i)});
  }
  OrientOutward(&mesh);
  return mesh;
}

}  // namespace cellpath::core
