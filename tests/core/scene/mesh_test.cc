#include "core/scene/mesh.h"

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/string_view.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

bool Contains(absl::string_view text, absl::string_view part) {
  return text.find(part) != absl::string_view::npos;
}

// ---------------------------------------------------------------------------------------------
// Mesh properties used by several tests.

// Every edge is used by exactly two triangles, once in each direction (closed, consistently
// oriented). Returns a description of the first offending edge, or "" when closed.
std::string FirstOpenEdge(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const std::array<int, 3>& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) ++directed[{t[c], t[(c + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    const int reverse_count = reverse == directed.end() ? 0 : reverse->second;
    if (count != 1 || reverse_count != 1) {
      std::ostringstream out;
      out << "edge " << edge.first << "->" << edge.second << " used " << count << " times, reverse "
          << reverse_count << " times";
      return out.str();
    }
  }
  return "";
}

// Signed volume [m³] by the divergence theorem; positive for an outward-oriented closed mesh.
double SignedVolume(const TriangleMesh& mesh) {
  double six_volume = 0;
  for (const std::array<int, 3>& t : mesh.triangles) {
    const Vector3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vector3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vector3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6;
}

double DistanceToNearestVertex(const TriangleMesh& mesh, const Vector3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vector3& v : mesh.vertices) best = std::min(best, (v - p).norm());
  return best;
}

bool AllFinite(const TriangleMesh& mesh) {
  for (const Vector3& v : mesh.vertices) {
    if (!v.allFinite()) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Trap files, written at runtime.

struct Facet {
  std::array<float, 3> a, b, c;
};

// The unit tetrahedron, outward-oriented.
const std::vector<Facet> kTetrahedron = {
    {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
    {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
    {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}},
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
};

void AppendFloat(std::string* bytes, float value) {
  char raw[4];
  std::memcpy(raw, &value, 4);  // little-endian host, as STL is
  bytes->append(raw, 4);
}

std::string BinaryStl(const std::string& header, const std::vector<Facet>& facets) {
  std::string bytes = header.substr(0, 80);
  bytes.resize(80, ' ');
  const std::uint32_t count = static_cast<std::uint32_t>(facets.size());
  char raw[4];
  std::memcpy(raw, &count, 4);
  bytes.append(raw, 4);
  for (const Facet& f : facets) {
    for (int i = 0; i < 3; ++i) AppendFloat(&bytes, 0.0f);  // normal, ignored
    for (const std::array<float, 3>* p : {&f.a, &f.b, &f.c}) {
      for (float x : *p) AppendFloat(&bytes, x);
    }
    bytes.append(2, '\0');  // attribute byte count
  }
  return bytes;
}

std::string AsciiStl(const std::vector<Facet>& facets) {
  std::ostringstream out;
  out << "solid tetra\n";
  for (const Facet& f : facets) {
    out << "  facet normal 0 0 0\n    outer loop\n";
    for (const std::array<float, 3>* p : {&f.a, &f.b, &f.c}) {
      out << "      vertex " << (*p)[0] << " " << (*p)[1] << " " << (*p)[2] << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid tetra\n";
  return out.str();
}

// A COLLADA file with one triangle (mm) under two nested nodes, optional camera and light.
std::string Collada(const std::string& asset, bool camera_and_light = false) {
  std::string libraries;
  std::string extra_nodes;
  if (camera_and_light) {
    libraries = R"(
  <library_cameras><camera id="cam" name="cam"><optics><technique_common><perspective>
    <xfov>49</xfov><aspect_ratio>1.7</aspect_ratio><znear>0.1</znear><zfar>100</zfar>
  </perspective></technique_common></optics></camera></library_cameras>
  <library_lights><light id="lamp" name="lamp"><technique_common><point>
    <color>1 1 1</color></point></technique_common></light></library_lights>)";
    extra_nodes = R"(
    <node id="Camera" name="Camera"><matrix>1 0 0 7000 0 1 0 -6500 0 0 1 5300 0 0 0 1</matrix>
      <instance_camera url="#cam"/></node>
    <node id="Lamp" name="Lamp"><matrix>1 0 0 4000 0 1 0 1000 0 0 1 5900 0 0 0 1</matrix>
      <instance_light url="#lamp"/></node>)";
  }
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>)" +
         asset + R"(</asset>)" + libraries + R"(
  <library_geometries><geometry id="tri" name="tri"><mesh>
    <source id="tri-pos"><float_array id="tri-pos-array" count="9">0 0 0 10 0 0 0 20 0</float_array>
      <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="Scene" name="Scene">)" +
         extra_nodes + R"(
    <node id="outer" name="outer"><matrix>0 -1 0 100 1 0 0 0 0 0 1 0 0 0 0 1</matrix>
      <node id="inner" name="inner"><matrix>1 0 0 0 0 1 0 0 0 0 1 50 0 0 0 1</matrix>
        <instance_geometry url="#tri"/></node></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";
}

// The file's triangle (0,0,0), (10,0,0), (0,20,0) after the inner node (translate z 50) and the
// outer node (rotate +90° about z: x→y, y→−x; then translate x 100), in file units:
//   (0,0,0) → (0,0,50) → (100, 0, 50)
//   (10,0,0) → (10,0,50) → (100, 10, 50)
//   (0,20,0) → (0,20,50) → (80, 0, 50)
const std::array<Vector3, 3> kColladaTriangleInFileUnits = {
    Vector3(100, 0, 50), Vector3(100, 10, 50), Vector3(80, 0, 50)};

class MeshFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("cellpath_mesh_test_" + std::to_string(::getpid()));
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }

  std::string Write(const std::string& name, const std::string& bytes) {
    const fs::path path = directory_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path.string();
  }

  fs::path directory_;
};

void ExpectTetrahedron(const TriangleMesh& mesh, double unit) {
  EXPECT_EQ(mesh.vertices.size(), 4u) << "JoinIdenticalVertices must weld the corners";
  EXPECT_EQ(mesh.triangles.size(), 4u);
  EXPECT_EQ(FirstOpenEdge(mesh), "");
  EXPECT_NEAR(SignedVolume(mesh), unit * unit * unit / 6, 1e-12 * unit * unit * unit);
  const std::array<Vector3, 2> bounds = mesh.Bounds();
  EXPECT_TRUE(bounds[0].isApprox(Vector3::Zero()));
  EXPECT_TRUE(bounds[1].isApprox(Vector3::Constant(unit)));
}

TEST_F(MeshFileTest, BinaryStlWithSolidHeaderLoads) {
  // assimp 5.2 takes a file as binary when its size is exactly 84 + 50·count, before it looks
  // for "solid"; the header below would otherwise send it to the ASCII parser.
  const std::string path =
      Write("solid_header.stl", BinaryStl("solid exported by CAD", kTetrahedron));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectTetrahedron(*mesh, 1.0);
  EXPECT_EQ(mesh->source, "solid_header.stl");
}

TEST_F(MeshFileTest, BinaryStlLoadsWithUnit) {
  const std::string path = Write("plain.STL", BinaryStl("plain binary", kTetrahedron));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.unit = 0.001});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectTetrahedron(*mesh, 0.001);
}

