// Limits of issue 8.5: inputs beyond sane bounds are refused with a message naming the file before
// they can exhaust memory or time. Each limit is probed just beyond its bound (and, where cheap,
// at the bound) so a check that moved or vanished fails here.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "adapters/ground_truth.h"
#include "core/error.h"
#include "io/dataset_json.h"
#include "io/io_test_util.h"
#include "io/krt.h"
#include "io/mesh_io.h"

namespace ssme {
namespace {

using testing::TempDir;

// A file of `bytes` bytes that occupies no disk space (truncate -s).
std::string SparseFile(const TempDir& dir, const std::string& name, uintmax_t bytes) {
  const std::string path = dir.Write(name, "");
  std::filesystem::resize_file(path, bytes);
  return path;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string Benchmark(const std::string& image_size, const std::string& frames) {
  return R"({"name": "b", "image_size": )" + image_size +
         R"(, "topology": "t.json", "sequences": [{"id": "s", "subject": "p", "segment": "e",
         "camera": "c")" +
         (frames.empty() ? std::string() : ", \"frames\": " + frames) + "}]}";
}

// A JSON array of n copies of "0" (4 bytes each): big enough to pass the limit, cheap to parse.
std::string RepeatedFrames(size_t n) {
  std::string s = "[";
  s.reserve(4 * n + 2);
  for (size_t i = 0; i < n; ++i) s += i ? ",\"0\"" : "\"0\"";
  return s + "]";
}

TEST_CASE("a mesh header announcing more than 10 M vertices or 20 M faces is refused") {
  TempDir dir;
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex {V}\nproperty float x\n"
      "property float y\nproperty float z\nelement face {F}\n"
      "property list uchar int vertex_indices\nend_header\n";
  auto ply = [&](uint64_t v, uint64_t f) {
    std::string text = header;
    text.replace(text.find("{V}"), 3, std::to_string(v));
    text.replace(text.find("{F}"), 3, std::to_string(f));
    return text;
  };
  CHECK_INPUT_ERROR(ParsePly(ply(kMaxMeshVertices + 1, 1), "big.ply"), "big.ply");
  CHECK_INPUT_ERROR(ParsePly(ply(kMaxMeshVertices + 1, 1), "big.ply"), "10000000");
  CHECK_INPUT_ERROR(ParsePly(ply(3, kMaxMeshFaces + 1), "faces.ply"), "20000000");
  // At the bound the header is accepted and the reader fails on the missing data instead.
  CHECK_INPUT_ERROR(ParsePly(ply(kMaxMeshVertices, 1), "at_bound.ply"), "at_bound.ply");
  CHECK_THROWS_WITH(ParsePly(ply(kMaxMeshVertices, 1), "at_bound.ply"),
                    !Catch::Matchers::Contains("more than"));
  // ASCII headers go through the same check.
  std::string ascii = ply(uint64_t{1} << 40, 0);
  ascii.replace(ascii.find("binary_little_endian"), 20, "ascii");
  CHECK_INPUT_ERROR(ParsePly(ascii, "ascii.ply"), "more than");
}

TEST_CASE("topology descriptors with more than 10 M vertices are refused") {
  const nlohmann::ordered_json topology = {
      {"name", "t"}, {"num_vertices", kMaxMeshVertices + 1}, {"regions", {{"face", {0}}}}};
  CHECK_INPUT_ERROR(ParseTopologyJson(topology, "t.json"), "num_vertices");
}

TEST_CASE("files larger than the reader's limit are refused by size, without reading them") {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  // 2 GB sparse files posing as every kind of input.
  const uintmax_t two_gb = uintmax_t{2} << 30;
  CHECK_INPUT_ERROR(ReadObj(SparseFile(dir, "huge.obj", two_gb)), "huge.obj");
  CHECK_INPUT_ERROR(ReadPly(SparseFile(dir, "huge.ply", two_gb)), "huge.ply");
  CHECK_INPUT_ERROR(ReadMultifaceBin(SparseFile(dir, "huge.bin", two_gb), std::nullopt),
                    "huge.bin");
  CHECK_INPUT_ERROR(ReadKrt(SparseFile(dir, "KRT", two_gb)), "KRT");
  CHECK_INPUT_ERROR(ReadJsonFile(SparseFile(dir, "huge.json", two_gb)), "huge.json");
  CHECK_INPUT_ERROR(ReadHeadPose(SparseFile(dir, "pose.txt", two_gb)), "pose.txt");
  // The limits themselves: just above each one.
  CHECK_INPUT_ERROR(ReadObj(SparseFile(dir, "a.obj", kMaxMeshFileBytes + 1)), "a.obj");
  CHECK_INPUT_ERROR(ReadKrt(SparseFile(dir, "KRT2", (uintmax_t{64} << 20) + 1)), "KRT2");
  CHECK_INPUT_ERROR(ReadJsonFile(SparseFile(dir, "b.json", (uintmax_t{256} << 20) + 1)), "b.json");
  CHECK_INPUT_ERROR(
      ReadMultifaceBin(SparseFile(dir, "c.bin", kMaxMeshVertices * 12 + 12), std::nullopt),
      "c.bin");
  // Refused by size: no 2 GB read (which takes seconds and the memory of the file).
  CHECK(SecondsSince(start) < 2.0);
}

TEST_CASE("image sizes above 16384 px per side are refused") {
  TempDir dir;
  CHECK_NOTHROW(ReadBenchmarkJson(dir.Write("ok.json", Benchmark("[16384, 16384]", ""))));
  CHECK_INPUT_ERROR(ReadBenchmarkJson(dir.Write("w.json", Benchmark("[16385, 10]", ""))),
                    "image_size[0]");
  CHECK_INPUT_ERROR(ReadBenchmarkJson(dir.Write("h.json", Benchmark("[10, 100000]", ""))),
                    "image_size[1]");
  CHECK_INPUT_ERROR(ReadBenchmarkJson(dir.Write("z.json", Benchmark("[0, 10]", ""))),
                    "image_size[0]");
  const std::string camera =
      R"("camera": {"K": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "R": [[1, 0, 0], [0, 1, 0],
      [0, 0, 1]], "t": [0, 0, 1]})";
  CHECK_NOTHROW(
      ReadCamerasJson(dir.Write("c0.json", "{\"image_size\": [16384, 1], " + camera + "}")));
  CHECK_INPUT_ERROR(
      ReadCamerasJson(dir.Write("c1.json", "{\"image_size\": [1, 16385], " + camera + "}")),
      "c1.json: image_size[1]");
}

