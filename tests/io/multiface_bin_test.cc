#include <cstring>
#include <limits>

#include "io/mesh_io.h"
#include "tests/io/io_test_util.h"

namespace ssme {
namespace {

using testing::TempDir;

TEST_CASE("Multiface .bin round trip and size checks", "[bin]") {
  TempDir dir;
  const std::vector<Eigen::Vector3f> vertices = {
      {1.5f, -2.25f, 1000.125f}, {0.1f, 0.2f, 0.3f}, {-7.0f, 8.0f, 9.0f}};
  const std::string path = dir.File("000102.bin");
  WriteMultifaceBin(path, vertices);
  CHECK(testing::ReadAll(path).size() == 36);
  CHECK(ReadMultifaceBin(path, std::nullopt) == vertices);
  CHECK(ReadMultifaceBin(path, 3u) == vertices);
  CHECK_INPUT_ERROR(ReadMultifaceBin(path, 7306u),
                    "000102.bin: has 3 vertices (36 bytes), expected 7306 (87672 bytes)");

  // Layout: float32 little-endian x y z per vertex, no header.
  std::string raw = testing::ReadAll(path);
  float y1;
  std::memcpy(&y1, raw.data() + 16, 4);
  CHECK(y1 == 0.2f);

  const std::string cut = dir.Write("cut.bin", raw.substr(0, 30));
  CHECK_INPUT_ERROR(ReadMultifaceBin(cut, std::nullopt),
                    "cut.bin: byte 24: file size 30 is not a multiple of 12");
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(raw.data() + 20, &inf, 4);
  const std::string bad = dir.Write("bad.bin", raw);
  CHECK_INPUT_ERROR(ReadMultifaceBin(bad, std::nullopt),
                    "bad.bin: byte 20: vertex 1 is not finite");
  CHECK_INPUT_ERROR(ReadMultifaceBin(dir.Write("empty.bin", ""), std::nullopt),
                    "empty.bin: empty .bin file");
  CHECK_INPUT_ERROR(ReadMultifaceBin(dir.File("none.bin"), std::nullopt), "none.bin: no such file");
}

}  // namespace
}  // namespace ssme