TEST_F(MeshFileTest, AsciiStlLoads) {
  const std::string path = Write("ascii.stl", AsciiStl(kTetrahedron));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.unit = 0.001});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectTetrahedron(*mesh, 0.001);
}

TEST_F(MeshFileTest, ObjLoadsQuadsAndDropsPointsAndLines) {
  // A unit cube of outward quads, plus a line and a point far away that must not count.
  const std::string path = Write("cube.obj", R"(# cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
v 50 50 50
v 60 60 60
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
l 9 10
p 10
)");
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 12u);
  EXPECT_EQ(mesh->vertices.size(), 8u);
  EXPECT_EQ(FirstOpenEdge(*mesh), "");
  EXPECT_NEAR(SignedVolume(*mesh), 1.0, 1e-12);
  EXPECT_TRUE(mesh->Bounds()[1].isApprox(Vector3::Ones()));
}

TEST_F(MeshFileTest, PlyLoads) {
  const std::string path = Write("tetra.ply", R"(ply
format ascii 1.0
comment the unit tetrahedron in mm
element vertex 4
property float x
property float y
property float z
element face 4
property list uchar int vertex_indices
end_header
0 0 0
1000 0 0
0 1000 0
0 0 1000
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
)");
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.unit = 0.001});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectTetrahedron(*mesh, 1.0);
}

