#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "io/file_io.h"
#include "io/mesh_io.h"
#include "tests/io/io_test_util.h"

namespace ssme {
namespace {

using testing::TempDir;

TEST_CASE("ParseObj reads positions and triangles", "[obj]") {
  const TriangleMesh m = ParseObj("v 1 2 3\nv -4.5 0.25 1e-3\nv 0 0 7\nf 1 2 3\n", "t.obj");
  REQUIRE(m.NumVertices() == 3);
  CHECK(m.vertices[0] == Eigen::Vector3f(1, 2, 3));
  CHECK(m.vertices[1] == Eigen::Vector3f(-4.5f, 0.25f, 1e-3f));
  CHECK(m.vertices[2] == Eigen::Vector3f(0, 0, 7));
  REQUIRE(m.NumTriangles() == 1);
  CHECK(m.triangles[0] == Triangle{0, 1, 2});
  CHECK(m.colors.empty());
}

TEST_CASE("ParseObj reads vertex colours", "[obj]") {
  const TriangleMesh m =
      ParseObj("v 1 2 3 0.5 0.25 1\nv 0 0 0 0 0 0\nv 1 1 1 1 1 1\nf 1 2 3\n", "t.obj");
  REQUIRE(m.colors.size() == 3);
  CHECK(m.colors[0] == Eigen::Vector3f(0.5f, 0.25f, 1.0f));
  CHECK(m.vertices[0] == Eigen::Vector3f(1, 2, 3));
}

TEST_CASE("ParseObj face formats, negative indices and fan triangulation", "[obj]") {
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 1 0\n"
      "vn 0 0 1\n"
      "f 1/1 2/2 3/3\n"           // a/b (Multiface tracked meshes)
      "f 1//1 3//1 4//1\n"        // a//c
      "f 1/1/1 2/2/1 3/3/1\n"     // a/b/c
      "f -5 -4 -3\n"              // negative: relative to the 5 vertices so far
      "f 1 2 3 4\n"               // quad -> (1 2 3) (1 3 4)
      "f 1/1 2/2 3/3 5/5 4/4\n";  // pentagon -> 3 triangles
  const TriangleMesh m = ParseObj(text, "t.obj");
  REQUIRE(m.NumVertices() == 5);
  REQUIRE(m.NumTriangles() == 9);
  CHECK(m.triangles[0] == Triangle{0, 1, 2});
  CHECK(m.triangles[1] == Triangle{0, 2, 3});
  CHECK(m.triangles[2] == Triangle{0, 1, 2});
  CHECK(m.triangles[3] == Triangle{0, 1, 2});
  CHECK(m.triangles[4] == Triangle{0, 1, 2});
  CHECK(m.triangles[5] == Triangle{0, 2, 3});
  CHECK(m.triangles[6] == Triangle{0, 1, 2});
  CHECK(m.triangles[7] == Triangle{0, 2, 4});
  CHECK(m.triangles[8] == Triangle{0, 4, 3});
}

TEST_CASE("ParseObj skips comments, CRLF, blank lines and other statements", "[obj]") {
  const std::string text =
      "# exported\r\nmtllib face.mtl\r\no head\r\n\r\n   \r\n"
      "v 1 2 3\r\nv 4 5 6 \r\n\tv 7 8 9\t# trailing comment\r\n"
      "g group\r\ns off\r\nusemtl skin\r\nl 1 2\r\n"
      "f 1 2 3 # a face\r\n";
  const TriangleMesh m = ParseObj(text, "t.obj");
  REQUIRE(m.NumVertices() == 3);
  CHECK(m.vertices[1] == Eigen::Vector3f(4, 5, 6));
  CHECK(m.vertices[2] == Eigen::Vector3f(7, 8, 9));
  REQUIRE(m.NumTriangles() == 1);
  CHECK(m.triangles[0] == Triangle{0, 1, 2});
  // No final newline and a leading '+'.
  const TriangleMesh n = ParseObj("v +1 2 3\nv 0 0 0\nv 1 1 1\nf 1 2 3", "t.obj");
  CHECK(n.vertices[0].x() == 1.0f);
  // Magnitudes below float's range are tiny values, not errors (only overflow is).
  const TriangleMesh tiny = ParseObj("v 1e-50 -1e-400 1e-45\n", "t.obj");
  CHECK(tiny.vertices[0].x() == 0.0f);
  CHECK(tiny.vertices[0].y() == 0.0f);
  CHECK(std::signbit(tiny.vertices[0].y()));
  CHECK(tiny.vertices[0].z() == std::numeric_limits<float>::denorm_min());
  CHECK(n.NumTriangles() == 1);
}

TEST_CASE("ParseObj errors name the file and the line", "[obj]") {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  CHECK_INPUT_ERROR(ParseObj("v 0 0 0\nv nan 0 0\n", "t.obj"),
                    "t.obj:2: vertex coordinate 'nan' is not finite");
  CHECK_INPUT_ERROR(ParseObj("v 0 inf 0\n", "t.obj"),
                    "t.obj:1: vertex coordinate 'inf' is not finite");
  CHECK_INPUT_ERROR(ParseObj("v 0 1e40 0\n", "t.obj"),
                    "t.obj:1: vertex coordinate '1e40' is out of range");
  CHECK_INPUT_ERROR(ParseObj("v 1 2 abc\n", "t.obj"),
                    "t.obj:1: vertex coordinate 'abc' is not a number");
  CHECK_INPUT_ERROR(ParseObj("v 1 2 3.0x\n", "t.obj"), "'3.0x' is not a number");
  CHECK_INPUT_ERROR(ParseObj("v 1 2\n", "t.obj"), "t.obj:1: vertex coordinate has 2 numbers");
  CHECK_INPUT_ERROR(ParseObj("v 1 2 3 4\n", "t.obj"), "t.obj:1: vertex has 4 numbers");
  CHECK_INPUT_ERROR(ParseObj("v 1 2 3 4 5 6 7\n", "t.obj"), "more than 6 numbers");
  CHECK_INPUT_ERROR(ParseObj("v 1 2 3 1 1 1\nv 1 2 3\n", "t.obj"),
                    "t.obj:2: vertex 2 has no colours");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 0 1 2\n", "t.obj"), "t.obj:4: vertex index 0 is invalid");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1 2 4\n", "t.obj"),
                    "t.obj:4: vertex index 4 is out of range: 3 vertices are defined");
  CHECK_INPUT_ERROR(ParseObj(tri + "f -1 -2 -4\n", "t.obj"),
                    "t.obj:4: vertex index -4 is out of range");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1 2\n", "t.obj"),
                    "t.obj:4: face has 2 vertices, expected at least 3");
  CHECK_INPUT_ERROR(ParseObj(tri + "f\n", "t.obj"), "t.obj:4: face has 0 vertices");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1/1 2/1 3/1\n", "t.obj"),
                    "t.obj:4: texture coordinate index 1 is out of range");
  CHECK_INPUT_ERROR(ParseObj(tri + "vn 0 0 1\nf 1//2 2//1 3//1\n", "t.obj"),
                    "t.obj:5: normal index 2 is out of range");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1/ 2 3\n", "t.obj"), "t.obj:4: malformed face corner '1/'");
  CHECK_INPUT_ERROR(ParseObj(tri + "f /1 2 3\n", "t.obj"), "face corner '/1' has no vertex index");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1 2 x\n", "t.obj"),
                    "t.obj:4: vertex index 'x' is not an integer");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1 2 3.5\n", "t.obj"), "vertex index '3.5' is not an integer");
  CHECK_INPUT_ERROR(ParseObj(tri + "f 1 2 99999999999999999999\n", "t.obj"), "is out of range");
  CHECK_INPUT_ERROR(ParseObj(tri + "1.0 2.0 3.0\n", "t.obj"), "t.obj:4: unexpected token '1.0'");
  CHECK_INPUT_ERROR(ParseObj(tri + "vt 0.5 nan\n", "t.obj"),
                    "t.obj:4: texture coordinate 'nan' is not finite");
  CHECK_INPUT_ERROR(ParseObj(tri + "vn 0 1\n", "t.obj"), "t.obj:4: normal has 2 numbers");
  // A face before any vertex: missing vertex data.
  CHECK_INPUT_ERROR(ParseObj("f 1 2 3\nv 0 0 0\n", "t.obj"),
                    "t.obj:1: vertex index 1 is out of range: 0 vertices");
  CHECK_INPUT_ERROR(ParseObj("# nothing\n", "t.obj"), "t.obj: no vertex ('v') lines");
  CHECK_INPUT_ERROR(ParseObj("", "t.obj"), "t.obj: no vertex");
  // CRLF does not shift the reported line.
  CHECK_INPUT_ERROR(ParseObj("v 0 0 0\r\nv 0 0 0\r\nv 0 0 x\r\n", "t.obj"), "t.obj:3:");
}

