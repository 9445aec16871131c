// The format checks before any parse (core/scene/mesh_precheck.h): each rule refuses its
// hostile file, naming the mesh, where and the rule, without assimp; the repository's meshes
// and valid files of every format pass. LoadMesh / LoadMeshFromMemory run them (the first
// tests call those: the in-process parse would hang, crash or exhaust the test otherwise).

#include "core/scene/mesh_precheck.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/scene/mesh.h"
#include "tests/core/scene/hostile_meshes.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;
using testing::BinaryPly;

::testing::AssertionResult Refused(const absl::Status& status, const std::string& fragment) {
  if (status.code() != absl::StatusCode::kInvalidArgument) {
    return ::testing::AssertionFailure() << "not INVALID_ARGUMENT: " << status;
  }
  if (status.message().find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "no '" << fragment << "' in: " << status;
  }
  return ::testing::AssertionSuccess();
}

absl::Status Check(const std::string& data, const std::string& name,
                   const MeshLoadOptions& options = {}) {
  return PrecheckMeshData(data, name, *MeshFormatOfName(name), options);
}

// The findings of issue 10, through the in-process loader: each is refused before assimp sees
// it (a PLY without end_header spun for ever, 8,000 nested COLLADA nodes crashed, a PLY
// claiming 2^30 vertices allocated past 4 GB).
TEST(MeshPrecheckTest, TheFindingsAreRefusedBeforeAnyParse) {
  EXPECT_EQ(testing::PlyWithoutEndHeader().size(), 38u);
  EXPECT_TRUE(Refused(LoadMeshFromMemory(testing::PlyWithoutEndHeader(), "wedge.ply").status(),
                      "wedge.ply: line 4: the PLY header ends without an end_header line"));
  EXPECT_TRUE(Refused(LoadMeshFromMemory(testing::NestedCollada(8000), "deep.dae").status(),
                      "deep.dae: line 5: XML elements nested more than 256 deep"));
  EXPECT_TRUE(Refused(LoadMeshFromMemory(testing::NestedCollada(100000), "deeper.dae").status(),
                      "XML elements nested more than 256 deep"));
  const std::string huge = testing::PlyClaimingVertices(std::uint64_t{1} << 30);
  EXPECT_LT(huge.size(), 260u);
  EXPECT_TRUE(Refused(LoadMeshFromMemory(huge, "huge.ply").status(),
                      "huge.ply: line 3: the PLY header declares 1073741824 vertices, more than "
                      "the 10000000 allowed"));
  EXPECT_TRUE(Refused(LoadMeshFromMemory(testing::StlClaimingFacets(0xffffffffu), "h.stl").status(),
                      "h.stl: cannot read the mesh: binary STL header states 4294967295 facets"));
}

TEST(MeshPrecheckTest, PlyHeaderRules) {
  EXPECT_TRUE(Check(testing::AsciiPly(), "ok.ply").ok());
  EXPECT_TRUE(Check(BinaryPly(), "ok.ply").ok());
  EXPECT_TRUE(Refused(Check("plx\nformat ascii 1.0\nend_header\n", "a.ply"),
                      "a.ply: line 1: a PLY file starts with a line 'ply'"));
  EXPECT_TRUE(Refused(Check("ply\nelement vertex 0\nend_header\n", "a.ply"),
                      "line 3: the PLY header has no format line"));
  EXPECT_TRUE(Refused(Check("ply\nformat utf16 1.0\nend_header\n", "a.ply"),
                      "line 2: unknown PLY format 'utf16'"));
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "a.ply"),
                      "line 3: expected 'element <name> <count>' with a whole number"));
  EXPECT_TRUE(Refused(
      Check("ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nend_header\n", "a.ply"),
      "line 3: expected 'element <name> <count>'"));
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nelement v 1\nproperty quad x\nend_header\n"
                            "1\n",
                            "a.ply"),
                      "line 4: unknown PLY property type 'quad'"));
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nelement f 1\nproperty list float int i\n"
                            "end_header\n0\n",
                            "a.ply"),
                      "line 4: expected 'property list <integer type> <type> <name>'"));
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "a.ply"),
                      "line 3: a PLY property before any element"));
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nbogus 1\nend_header\n", "a.ply"),
                      "line 3: unknown PLY header keyword 'bogus'"));
  // A header that never ends within the first 64 KiB: comment lines without end.
  std::string endless = "ply\nformat ascii 1.0\n";
  while (endless.size() < kMaxPlyHeaderBytes + 10) endless += "comment padding padding\n";
  EXPECT_TRUE(Refused(Check(endless, "a.ply"), "no end_header line in its first 65536 bytes"));
  // The face count is capped like the vertex count.
  MeshLoadOptions small;
  small.max_triangles = 5;
  EXPECT_TRUE(Refused(Check("ply\nformat ascii 1.0\nelement face 6\nproperty list uchar int i\n"
                            "end_header\n" +
                                std::string(100, ' '),
                            "a.ply", small),
                      "line 3: the PLY header declares 6 faces, more than the 5 triangles"));
}