TEST_F(MeshFileTest, ColladaUnitAndNestedNodeMatricesAreApplied) {
  const std::string path =
      Write("mm.dae", Collada(R"(<unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis>)"));
  // The unit option is for formats that state none; COLLADA's own unit wins.
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.unit = 1000});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->vertices.size(), 3u);
  ASSERT_EQ(mesh->triangles.size(), 1u);
  for (int i = 0; i < 3; ++i) {
    const Vector3 expected = 0.001 * kColladaTriangleInFileUnits[static_cast<std::size_t>(i)];
    const Vector3& actual = mesh->vertices[static_cast<std::size_t>(mesh->triangles[0][i])];
    // Float-exact file values times the unit 0.001 (not the float 0.001f assimp holds).
    EXPECT_LT((actual - expected).norm(), 1e-16) << "vertex " << i << ": " << actual.transpose();
  }
}

TEST_F(MeshFileTest, ColladaWithoutUnitIsInMetres) {
  const std::string path = Write("m.dae", Collada("<up_axis>Y_UP</up_axis>"));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->triangles.size(), 1u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(mesh->vertices[static_cast<std::size_t>(mesh->triangles[0][i])],
              kColladaTriangleInFileUnits[static_cast<std::size_t>(i)]);
  }
}

TEST_F(MeshFileTest, ColladaUnitCanBeOverridden) {
  const std::string path = Write(
      "wrong_unit.dae", Collada(R"(<unit name="inch" meter="0.0254"/><up_axis>Z_UP</up_axis>)"));
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(path, {.unit = 0.001, .override_collada_unit = true});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->triangles.size(), 1u);
  for (int i = 0; i < 3; ++i) {
    const Vector3 expected = 0.001 * kColladaTriangleInFileUnits[static_cast<std::size_t>(i)];
    EXPECT_LT((mesh->vertices[static_cast<std::size_t>(mesh->triangles[0][i])] - expected).norm(),
              1e-15);
  }
}

TEST_F(MeshFileTest, ColladaUpAxisIsNotApplied) {
  // assimp would rotate Z_UP and X_UP files to Y_UP; rviz and MoveIt use the file frame, so do
  // we: the three files give the same vertices.
  std::vector<TriangleMesh> meshes;
  for (const char* axis : {"X_UP", "Y_UP", "Z_UP"}) {
    const std::string path =
        Write(std::string(axis) + ".dae", Collada(std::string("<up_axis>") + axis + "</up_axis>"));
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
    ASSERT_TRUE(mesh.ok()) << axis << ": " << mesh.status();
    meshes.push_back(*std::move(mesh));
  }
  for (const TriangleMesh& mesh : meshes) {
    EXPECT_EQ(mesh.vertices, meshes[1].vertices) << mesh.source;
    EXPECT_EQ(mesh.Bounds()[0], Vector3(80, 0, 50)) << mesh.source;
  }
}

TEST_F(MeshFileTest, ColladaCameraAndLightAreIgnored) {
  const std::string path = Write("scene.dae", Collada("<up_axis>Z_UP</up_axis>", true));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->vertices.size(), 3u);
  EXPECT_EQ(mesh->triangles.size(), 1u);
  const std::array<Vector3, 2> bounds = mesh->Bounds();
  EXPECT_EQ(bounds[0], Vector3(80, 0, 50));
  EXPECT_EQ(bounds[1], Vector3(100, 10, 50));
}

TEST_F(MeshFileTest, ScaleIsAppliedAfterUnit) {
  const std::string path = Write("scaled.stl", BinaryStl("x", kTetrahedron));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.unit = 0.5, .scale = Vector3(1, 2, 3)});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_TRUE(mesh->Bounds()[1].isApprox(Vector3(0.5, 1.0, 1.5)));
  EXPECT_NEAR(SignedVolume(*mesh), 0.5 * 1.0 * 1.5 / 6, 1e-12);
}

