#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "io/mesh_io.h"
#include "tests/io/io_test_util.h"

namespace ssme {
namespace {

using testing::TempDir;

// Binary little-endian body builder.
class Bytes {
 public:
  explicit Bytes(std::string header) : data_(std::move(header)) {}
  template <typename T>
  Bytes& Put(T value) {
    data_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    return *this;
  }
  const std::string& str() const { return data_; }

 private:
  std::string data_;
};

const char* kAsciiHeader =
    "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\n"
    "property float x\nproperty float y\nproperty float z\nproperty float nx\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float confidence\n"
    "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\nend_header\n";

TEST_CASE("ParsePly ascii with colours, extra properties and a quad", "[ply]") {
  const std::string text = std::string(kAsciiHeader) +
                           "0 0 0 9 255 0 51 0.5\n"
                           "1.5 0 0 9 0 255 0 0.5\n"
                           "1 -2.25 0 9 0 0 255 0.5\n"
                           "0 1 1e-3 9 10 20 30 0.5\n"
                           "3 0 1 2 7\n"
                           "4 0 1 2 3 7\n";
  const TriangleMesh m = ParsePly(text, "t.ply");
  REQUIRE(m.NumVertices() == 4);
  CHECK(m.vertices[1] == Eigen::Vector3f(1.5f, 0, 0));
  CHECK(m.vertices[2] == Eigen::Vector3f(1, -2.25f, 0));
  CHECK(m.vertices[3] == Eigen::Vector3f(0, 1, 1e-3f));
  REQUIRE(m.colors.size() == 4);
  CHECK(m.colors[0] == Eigen::Vector3f(1.0f, 0.0f, 51.0f / 255.0f));
  CHECK(m.colors[3].x() == Approx(10.0 / 255.0));
  REQUIRE(m.NumTriangles() == 3);
  CHECK(m.triangles[0] == Triangle{0, 1, 2});
  CHECK(m.triangles[1] == Triangle{0, 1, 2});
  CHECK(m.triangles[2] == Triangle{0, 2, 3});
}

TEST_CASE("ParsePly ascii with CRLF, double coordinates, vertex_index and other elements",
          "[ply]") {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty double y\r\n"
      "property double z\r\nelement face 1\r\nproperty list uchar uint vertex_index\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
      "0.1 0.2 0.3\r\n1 0 0\r\n0 1 0\r\n3 2 1 0\r\n0 1\r\n\r\n";
  const TriangleMesh m = ParsePly(text, "t.ply");
  REQUIRE(m.NumVertices() == 3);
  CHECK(m.vertices[0] == Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  CHECK(m.colors.empty());
  REQUIRE(m.NumTriangles() == 1);
  CHECK(m.triangles[0] == Triangle{2, 1, 0});
}

TEST_CASE("ParsePly binary: float and double, extra props, count and index types", "[ply]") {
  SECTION("float xyz, uchar count, int indices, float colours, extra property") {
    Bytes b(
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nproperty short label\nproperty float red\n"
        "property float green\nproperty float blue\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n");
    const float xyz[3][3] = {{0.1f, -2, 3}, {4, 5, 6}, {7, 8, 9.5f}};
    for (const auto& v : xyz) {
      b.Put(v[0]).Put(v[1]).Put(v[2]).Put(int16_t{-3}).Put(0.25f).Put(0.5f).Put(0.75f);
    }
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{2}).Put(int32_t{1});
    const TriangleMesh m = ParsePly(b.str(), "b.ply");
    REQUIRE(m.NumVertices() == 3);
    CHECK(m.vertices[0] == Eigen::Vector3f(0.1f, -2, 3));
    CHECK(m.vertices[2] == Eigen::Vector3f(7, 8, 9.5f));
    REQUIRE(m.colors.size() == 3);
    CHECK(m.colors[1] == Eigen::Vector3f(0.25f, 0.5f, 0.75f));
    REQUIRE(m.NumTriangles() == 1);
    CHECK(m.triangles[0] == Triangle{0, 2, 1});
  }
  SECTION("double xyz, int count, uint indices, a quad") {
    Bytes b(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\n"
        "property double y\nproperty double z\nelement face 1\n"
        "property list int uint vertex_indices\nend_header\n");
    for (int i = 0; i < 4; ++i) b.Put(double(i) + 0.1).Put(-double(i)).Put(1e-3);
    b.Put(int32_t{4}).Put(uint32_t{3}).Put(uint32_t{2}).Put(uint32_t{1}).Put(uint32_t{0});
    const TriangleMesh m = ParsePly(b.str(), "b.ply");
    REQUIRE(m.NumVertices() == 4);
    CHECK(m.vertices[3] == Eigen::Vector3f(3.1f, -3.0f, 1e-3f));
    REQUIRE(m.NumTriangles() == 2);
    CHECK(m.triangles[0] == Triangle{3, 2, 1});
    CHECK(m.triangles[1] == Triangle{3, 1, 0});
  }
  SECTION("ushort count, another list on the face, an element before the vertices") {
    Bytes b(
        "ply\nformat binary_little_endian 1.0\nelement material 1\nproperty uchar id\n"
        "property list uchar float values\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list uchar float texcoord\nproperty list ushort int vertex_indices\n"
        "end_header\n");
    b.Put(uint8_t{1}).Put(uint8_t{2}).Put(1.0f).Put(2.0f);
    for (int i = 0; i < 3; ++i) b.Put(float(i)).Put(float(2 * i)).Put(float(3 * i));
    b.Put(uint8_t{2}).Put(0.5f).Put(0.5f);
    b.Put(uint16_t{3}).Put(int32_t{1}).Put(int32_t{2}).Put(int32_t{0});
    const TriangleMesh m = ParsePly(b.str(), "b.ply");
    REQUIRE(m.NumVertices() == 3);
    CHECK(m.vertices[2] == Eigen::Vector3f(2, 4, 6));
    REQUIRE(m.NumTriangles() == 1);
    CHECK(m.triangles[0] == Triangle{1, 2, 0});
  }
  SECTION("point cloud: no face element") {
    Bytes b(
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n");
    b.Put(1.0f).Put(2.0f).Put(3.0f);
    const TriangleMesh m = ParsePly(b.str(), "b.ply");
    CHECK(m.NumVertices() == 1);
    CHECK(m.NumTriangles() == 0);
  }
}

const char* kBinHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
    "property float y\nproperty float z\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n";
// Offset of the first vertex byte with kBinHeader.
const size_t kBody = std::strlen(kBinHeader);

Bytes GoodBinary() {
  Bytes b(kBinHeader);
  for (int i = 0; i < 3; ++i) b.Put(float(i)).Put(0.0f).Put(1.0f);
  return b;
}

TEST_CASE("ParsePly binary errors give byte offsets", "[ply]") {
  {
    Bytes b = GoodBinary();
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
    CHECK(ParsePly(b.str(), "b.ply").NumTriangles() == 1);
  }
  {  // Fewer vertices than the header announces.
    Bytes b(kBinHeader);
    b.Put(0.0f).Put(0.0f).Put(0.0f).Put(1.0f);
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"), "b.ply: byte");
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"), "truncated");
  }
  {  // Truncated inside the face list.
    Bytes b = GoodBinary();
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1});
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"),
                      fmt::format("b.ply: byte {}: file ends inside face 0 of 1", kBody + 36));
  }
  {  // Index out of range, at the byte of the index.
    Bytes b = GoodBinary();
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{3});
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"),
                      fmt::format("b.ply: byte {}: face 0 uses vertex 3 but there are 3 vertices",
                                  kBody + 36 + 1 + 8));
  }
  {
    Bytes b = GoodBinary();
    b.Put(uint8_t{3}).Put(int32_t{-1}).Put(int32_t{1}).Put(int32_t{2});
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"), "face 0 uses vertex -1");
  }
  {  // Two-vertex face.
    Bytes b = GoodBinary();
    b.Put(uint8_t{2}).Put(int32_t{0}).Put(int32_t{1});
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"),
                      fmt::format("b.ply: byte {}: face 0 has 2 vertices", kBody + 36));
  }
  {  // NaN coordinate, at its byte.
    Bytes b(kBinHeader);
    b.Put(0.0f).Put(0.0f).Put(0.0f).Put(1.0f).Put(std::numeric_limits<float>::quiet_NaN());
    b.Put(0.0f).Put(0.0f).Put(0.0f).Put(0.0f);
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
    CHECK_INPUT_ERROR(
        ParsePly(b.str(), "b.ply"),
        fmt::format("b.ply: byte {}: vertex 1 coordinate y is not finite", kBody + 16));
  }
  {  // Double that overflows float.
    Bytes b(
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\n"
        "property double y\nproperty double z\nend_header\n");
    b.Put(1e300).Put(0.0).Put(0.0);
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"), "vertex 0 coordinate x is not finite");
  }
  {  // Trailing garbage.
    Bytes b = GoodBinary();
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2}).Put(uint8_t{0});
    CHECK_INPUT_ERROR(ParsePly(b.str(), "b.ply"), "1 unexpected bytes after the last element");
  }
}