TEST(MeshPrecheckTest, PlyCountsMustAgreeWithTheSize) {
  // ASCII: 1,000 declared vertices of 3 values need at least 5,999 bytes.
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_TRUE(Refused(Check(ascii, "a.ply"),
                      "the PLY header declares 3000 values, but only 18 "
                      "bytes follow it"));
  // Binary: exact sizes, lists walked one by one.
  EXPECT_TRUE(
      Refused(Check(BinaryPly(-1), "short.ply"), "binary PLY element 'face' 0 of 1 is cut off"));
  EXPECT_TRUE(
      Refused(Check(BinaryPly(-13), "short.ply"), "binary PLY element 'face' 0 of 1 is cut off"));
  EXPECT_TRUE(Refused(Check(BinaryPly(5), "long.ply"),
                      "the binary PLY elements end here, but the file has"));
  // A list count of 2^32 - 16 in 4 bytes: the walk finds it runs past the end.
  EXPECT_TRUE(Refused(Check(BinaryPly(0, "uint", 0xfffffff0u), "list.ply"),
                      "binary PLY element 'face' 0 of 1 is cut off"));
  // A signed count that is negative.
  EXPECT_TRUE(Refused(Check(BinaryPly(0, "int", 0xfffffffdu), "neg.ply"),
                      "list 'vertex_indices' has a negative count -3"));
  // Vertices only (no list): the product of count and row size, without overflow.
  const std::string overflow =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3000000000000000000\nproperty double "
      "x\nend_header\n" +
      std::string(16, '\0');
  MeshLoadOptions unlimited;
  unlimited.max_vertices = ~std::size_t{0};
  EXPECT_TRUE(Refused(Check(overflow, "o.ply", unlimited), "binary PLY element 'vertex' 2 of"));
}

// fuzz/mesh_fuzzer's finding (fuzz/regressions/mesh_fuzzer/third_party/): assimp 5.2 parses a
// COLLADA index list with a stray character ("0 1 3!2") without end, allocating past 2 GB.
// The index lists <p>, <vcount>, <v> and <h> take whole numbers only; other elements' text,
// and the same characters in attributes or comments, are left alone.
TEST(MeshPrecheckTest, ColladaIndexListsHoldWholeNumbersOnly) {
  std::ifstream in(std::string(CELLPATH_SOURCE_DIR) +
                   "/fuzz/corpus/mesh_fuzzer/dae_unit_nested_nodes");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string seed = text.str();
  ASSERT_FALSE(seed.empty());
  const std::string good = seed.substr(1);  // past the fuzzer's option byte
  ASSERT_NE(good.find("<p>0 1 3 2</p>"), std::string::npos);
  EXPECT_TRUE(Check(good, "good.dae").ok());
  const auto with = [&](const std::string& list) {
    std::string dae = good;
    dae.replace(dae.find("<p>0 1 3 2</p>"), 14, list);
    return dae;
  };
  EXPECT_TRUE(Refused(Check(with("<p>0 1 3!2</p>"), "bang.dae"),
                      "bang.dae: line 11: <p> holds '!'; it takes whole numbers only"));
  EXPECT_TRUE(
      Refused(LoadMeshFromMemory(with("<p>0 1 3!2</p>"), "bang.dae").status(), "<p> holds '!'"));
  EXPECT_TRUE(Refused(Check(with("<p>0 1 3 -2</p>"), "minus.dae"), "<p> holds '-'"));
  EXPECT_TRUE(Refused(Check(with("<p>0 1 3 2.5</p>"), "dot.dae"), "<p> holds '.'"));
  EXPECT_TRUE(
      Refused(Check(with("<p>0 1 3 2</p><vcount>4 x</vcount>"), "v.dae"), "<vcount> holds 'x'"));
  EXPECT_TRUE(Check(with("<p>\n 0  1\t3\r\n 2 </p>"), "space.dae").ok());
  EXPECT_TRUE(Check(with("<p>0 1 3 2</p><!-- <p>!</p> --><param name=\"p!\"/>"), "c.dae").ok());
  EXPECT_TRUE(Check(with("<p>0 1 3 2<!-- a comment --></p>"), "comment.dae").ok());
  // Text after a comment or inside CDATA is the list's too (assimp reads it).
  EXPECT_TRUE(Refused(Check(with("<p><!--x-->0 1 3!2</p>"), "after.dae"), "<p> holds '!'"));
  EXPECT_TRUE(Refused(Check(with("<p><![CDATA[0 1 3!2]]></p>"), "cdata.dae"), "<p> holds '!'"));
  EXPECT_TRUE(Check(with("<p><![CDATA[0 1 3 2]]></p>"), "cdata_ok.dae").ok());
  EXPECT_TRUE(Check(with("<p>0&#32;1 3 2</p>"), "reference.dae").ok());
  // <v> of <vertex_weights> holds -1 for the bind shape.
  EXPECT_TRUE(Check(with("<p>0 1 3 2</p><v>-1 0 3 1</v>"), "weights.dae").ok());
  EXPECT_TRUE(Refused(Check(with("<p>0 1 3 2</p><v>-1 0.5</v>"), "w.dae"), "<v> holds '.'"));
}

