#pragma once
// Hostile and broken mesh files, built in memory for the tests of the format checks, the
// mesh sandbox, cell loading and the server. Each is small unless said otherwise.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <string>

namespace cellpath::testing {

// The geometry library of a COLLADA file with one triangle (id "g").
inline std::string ColladaHead() {
  return "<?xml version=\"1.0\"?>\n"
         "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
         "<library_geometries><geometry id=\"g\"><mesh><source id=\"p\"><float_array id=\"pa\" "
         "count=\"9\">0 0 0 1 0 0 0 1 0</float_array><technique_common><accessor source=\"#pa\" "
         "count=\"3\" stride=\"3\"><param name=\"X\" type=\"float\"/><param name=\"Y\" "
         "type=\"float\"/><param name=\"Z\" type=\"float\"/></accessor></technique_common>"
         "</source><vertices id=\"v\"><input semantic=\"POSITION\" source=\"#p\"/></vertices>"
         "<triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>0 1 2"
         "</p></triangles></mesh></geometry></library_geometries>\n";
}

// The triangle inside `depth` nested <node>s (assimp recurses once per level: 8,000 overflow
// an 8 MB stack).
inline std::string NestedCollada(int depth) {
  std::string s = ColladaHead() + "<library_visual_scenes><visual_scene id=\"s\">\n";
  for (int i = 0; i < depth; ++i) s += "<node>";
  s += "<instance_geometry url=\"#g\"/>";
  for (int i = 0; i < depth; ++i) s += "</node>";
  s += "\n</visual_scene></library_visual_scenes><scene><instance_visual_scene url=\"#s\"/>"
       "</scene></COLLADA>\n";
  return s;
}

// Nodes n0..n(length-1) in a library, each instancing the one before (<instance_node>), and
// a scene instancing the last: nesting depth 4 in the XML, but assimp resolves the chain by
// recursion (50,000 links crash it) — the format checks cannot see it.
inline std::string InstanceChainCollada(int length) {
  std::string s = ColladaHead() +
                  "<library_nodes><node id=\"n0\"><instance_geometry url=\"#g\"/>"
                  "</node>\n";
  for (int i = 1; i < length; ++i) {
    s += "<node id=\"n" + std::to_string(i) + "\"><instance_node url=\"#n" + std::to_string(i - 1) +
         "\"/></node>\n";
  }
  s += "</library_nodes><library_visual_scenes><visual_scene id=\"s\"><node><instance_node "
       "url=\"#n" +
       std::to_string(length - 1) +
       "\"/></node></visual_scene></library_visual_scenes><scene><instance_visual_scene "
       "url=\"#s\"/></scene></COLLADA>\n";
  return s;
}

// As InstanceChainCollada, but each node instances the one before twice: 2^(levels-1)
// copies of the triangle from a file of a few kB (COLLADA's "billion laughs").
inline std::string InstanceFanCollada(int levels) {
  std::string s = ColladaHead() +
                  "<library_nodes><node id=\"n0\"><instance_geometry url=\"#g\"/>"
                  "</node>\n";
  for (int i = 1; i < levels; ++i) {
    const std::string before = "#n" + std::to_string(i - 1);
    s += "<node id=\"n" + std::to_string(i) + "\"><instance_node url=\"" + before +
         "\"/><instance_node url=\"" + before + "\"/></node>\n";
  }
  s += "</library_nodes><library_visual_scenes><visual_scene id=\"s\"><node><instance_node "
       "url=\"#n" +
       std::to_string(levels - 1) +
       "\"/></node></visual_scene></library_visual_scenes><scene><instance_visual_scene "
       "url=\"#s\"/></scene></COLLADA>\n";
  return s;
}

// The 38-byte PLY of the finding: no end_header (assimp 5.2 spins on it for ever).
inline std::string PlyWithoutEndHeader() { return "ply\nformat ascii 1.0\nelement vertex 3\n"; }

// A binary PLY header claiming `vertices` vertices and one face, followed by 40 bytes (the
// finding's 214-byte file claims 2^30 and allocates past 4 GB).
inline std::string PlyClaimingVertices(std::uint64_t vertices) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
         "property list uchar int vertex_indices\nend_header\n" +
         std::string(40, '\0');
}

// A binary little-endian PLY of one triangle; `count_type` is the face list's count type.
// `extra` bytes are appended (negative: that many cut off the end).
inline std::string BinaryPly(int extra = 0, const std::string& count_type = "uchar",
                             std::uint32_t list_count = 3) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty "
      "float y\nproperty float z\nelement face 1\nproperty list " +
      count_type + " int vertex_indices\nend_header\n";
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  const int count_bytes = count_type == "uchar" ? 1 : count_type == "ushort" ? 2 : 4;
  s.append(reinterpret_cast<const char*>(&list_count), static_cast<std::size_t>(count_bytes));
  const std::int32_t indices[3] = {0, 1, 2};
  s.append(reinterpret_cast<const char*>(indices), sizeof(indices));
  if (extra >= 0) {
    s.append(static_cast<std::size_t>(extra), '\0');
  } else {
    s.resize(s.size() - static_cast<std::size_t>(-extra));
  }
  return s;
}

// An ASCII PLY of one triangle (a valid file).
inline std::string AsciiPly() {
  return "ply\nformat ascii 1.0\ncomment a triangle\nelement vertex 3\nproperty float x\n"
         "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
         "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
}

// An OBJ triangle whose third corner is vertex `index` (1-based; 1,000,000,000 claims a
// billion vertices, 0 and -5 are out of range).
inline std::string ObjWithIndex(long long index) {
  return "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + std::to_string(index) + "\n";
}

// `polygons` times one convex polygon of `corners` vertices: assimp's triangulation is
// quadratic in them (20,000 corners: a second or more of CPU each; 8 of them from 1.4 MB).
inline std::string SlowObj(int corners = 20000, int polygons = 8) {
  std::string s;
  char line[64];
  for (int i = 0; i < corners; ++i) {
    const double a = 2 * std::numbers::pi * i / corners;
    std::snprintf(line, sizeof(line), "v %.6f %.6f 0\n", std::cos(a), std::sin(a));
    s += line;
  }
  std::string face = "f";
  for (int i = 1; i <= corners; ++i) {
    face += ' ';
    face += std::to_string(i);
  }
  face += "\n";
  for (int p = 0; p < polygons; ++p) s += face;
  return s;
}

// A binary STL with `facets` random unconnected triangles (seeded), 84 + 50 · facets bytes.
inline std::string RandomStl(std::uint32_t facets, std::uint32_t seed = 7) {
  std::string s(80, 'b');
  s.append(reinterpret_cast<const char*>(&facets), 4);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  for (std::uint32_t f = 0; f < facets; ++f) {
    const float x = u(rng), y = u(rng);
    const float record[12] = {0, 0, 1, x, y, 0, x + 0.01f, y, 0, x, y + 0.01f, 0};
    s.append(reinterpret_cast<const char*>(record), sizeof(record));
    s.append(2, '\0');
  }
  return s;
}

// A binary-looking STL header stating `facets` facets over `size` bytes in all.
inline std::string StlClaimingFacets(std::uint32_t facets, std::size_t size = 184) {
  std::string s(80, '\x01');
  s.append(reinterpret_cast<const char*>(&facets), 4);
  s.resize(size, '\0');
  return s;
}

}  // namespace cellpath::testing