TEST_CASE("ParsePly header errors", "[ply]") {
  CHECK_INPUT_ERROR(ParsePly("plx\nformat ascii 1.0\n", "h.ply"), "h.ply:1: not a PLY file");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat binary_big_endian 1.0\nend_header\n", "h.ply"),
                    "h.ply:2: binary_big_endian PLY is not supported");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat ascii 2.0\nend_header\n", "h.ply"),
                    "h.ply:2: unsupported PLY version");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "h.ply"),
      "no end_header");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 10000001\nproperty float x\nend_header\n",
               "h.ply"),
      "h.ply:3: header announces 10000001 vertex elements, more than the limit of 10000000");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nelement face 20000001\nend_header\n", "h.ply"),
                    "h.ply:3: header announces 20000001 face elements");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "h.ply"),
                    "h.ply:3: element count '-1' is not a non-negative integer");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 1\nproperty float64x x\nend_header\n",
               "h.ply"),
      "h.ply:4: unknown PLY type 'float64x'");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "end_header\n0 0\n",
               "h.ply"),
      "h.ply:3: vertex element has no 'z' property");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\n"
               "property float z\nend_header\n0 0 0\n",
               "h.ply"),
      "vertex property 'x' must be float or double");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nelement face 0\nend_header\n", "h.ply"),
                    "no vertex element");
  CHECK_INPUT_ERROR(
      ParsePly("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n",
               "h.ply"),
      "h.ply:7: PLY file has no vertices");
  CHECK_INPUT_ERROR(ParsePly("ply\nformat ascii 1.0\nbogus line\nend_header\n", "h.ply"),
                    "h.ply:3: unknown PLY header keyword 'bogus'");
  // A header with an absurd count is refused before reading (or allocating for) the body.
  Bytes b(
      "ply\nformat binary_little_endian 1.0\nelement vertex 9000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n");
  b.Put(0.0f).Put(0.0f).Put(0.0f);
  CHECK_INPUT_ERROR(ParsePly(b.str(), "big.ply"),
                    "file is truncated: the header announces 9000000");
}