TEST(MeshPrecheckTest, ColladaDepthScanSkipsWhatIsNotAnElement) {
  EXPECT_TRUE(Check(testing::NestedCollada(200), "ok.dae").ok());
  EXPECT_TRUE(Refused(Check(testing::NestedCollada(300), "a.dae"), "nested more than 256 deep"));
  // Comments, CDATA, processing instructions, a DOCTYPE with an internal subset, empty
  // elements and '>' or '/' inside quoted values do not count as levels.
  std::string tricky = "<?xml version=\"1.0\"?>\n<!DOCTYPE x [ <!ENTITY e \"<a>\"> ]>\n<r>";
  for (int i = 0; i < 1000; ++i) {
    tricky += "<!-- <a><a> --><![CDATA[<a><a>]]><?pi <a> ?><e a=\"x>y\" b='/'/><f c=\"/\"></f>";
  }
  tricky += "</r>\n";
  EXPECT_TRUE(Check(tricky, "t.dae").ok()) << Check(tricky, "t.dae");
  // The line of the level too deep, past many lines.
  std::string deep(5000, '\n');
  for (int i = 0; i < 257; ++i) deep += "<n>\n";
  EXPECT_TRUE(Refused(Check(deep, "l.dae"), "l.dae: line 5257: XML elements nested"));
}

TEST(MeshPrecheckTest, StlAndSizeCaps) {
  EXPECT_TRUE(Check(testing::RandomStl(10), "ok.stl").ok());
  EXPECT_TRUE(Check("solid x\nendsolid x\n", "ascii.stl").ok());
  MeshLoadOptions small;
  small.max_triangles = 9;
  EXPECT_TRUE(Refused(Check(testing::RandomStl(10), "b.stl", small),
                      "b.stl: byte 80: the binary STL header states 10 facets, more than the 9"));
  EXPECT_TRUE(Refused(Check(std::string(20, 'x'), "tiny.stl"),
                      "tiny.stl: cannot read the mesh: 20 bytes are neither a binary STL"));
  // Every format has the size cap; OBJ only that.
  MeshLoadOptions capped;
  capped.max_bytes = 100;
  const std::string obj = testing::SlowObj(100);
  EXPECT_TRUE(Check(obj, "big.obj").ok());
  EXPECT_TRUE(Refused(Check(obj, "big.obj", capped), "big.obj: the mesh file has "));
  EXPECT_TRUE(Refused(Check(obj, "big.obj", capped), "bytes, more than the 100 allowed"));
  EXPECT_TRUE(Refused(Check(testing::NestedCollada(2), "big.dae", capped), "more than the 100"));
}

TEST(MeshPrecheckTest, RepositoryMeshesPassAndFilesReadAsBuffers) {
  int checked = 0;
  for (const auto& entry :
       fs::recursive_directory_iterator(std::string(CELLPATH_SOURCE_DIR) + "/meshes")) {
    const std::optional<MeshFormat> format = MeshFormatOfName(entry.path().string());
    if (!entry.is_regular_file() || !format) continue;
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(PrecheckMeshFile(entry.path().string(), name, *format, {}).ok()) << name;
    ++checked;
  }
  EXPECT_GT(checked, 10);
  // The file reader (a 64 KiB window) finds what the buffer check finds, across windows.
  const fs::path dir = fs::temp_directory_path() / ("precheck_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string deep(200000, ' ');
  for (int i = 0; i < 300; ++i) deep += "<n>";
  const std::string cases[][2] = {{"deep.dae", deep},
                                  {"long.ply", BinaryPly(5)},
                                  {"wedge.ply", testing::PlyWithoutEndHeader()},
                                  {"big.stl", testing::RandomStl(3000)}};
  for (const auto& [name, data] : cases) {
    std::ofstream(dir / name, std::ios::binary) << data;
    const absl::Status file =
        PrecheckMeshFile((dir / name).string(), name, *MeshFormatOfName(name), {});
    const absl::Status memory = Check(data, name);
    EXPECT_EQ(file, memory) << name;
  }
  EXPECT_FALSE(Check(deep, "deep.dae").ok());
  EXPECT_TRUE(Check(testing::RandomStl(3000), "big.stl").ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cellpath::core