TEST_CASE("ReadObj file checks", "[obj]") {
  TempDir dir;
  CHECK_INPUT_ERROR(ReadObj(dir.File("missing.obj")), "missing.obj: no such file");
  std::filesystem::create_directory(dir.File("folder.obj"));
  CHECK_INPUT_ERROR(ReadObj(dir.File("folder.obj")), "folder.obj: not a regular file");
  const std::string path = dir.Write("small.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK(ReadObj(path).NumTriangles() == 1);
  CHECK_INPUT_ERROR(ReadFileToString(path, 10), "is 32 bytes, larger than the limit of 10 bytes");
  CHECK(ReadFileToString(path, 32).size() == 32);
  // A 2 GB sparse file is refused from its size, before any byte is read.
  const std::string sparse = dir.File("sparse.obj");
  { std::ofstream(sparse, std::ios::binary) << "v 0 0 0\n"; }
  std::filesystem::resize_file(sparse, uintmax_t{2} << 30);
  CHECK_INPUT_ERROR(ReadObj(sparse), "sparse.obj: file is 2147483648 bytes, larger than the limit");
  CHECK_INPUT_ERROR(ReadObj(dir.Write("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n")),
                    "bad.obj:3: vertex index 3 is out of range");
  CHECK(ReadMesh(dir.Write("upper.OBJ", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).NumVertices() ==
        3);
  CHECK_INPUT_ERROR(ReadMesh(dir.Write("mesh.stl", "solid")), "unsupported mesh format '.stl'");
}

TEST_CASE("WriteObj -> ReadObj is bit-exact", "[obj]") {
  TempDir dir;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uniform(-300.0f, 300.0f);
  TriangleMesh mesh;
  for (int i = 0; i < 500; ++i)
    mesh.vertices.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  // Awkward values: denormal, extremes, negative zero, a float that needs 9 digits.
  mesh.vertices.emplace_back(std::numeric_limits<float>::denorm_min(),
                             std::numeric_limits<float>::max(), -0.0f);
  mesh.vertices.emplace_back(std::numeric_limits<float>::lowest(), 0.1f, 16777217.0f);
  mesh.vertices.emplace_back(std::nextafter(1.0f, 2.0f), 1e-30f, -123.456789f);
  for (uint32_t i = 0; i + 2 < mesh.vertices.size(); i += 3)
    mesh.triangles.push_back({i, i + 1, i + 2});
  const std::string path = dir.File("round.obj");
  WriteObj(path, mesh);
  const TriangleMesh back = ReadObj(path);
  REQUIRE(back.NumVertices() == mesh.NumVertices());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a, b;
      std::memcpy(&a, &mesh.vertices[i][k], 4);
      std::memcpy(&b, &back.vertices[i][k], 4);
      INFO("vertex " << i << " axis " << k);
      CHECK(a == b);
    }
  }
  CHECK(back.triangles == mesh.triangles);
  CHECK(back.colors.empty());

  mesh.colors.assign(mesh.vertices.size(), Eigen::Vector3f(0.1f, 0.5f, 0.9f));
  WriteObj(path, mesh);
  const TriangleMesh colored = ReadObj(path);
  CHECK(colored.colors == mesh.colors);
  CHECK(colored.vertices == mesh.vertices);
  CHECK(testing::ReadAll(path).substr(0, 2) == "v ");
}

TEST_CASE("WriteObj reports an unwritable path", "[obj]") {
  TempDir dir;
  TriangleMesh mesh;
  mesh.vertices.emplace_back(0, 0, 0);
  CHECK_INPUT_ERROR(WriteObj(dir.File("no/such/dir/x.obj"), mesh), "cannot open for writing");
}

}  // namespace
}  // namespace ssme