TEST_CASE("ParsePly ascii errors give lines", "[ply]") {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  // Body starts at line 10.
  CHECK(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "a.ply").NumTriangles() == 1);
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n", "a.ply"),
                    "a.ply:11: file ends after 2 of 3 vertex elements (truncated)");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n", "a.ply"),
                    "file ends after 0 of 1 face elements");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "a.ply"),
                    "a.ply:11: vertex 1: y 'nan' is not finite");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 zz\n3 0 1 2\n", "a.ply"),
                    "a.ply:12: vertex 2: z 'zz' is not a number");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "a.ply"),
                    "a.ply:11: vertex 1: missing z");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0 5\n0 1 0\n3 0 1 2\n", "a.ply"),
                    "a.ply:11: vertex 1: unexpected extra value '5'");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "a.ply"),
                    "a.ply:13: face 0 uses vertex 3 but there are 3 vertices");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "a.ply"),
                    "a.ply:13: face 0 has 2 vertices");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "a.ply"),
                    "a.ply:13: face 0: missing list entry");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n", "a.ply"),
                    "value 300 does not fit its declared type");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n", "a.ply"),
                    "'2.5' is not an integer");
  CHECK_INPUT_ERROR(ParsePly(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\nextra\n", "a.ply"),
                    "a.ply:14: unexpected data after the last element");
}

TEST_CASE("WritePly -> ReadPly round trip, colours and a scalar property", "[ply]") {
  TempDir dir;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uniform(-1000.0f, 1000.0f);
  TriangleMesh mesh;
  for (int i = 0; i < 300; ++i)
    mesh.vertices.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  for (uint32_t i = 0; i + 2 < 300; ++i) mesh.triangles.push_back({i, (i + 7) % 300, i + 2});
  const std::string path = dir.File("m.ply");
  WritePly(path, mesh);
  const TriangleMesh back = ReadPly(path);
  CHECK(back.vertices == mesh.vertices);  // float32 written verbatim
  CHECK(back.triangles == mesh.triangles);
  CHECK(back.colors.empty());

  // Colours are quantised to uchar: 0.5 -> 128 -> 128/255.
  mesh.colors.assign(mesh.vertices.size(), Eigen::Vector3f(0.0f, 0.5f, 1.0f));
  std::vector<float> error(mesh.vertices.size());
  for (size_t i = 0; i < error.size(); ++i) error[i] = 0.5f * float(i);
  WritePly(path, mesh, &error, "ssme_px");
  const TriangleMesh colored = ReadPly(path);
  CHECK(colored.vertices == mesh.vertices);
  CHECK(colored.triangles == mesh.triangles);
  REQUIRE(colored.colors.size() == mesh.vertices.size());
  CHECK(colored.colors[5] == Eigen::Vector3f(0.0f, 128.0f / 255.0f, 1.0f));
  // The scalar is the last vertex property: x y z r g b ssme_px = 19 bytes per vertex.
  const std::string data = testing::ReadAll(path);
  CHECK(data.find("property float ssme_px\nelement face 298\n") != std::string::npos);
  const size_t body = data.find("end_header\n") + 11;
  for (size_t i : {size_t{0}, size_t{17}, size_t{299}}) {
    float value;
    std::memcpy(&value, data.data() + body + 19 * i + 15, 4);
    CHECK(value == error[i]);
  }
  CHECK(data.size() == body + 19 * 300 + 13 * 298);
  CHECK(ReadMesh(path).NumTriangles() == 298);
}

}  // namespace
}  // namespace ssme