TEST_F(MeshFileTest, MirroringScaleKeepsTrianglesOutward) {
  const std::string path = Write("mirrored.stl", BinaryStl("x", kTetrahedron));
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, {.scale = Vector3(-1, 1, 1)});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->Bounds()[0], Vector3(-1, 0, 0));
  EXPECT_EQ(FirstOpenEdge(*mesh), "");
  EXPECT_NEAR(SignedVolume(*mesh), 1.0 / 6, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Errors: code and a message fragment; never a crash or a throw.

struct ErrorCase {
  const char* name;
  const char* file_name;  // nullptr: do not write the file
  std::string bytes;
  absl::StatusCode code;
  const char* message_part;
  MeshLoadOptions options = {};
};
void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class MeshErrorTest : public MeshFileTest, public ::testing::WithParamInterface<ErrorCase> {};

TEST_P(MeshErrorTest, FailsWithCodeAndMessage) {
  const ErrorCase& c = GetParam();
  const std::string path =
      c.file_name == nullptr ? (directory_ / "absent.stl").string() : Write(c.file_name, c.bytes);
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path, c.options);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), c.code) << mesh.status();
  EXPECT_TRUE(Contains(mesh.status().message(), c.message_part)) << mesh.status();
  const std::string file_name = c.file_name == nullptr ? "absent.stl" : c.file_name;
  EXPECT_TRUE(Contains(mesh.status().message(), file_name)) << mesh.status();
  // One sentence naming the file, not the full path, and no assimp multi-line dump.
  EXPECT_FALSE(Contains(mesh.status().message(), directory_.string())) << mesh.status();
  EXPECT_FALSE(Contains(mesh.status().message(), "\n")) << mesh.status();
  EXPECT_LT(mesh.status().message().size(), 300u) << mesh.status();
}

std::string Truncated(std::string bytes, std::size_t drop) {
  bytes.resize(bytes.size() - drop);
  return bytes;
}

std::string Garbage(std::size_t size) {
  std::string bytes(size, '\0');
  std::uint32_t state = 12345;
  for (char& b : bytes) {
    state = state * 1664525u + 1013904223u;
    b = static_cast<char>(state >> 24);
  }
  return bytes;
}