TEST_CASE("sequences of more than 1 M frames are refused") {
  TempDir dir;
  SECTION("benchmark.json frames") {
    // Checked before the names, so 1 M + 1 copies of one name fail on the count.
    const std::string path =
        dir.Write("benchmark.json", Benchmark("[64, 64]", RepeatedFrames(kMaxSequenceFrames + 1)));
    CHECK_INPUT_ERROR(ReadBenchmarkJson(path), "sequences[0].frames: 1000001 frames");
    // At the bound, the count passes and the duplicate name is what fails.
    const std::string at_bound =
        dir.Write("bound.json", Benchmark("[64, 64]", RepeatedFrames(kMaxSequenceFrames)));
    CHECK_INPUT_ERROR(ReadBenchmarkJson(at_bound), "duplicate frame");
  }
  SECTION("cameras.json frames") {
    std::string text = R"({"image_size": [64, 64], "frames": {)";
    text.reserve(16 * kMaxSequenceFrames);
    for (size_t i = 0; i <= kMaxSequenceFrames; ++i) {
      text += (i ? ",\"" : "\"") + std::to_string(i) + "\":0";
    }
    text += "}}";
    const auto start = std::chrono::steady_clock::now();
    CHECK_INPUT_ERROR(ReadCamerasJson(dir.Write("cameras.json", text)), "1000001 frames");
    // Building the object is linear (nlohmann's ordered_json parser alone took hours here).
    CHECK(SecondsSince(start) < 30.0);
  }
  SECTION("frame_list.txt lines of one segment") {
    const std::filesystem::path root = dir.File("gt");
    std::filesystem::create_directories(root / "p" / "tracked_mesh" / "e");
    std::ofstream(root / "benchmark.json") << Benchmark("[64, 64]", "");
    std::ofstream(root / "t.json")
        << R"({"name": "t", "num_vertices": 3, "regions": {"face": [0]}})";
    std::ofstream(root / "p" / "KRT")
        << "c\n10 0 5\n0 10 5\n0 0 1\n0 0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 10\n";
    {
      std::ofstream list(root / "p" / "frame_list.txt");
      for (size_t i = 0; i <= kMaxSequenceFrames; ++i) list << "e " << i << "\n";
    }
    CHECK_INPUT_ERROR(LoadGroundTruth(root.string()), "frame_list.txt:1000001: segment e has more");
  }
}

