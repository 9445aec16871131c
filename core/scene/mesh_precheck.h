#pragma once
/// Cheap checks of a mesh file's bytes before any parser reads them, so that most hostile or
/// broken files are refused at once, in the calling process, without assimp (which has no
/// limits of its own) and without a worker process (core/scene/mesh_sandbox.h). LoadMesh and
/// LoadMeshFromMemory run them first. They read the head of the file and, for COLLADA and for
/// binary PLY with lists, make one buffered pass over it; their memory is a fixed buffer.
///
/// Rules, each refusal an InvalidArgumentError "<name>: <where>: <rule>" (where: a line of a
/// PLY header or COLLADA file, or a byte offset):
/// - Every format: at most MeshLoadOptions::max_bytes bytes.
/// - STL: a file of exactly 84 + 50 · n bytes (n the count at byte 80) is binary, with n at
///   most max_triangles; any other file must be ASCII (start with "solid").
/// - PLY: the first line is "ply"; the header has a `format` line (ascii, binary_little_endian
///   or binary_big_endian), `element`, `property` (known types; list counts of an integer
///   type), `comment` and `obj_info` lines, and ends with an `end_header` line within the first
///   kMaxPlyHeaderBytes bytes; element counts are whole numbers, the vertex count at most
///   max_vertices and the face count at most max_triangles. The counts agree with the size:
///   binary elements fill the file exactly (lists walked one by one, each list count checked);
///   an ASCII body has at least 2 bytes per value (a digit and a separator).
/// - COLLADA: elements are nested at most kMaxXmlDepth deep (a scan that skips comments,
///   CDATA, processing instructions, the DOCTYPE and quoted attribute values).
/// - OBJ: the size cap only.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "core/scene/mesh.h"

namespace cellpath::core {

enum class MeshFormat { kStl, kObj, kPly, kCollada };

/// The format of a file name's extension (case-insensitive): .stl, .obj, .ply, .dae.
std::optional<MeshFormat> MeshFormatOfName(std::string_view name);

/// A PLY header must end (its end_header line) within this many bytes.
inline constexpr std::size_t kMaxPlyHeaderBytes = std::size_t{64} << 10;
/// Deepest nesting of XML elements in a COLLADA file (assimp recurses per level; a real
/// scene nests a few dozen deep).
inline constexpr int kMaxXmlDepth = 256;

/// Checks the bytes of a mesh file; `name` names it in messages.
absl::Status PrecheckMeshData(std::string_view data, const std::string& name, MeshFormat format,
                              const MeshLoadOptions& options);

/// As PrecheckMeshData, reading the file at `path` (which must be a regular file).
/// @returns also InvalidArgumentError when the file cannot be read.
absl::Status PrecheckMeshFile(const std::string& path, const std::string& name, MeshFormat format,
                              const MeshLoadOptions& options);

}  // namespace cellpath::core