const std::vector<Facet> kNanTetrahedron = {
    {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
    {{0, 0, 0}, {1, 0, 0}, {0, 0, std::numeric_limits<float>::quiet_NaN()}},
};
const std::vector<Facet> kInfTetrahedron = {
    {{0, 0, 0}, {0, std::numeric_limits<float>::infinity(), 0}, {1, 0, 0}},
};

constexpr absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;

INSTANTIATE_TEST_SUITE_P(
    Errors, MeshErrorTest,
    ::testing::Values(
        ErrorCase{"MissingFile", nullptr, "", absl::StatusCode::kNotFound, "not found"},
        ErrorCase{"EmptyFile", "empty.stl", "", kInvalid, "empty"},
        ErrorCase{"EmptyCollada", "empty.dae", "", kInvalid, "empty"},
        ErrorCase{"TruncatedBinaryStl", "truncated.stl",
                  Truncated(BinaryStl("binary", kTetrahedron), 30), kInvalid,
                  "cannot read the mesh: binary STL header states 4 facets (284 bytes), but the "
                  "file has 254 bytes (truncated or corrupt)"},
        ErrorCase{"TruncatedBinaryStlWithSolidHeader", "truncated_solid.stl",
                  Truncated(BinaryStl("solid", kTetrahedron), 30), kInvalid,
                  "binary STL header states 4 facets (284 bytes), but the file has 254 bytes"},
        ErrorCase{"BinaryStlWithTrailingBytes", "trailing.stl",
                  BinaryStl("binary", kTetrahedron) + "xyz", kInvalid,
                  "states 4 facets (284 bytes), but the file has 287 bytes"},
        ErrorCase{"HeaderOnlyStl", "header.stl", std::string(40, 'x'), kInvalid, "cannot read"},
        ErrorCase{"GarbageStl", "garbage.stl", Garbage(1000), kInvalid, "cannot read"},
        ErrorCase{"GarbageObj", "garbage.obj", Garbage(1000), kInvalid, "no triangles"},
        ErrorCase{"GarbagePly", "garbage.ply", Garbage(1000), kInvalid,
                  "line 1: a PLY file starts with a line 'ply'"},
        ErrorCase{"GarbageCollada", "garbage.dae", Garbage(1000), kInvalid, "cannot read"},
        ErrorCase{"TruncatedCollada", "truncated.dae",
                  Truncated(Collada("<up_axis>Z_UP</up_axis>"), 400), kInvalid, "cannot read"},
        ErrorCase{"BinaryStlWithNoFacets", "no_facets.stl", BinaryStl("binary", {}), kInvalid,
                  "cannot read the mesh: STL: file is empty; There are no facets defined"},
        ErrorCase{"AsciiStlWithNoFacets", "no_facets_ascii.stl", "solid x\nendsolid x\n", kInvalid,
                  "no_facets_ascii.stl: the mesh has no triangles"},
        ErrorCase{"ObjWithOnlyLinesAndPoints", "lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\np 1\n",
                  kInvalid, "no triangles"},
        ErrorCase{"NanVertex", "nan.stl", BinaryStl("binary", kNanTetrahedron), kInvalid,
                  "nan.stl: vertex 5 is not finite: (0, 0, nan)"},
        ErrorCase{"NanVertexInOnlyTriangle", "nan1.stl",
                  BinaryStl("binary", {{{0, 0, 0}, {0, 1, 0}, {std::nanf(""), 0, 0}}}), kInvalid,
                  "not finite"},
        ErrorCase{"NanVertexInObj", "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", kInvalid,
                  "not finite"},
        ErrorCase{"InfVertex", "inf.stl", BinaryStl("binary", kInfTetrahedron), kInvalid,
                  "not finite"},
        ErrorCase{"ColladaZeroUnit", "zero_unit.dae",
                  Collada(R"(<unit meter="0"/><up_axis>Z_UP</up_axis>)"), kInvalid,
                  "zero_unit.dae: COLLADA <unit meter> (metres per file unit) must be > 0, got 0"},
        ErrorCase{"ColladaNegativeUnit", "negative_unit.dae",
                  Collada(R"(<unit meter="-0.001"/><up_axis>Z_UP</up_axis>)"), kInvalid,
                  "must be > 0, got -0.001"},
        ErrorCase{"ColladaHugeUnit", "huge_unit.dae",
                  Collada(R"(<unit meter="1e9"/><up_axis>Z_UP</up_axis>)"), kInvalid,
                  "huge_unit.dae: COLLADA <unit meter> (metres per file unit) must be within"},
        ErrorCase{"ColladaTinyUnit", "tiny_unit.dae",
                  Collada(R"(<unit meter="1e-9"/><up_axis>Z_UP</up_axis>)"), kInvalid,
                  "tiny_unit.dae: COLLADA <unit meter> (metres per file unit) must be within"},
        ErrorCase{"UnsupportedFormat", "part.step", "ISO-10303-21;", kInvalid,
                  "unsupported mesh format '.step'"},
        ErrorCase{"NoExtension", "part", "solid x\nendsolid x\n", kInvalid, "unsupported"},
        ErrorCase{"ZeroUnit",
                  "unit.stl",
                  BinaryStl("b", kTetrahedron),
                  kInvalid,
                  "options.unit must be finite and > 0, got 0",
                  {.unit = 0}},
        ErrorCase{"NanScale",
                  "scale.stl",
                  BinaryStl("b", kTetrahedron),
                  kInvalid,
                  "options.scale[1] must be finite and nonzero",
                  {.scale = Vector3(1, std::nan(""), 1)}}),
    [](const ::testing::TestParamInfo<ErrorCase>& case_info) {
      return std::string(case_info.param.name);
    });

TEST_F(MeshFileTest, DirectoryIsInvalidArgument) {
  fs::create_directories(directory_ / "folder.stl");
  absl::StatusOr<TriangleMesh> mesh = LoadMesh((directory_ / "folder.stl").string());
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), kInvalid);
  EXPECT_TRUE(Contains(mesh.status().message(), "folder.stl: is not a regular file"));
}