TEST_CASE("JSON objects with many keys parse in linear time; duplicates and deep nesting fail") {
  TempDir dir;
  std::string text = "{";
  for (int i = 0; i < 200000; ++i)
    text += (i ? ",\"" : "\"") + std::to_string(i) + "\":" + std::to_string(i);
  text += "}";
  const auto start = std::chrono::steady_clock::now();
  const nlohmann::ordered_json json = ReadJsonFile(dir.Write("keys.json", text));
  CHECK(SecondsSince(start) < 20.0);  // was O(n^2): ~7 min for 200k keys
  REQUIRE(json.size() == 200000);
  CHECK(json.begin().key() == "0");  // file order kept (ordered_json)
  CHECK(json.at("123456").get<int>() == 123456);
  CHECK((--json.end()).key() == "199999");

  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("dup.json", R"({"a": 1, "b": {"c": 2}, "a": 3})")),
                    "dup.json: invalid JSON: duplicate key \"a\"");
  // The same key in different objects is fine.
  CHECK(ReadJsonFile(dir.Write("nodup.json", R"({"a": {"a": 1}, "b": [{"a": 2}]})"))["b"][0]["a"] ==
        2);
  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("deep.json", std::string(100000, '['))),
                    "deep.json: invalid JSON: nested deeper than 64 levels");
  CHECK(ReadJsonFile(dir.Write("ok_depth.json", std::string(64, '[') + std::string(64, ']')))
            .is_array());
  // Syntax errors keep their line and column.
  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("syntax.json", "{\n  \"a\": [1, 2,,]\n}")),
                    "syntax.json:2:");
  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("overflow.json", "[1e999]")), "overflow.json");
}

TEST_CASE("frame names from frame_list.txt must be safe file names") {
  TempDir dir;
  const std::filesystem::path root = dir.File("gt");
  std::filesystem::create_directories(root / "p" / "tracked_mesh" / "e");
  std::ofstream(root / "benchmark.json") << Benchmark("[64, 64]", "");
  std::ofstream(root / "t.json") << R"({"name": "t", "num_vertices": 3, "regions": {"face": [0]}})";
  std::ofstream(root / "p" / "KRT")
      << "c\n10 0 5\n0 10 5\n0 0 1\n0 0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 10\n";
  std::ofstream(root / "p" / "frame_list.txt") << "e 0\ne ../../x\n";
  // Error maps are written as error_maps/<method>/<sequence>_<frame>.png: "../../x" would leave
  // --out.
  CHECK_INPUT_ERROR(LoadGroundTruth(root.string()),
                    "frame_list.txt:2: frame name cannot be used as a file name");
}

}  // namespace
}  // namespace ssme