TEST_F(MeshFileTest, RandomlyCorruptedFilesFailCleanly) {
  // Byte flips in each format: a clean load or InvalidArgument, never a crash.
  const std::vector<std::pair<std::string, std::string>> files = {
      {"c.stl", BinaryStl("binary", kTetrahedron)},
      {"c_ascii.stl", AsciiStl(kTetrahedron)},
      {"c.dae", Collada("<unit meter=\"0.001\"/><up_axis>Z_UP</up_axis>", true)},
      {"c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"},
  };
  std::uint32_t state = 99;
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return state >> 8;
  };
  for (const auto& [name, valid] : files) {
    for (int trial = 0; trial < 100; ++trial) {
      std::string bytes = valid;
      for (int e = 0; e < 1 + static_cast<int>(next() % 4); ++e) {
        bytes[next() % bytes.size()] = static_cast<char>(next());
      }
      absl::StatusOr<TriangleMesh> mesh = LoadMesh(Write(name, bytes));
      if (mesh.ok()) {
        EXPECT_TRUE(AllFinite(*mesh)) << name;
        EXPECT_FALSE(mesh->triangles.empty()) << name;
        for (const std::array<int, 3>& t : mesh->triangles) {
          for (int v : t) {
            ASSERT_GE(v, 0);
            ASSERT_LT(static_cast<std::size_t>(v), mesh->vertices.size());
          }
        }
      } else {
        EXPECT_EQ(mesh.status().code(), kInvalid) << name << ": " << mesh.status();
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Primitives, Bounds, Transformed.

TEST(MeshTest, BoxIsClosedOutwardAndCentred) {
  const TriangleMesh box = MakeBox(Vector3(0.1, 0.2, 0.4));
  EXPECT_EQ(box.vertices.size(), 8u);
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_EQ(FirstOpenEdge(box), "");
  EXPECT_NEAR(SignedVolume(box), 0.1 * 0.2 * 0.4, 1e-15);
  const std::array<Vector3, 2> bounds = box.Bounds();
  EXPECT_TRUE(bounds[0].isApprox(Vector3(-0.05, -0.1, -0.2)));
  EXPECT_TRUE(bounds[1].isApprox(Vector3(0.05, 0.1, 0.2)));
}

TEST(MeshTest, CylinderIsClosedOutwardAlongZ) {
  const double r = 0.05, length = 0.3;
  const int segments = 64;
  const TriangleMesh cylinder = MakeCylinder(r, length, segments);
  EXPECT_EQ(FirstOpenEdge(cylinder), "");
  // The inscribed prism: n/2·r²·sin(2π/n)·length.
  const double prism = segments / 2.0 * r * r * std::sin(2 * std::numbers::pi / segments) * length;
  EXPECT_NEAR(SignedVolume(cylinder), prism, 1e-12);
  const std::array<Vector3, 2> bounds = cylinder.Bounds();
  EXPECT_NEAR(bounds[0].z(), -length / 2, 1e-15);
  EXPECT_NEAR(bounds[1].z(), length / 2, 1e-15);
  EXPECT_NEAR(bounds[1].x(), r, 1e-15);
  EXPECT_NEAR(bounds[0].x(), -r, 1e-15);
  for (const Vector3& v : cylinder.vertices) {
    EXPECT_LE(v.head<2>().norm(), r * (1 + 1e-12));
  }
  EXPECT_EQ(FirstOpenEdge(MakeCylinder(r, length, 1)), "") << "segments clamp to 3";
}

TEST(MeshTest, SphereIsClosedOutward) {
  const double r = 0.2;
  for (int segments : {3, 4, 7, 24, 48}) {
    const TriangleMesh sphere = MakeSphere(r, segments);
    EXPECT_EQ(FirstOpenEdge(sphere), "") << segments;
    const double volume = SignedVolume(sphere);
    EXPECT_GT(volume, 0) << segments;
    EXPECT_LT(volume, 4.0 / 3 * std::numbers::pi * r * r * r) << segments;
    for (const Vector3& v : sphere.vertices) EXPECT_NEAR(v.norm(), r, 1e-15);
  }
  const double volume = SignedVolume(MakeSphere(r, 96));
  EXPECT_NEAR(volume, 4.0 / 3 * std::numbers::pi * r * r * r, 0.01 * volume);
  const std::array<Vector3, 2> bounds = MakeSphere(r).Bounds();
  EXPECT_NEAR(bounds[1].z(), r, 1e-15);
  EXPECT_NEAR(bounds[0].z(), -r, 1e-15);
}

TEST(MeshTest, BoundsOfEmptyMeshAreZero) {
  const std::array<Vector3, 2> bounds = TriangleMesh{}.Bounds();
  EXPECT_EQ(bounds[0], Vector3::Zero());
  EXPECT_EQ(bounds[1], Vector3::Zero());
}

TEST(MeshTest, TransformedMapsEveryVertexAndKeepsTriangles) {
  const TriangleMesh box = MakeBox(Vector3(1, 2, 3));
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3::UnitZ()).toRotationMatrix();
  X.translation() = Vector3(10, 0, 0);
  const TriangleMesh moved = box.Transformed(X);
  ASSERT_EQ(moved.vertices.size(), box.vertices.size());
  for (std::size_t i = 0; i < box.vertices.size(); ++i) {
    EXPECT_TRUE(moved.vertices[i].isApprox(X * box.vertices[i]));
  }
  EXPECT_EQ(moved.triangles, box.triangles);
  EXPECT_EQ(moved.source, box.source);
  const std::array<Vector3, 2> bounds = moved.Bounds();
  EXPECT_TRUE(bounds[0].isApprox(Vector3(9, -0.5, -1.5)));
  EXPECT_TRUE(bounds[1].isApprox(Vector3(11, 0.5, 1.5)));
  EXPECT_NEAR(SignedVolume(moved), 6, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Real third-party fixtures (../shared/fixtures) and the project's own meshes.

const fs::path kFixtures = fs::path(CELLPATH_SHARED_DIR) / "fixtures";
const fs::path kIrb2400Meshes = kFixtures / "robots/abb_irb2400_support/meshes/irb2400";
const fs::path kPuzzlePiece = kFixtures / "workcells/puzzle_piece";

#define SKIP_UNLESS_EXISTS(path)                                                        \
  if (!fs::exists(path)) {                                                              \
    GTEST_SKIP() << (path).string() << " is absent (the shared fixtures are not here)"; \
  }

std::vector<fs::path> FilesWithExtension(const fs::path& folder, const std::string& extension) {
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == extension) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

void ExpectPlausibleLinkSize(const TriangleMesh& mesh) {
  const std::array<Vector3, 2> bounds = mesh.Bounds();
  const double extent = (bounds[1] - bounds[0]).maxCoeff();
  EXPECT_GT(extent, 0.02) << mesh.source << " is too small to be in metres";
  EXPECT_LT(extent, 1.5) << mesh.source << " is too large to be in metres";
  EXPECT_TRUE(AllFinite(mesh)) << mesh.source;
}

TEST(MeshFixtureTest, Irb2400CollisionStlsLoadInMetres) {
  SKIP_UNLESS_EXISTS(kIrb2400Meshes);
  const std::vector<fs::path> files = FilesWithExtension(kIrb2400Meshes / "collision", ".stl");
  EXPECT_EQ(files.size(), 8u);
  for (const fs::path& file : files) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(file.string());
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_GT(mesh->triangles.size(), 50u) << file;
    ExpectPlausibleLinkSize(*mesh);
  }
}

TEST(MeshFixtureTest, Irb2400VisualDaesLoadInMetres) {
  SKIP_UNLESS_EXISTS(kIrb2400Meshes);
  const std::vector<fs::path> files = FilesWithExtension(kIrb2400Meshes / "visual", ".dae");
  EXPECT_EQ(files.size(), 7u);
  for (const fs::path& file : files) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(file.string());
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_GT(mesh->triangles.size(), 200u) << file;
    ExpectPlausibleLinkSize(*mesh);  // the camera and lamp nodes 5–9 m away are not in it
  }
}

TEST(MeshFixtureTest, Irb2400VisualVertexIsInTheFileFrame) {
  SKIP_UNLESS_EXISTS(kIrb2400Meshes);
  // link_1.dae: <unit meter="1"/>, <up_axis>Z_UP</up_axis>, node Link_1 has the identity
  // matrix, and the first position is (0.01267552, 0.258, 0.6040398). Expected in metres,
  // unrotated; assimp's Z_UP→Y_UP turn would have put it at (0.01267552, 0.6040398, -0.258).
  absl::StatusOr<TriangleMesh> mesh = LoadMesh((kIrb2400Meshes / "visual/link_1.dae").string());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_LT(DistanceToNearestVertex(*mesh, Vector3(0.01267552, 0.258, 0.6040398)), 1e-7);
  EXPECT_GT(DistanceToNearestVertex(*mesh, Vector3(0.01267552, 0.6040398, -0.258)), 1e-3);
  // Link 1 spans the first joint: it reaches up to the shoulder axis at z ≈ 0.615 m.
  const std::array<Vector3, 2> bounds = mesh->Bounds();
  EXPECT_GT(bounds[1].z(), 0.6);
  EXPECT_LT(bounds[0].z(), 0.3);
}

TEST(MeshFixtureTest, Irb2400VisualAndCollisionBoundsMatch) {
  SKIP_UNLESS_EXISTS(kIrb2400Meshes);
  // Pairs as irb2400.urdf uses them (link_2's collision mesh is link_2_whole.stl).
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"base_link", "base_link"}, {"link_1", "link_1"}, {"link_2", "link_2_whole"},
      {"link_3", "link_3"},       {"link_4", "link_4"}, {"link_5", "link_5"},
      {"link_6", "link_6"}};
  for (const auto& [visual_name, collision_name] : pairs) {
    absl::StatusOr<TriangleMesh> visual =
        LoadMesh((kIrb2400Meshes / "visual" / (visual_name + ".dae")).string());
    absl::StatusOr<TriangleMesh> collision =
        LoadMesh((kIrb2400Meshes / "collision" / (collision_name + ".stl")).string());
    ASSERT_TRUE(visual.ok()) << visual.status();
    ASSERT_TRUE(collision.ok()) << collision.status();
    const std::array<Vector3, 2> v = visual->Bounds(), c = collision->Bounds();
    const double size = (v[1] - v[0]).maxCoeff();
    // A convex-ish collision hull around the visual shape: corners within 15 % of the size.
    EXPECT_LT((v[0] - c[0]).cwiseAbs().maxCoeff(), 0.15 * size)
        << visual_name << " min " << v[0].transpose() << " vs " << c[0].transpose();
    EXPECT_LT((v[1] - c[1]).cwiseAbs().maxCoeff(), 0.15 * size)
        << visual_name << " max " << v[1].transpose() << " vs " << c[1].transpose();
  }
}

TEST(MeshFixtureTest, PuzzleBentIsInItsRawVertexFrame) {
  SKIP_UNLESS_EXISTS(kPuzzlePiece);
  // No <unit> (so metres) and Y_UP (assimp's target axis, so no turn either way): the
  // vertices are the file's. Its first position is (-0.0504625, 0, 0.0458866).
  absl::StatusOr<TriangleMesh> mesh = LoadMesh((kPuzzlePiece / "puzzle_bent.dae").string());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_LT(DistanceToNearestVertex(*mesh, Vector3(-0.0504625, 0, 0.0458866)), 1e-7);
  ExpectPlausibleLinkSize(*mesh);
  // The grinding path puzzle_bent.csv (mm, same frame) runs along the part: its first point
  // (78.9071, 0, 23.7139) mm lies within the part's bounds grown by 5 mm.
  const std::array<Vector3, 2> bounds = mesh->Bounds();
  const Vector3 p = Vector3(78.9071, 0, 23.7139) / 1000;
  EXPECT_TRUE((p.array() >= bounds[0].array() - 0.005).all() &&
              (p.array() <= bounds[1].array() + 0.005).all())
      << p.transpose() << " outside " << bounds[0].transpose() << " .. " << bounds[1].transpose();
}

TEST(MeshFixtureTest, PuzzleMountAndGrinderLoad) {
  SKIP_UNLESS_EXISTS(kPuzzlePiece);
  for (const char* name : {"puzzle_mount.stl", "grinder_visual.dae", "grinder_collision.dae"}) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh((kPuzzlePiece / name).string());
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    ExpectPlausibleLinkSize(*mesh);
  }
}

TEST(MeshFixtureTest, GrinderNodeTranslationIsApplied) {
  SKIP_UNLESS_EXISTS(kPuzzlePiece);
  // grinder_visual.dae: node "node" has matrix translate (0, 0, 0.1); its first position is
  // (0.02413338, 0.01784878, -0.120532), so it must appear at z = -0.020532 m.
  absl::StatusOr<TriangleMesh> mesh = LoadMesh((kPuzzlePiece / "grinder_visual.dae").string());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_LT(DistanceToNearestVertex(*mesh, Vector3(0.02413338, 0.01784878, -0.020532)), 1e-7);
  EXPECT_GT(DistanceToNearestVertex(*mesh, Vector3(0.02413338, 0.01784878, -0.120532)), 1e-3);
}

TEST(MeshFixtureTest, ProjectMeshesAreClosedAndOutward) {
  const fs::path meshes = fs::path(CELLPATH_SOURCE_DIR) / "meshes";
  int count = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(meshes)) {
    if (entry.path().extension() != ".stl") continue;
    ++count;
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(entry.path().string());
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(FirstOpenEdge(*mesh), "") << entry.path();
    EXPECT_GT(SignedVolume(*mesh), 0) << entry.path();
    ExpectPlausibleLinkSize(*mesh);
  }
  EXPECT_GE(count, 10);  // kr6_r900 (8) and tools (2), at least
}

}  // namespace
}  // namespace cellpath::core
