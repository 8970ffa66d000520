// Limits (protocol 6.5): inputs beyond sane bounds are refused with a message naming the file
// before they can exhaust memory or time. Each limit is probed just beyond its bound (and, where
// cheap, at the bound) so a check that moved or vanished fails here.

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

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
  CHECK_INPUT_ERROR(ReadJsonFile(SparseFile(dir, "huge.json", two_gb), kMaxOutputJsonBytes),
                    "huge.json");
  CHECK_INPUT_ERROR(ReadHeadPose(SparseFile(dir, "pose.txt", two_gb)), "pose.txt");
  // The limits themselves: just above each one.
  CHECK_INPUT_ERROR(ReadObj(SparseFile(dir, "a.obj", kMaxMeshFileBytes + 1)), "a.obj");
  CHECK_INPUT_ERROR(ReadKrt(SparseFile(dir, "KRT2", (uintmax_t{64} << 20) + 1)), "KRT2");
  CHECK_INPUT_ERROR(
      ReadBenchmarkJson(SparseFile(dir, "benchmark.json", kMaxBenchmarkJsonBytes + 1)),
      "benchmark.json: file is");
  CHECK_INPUT_ERROR(ReadMethodJson(SparseFile(dir, "method.json", kMaxMethodJsonBytes + 1)),
                    "method.json: file is");
  CHECK_INPUT_ERROR(ReadCamerasJson(SparseFile(dir, "cameras.json", kMaxCameraJsonBytes + 1)),
                    "cameras.json: file is");
  CHECK_INPUT_ERROR(ReadTopologyJson(SparseFile(dir, "topology.json", kMaxTopologyJsonBytes + 1)),
                    "topology.json: file is");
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
  // In the JSON files the size and memory limits of protocol 6.5 come first: 1 M frame names of
  // one byte need 80 MB of DOM, more than a 4 MiB benchmark.json may take, and 1 M cameras.json
  // entries more than 16 MiB of text or its memory bound.
  SECTION("benchmark.json frames") {
    const std::string path =
        dir.Write("benchmark.json", Benchmark("[64, 64]", RepeatedFrames(kMaxSequenceFrames + 1)));
    CHECK_INPUT_ERROR(ReadBenchmarkJson(path), "benchmark.json: invalid JSON: its structure needs");
  }
  SECTION("cameras.json frames") {
    std::string text = R"({"image_size": [64, 64], "frames": {)";
    text.reserve(16 * kMaxSequenceFrames);
    for (size_t i = 0; i <= kMaxSequenceFrames; ++i) {
      text += (i ? ",\"" : "\"") + std::to_string(i) + "\":0";
    }
    text += "}}";
    const auto start = std::chrono::steady_clock::now();
    CHECK_INPUT_ERROR(ReadCamerasJson(dir.Write("cameras.json", text)),
                      "cameras.json: invalid JSON: its structure needs");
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
  const nlohmann::ordered_json json =
      ReadJsonFile(dir.Write("keys.json", text), kMaxCameraJsonBytes);
  CHECK(SecondsSince(start) < 20.0);  // was O(n^2): ~7 min for 200k keys
  REQUIRE(json.size() == 200000);
  CHECK(json.begin().key() == "0");  // file order kept (ordered_json)
  CHECK(json.at("123456").get<int>() == 123456);
  CHECK((--json.end()).key() == "199999");

  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("dup.json", R"({"a": 1, "b": {"c": 2}, "a": 3})"),
                                 kMaxCameraJsonBytes),
                    "dup.json: invalid JSON: duplicate key \"a\"");
  // The same key in different objects is fine.
  CHECK(ReadJsonFile(dir.Write("nodup.json", R"({"a": {"a": 1}, "b": [{"a": 2}]})"),
                     kMaxCameraJsonBytes)["b"][0]["a"] == 2);
  CHECK_INPUT_ERROR(
      ReadJsonFile(dir.Write("deep.json", std::string(100000, '[')), kMaxCameraJsonBytes),
      "deep.json: invalid JSON: nested deeper than 64 levels");
  CHECK(ReadJsonFile(dir.Write("ok_depth.json", std::string(64, '[') + std::string(64, ']')),
                     kMaxCameraJsonBytes)
            .is_array());
  // Syntax errors keep their line and column.
  CHECK_INPUT_ERROR(
      ReadJsonFile(dir.Write("syntax.json", "{\n  \"a\": [1, 2,,]\n}"), kMaxCameraJsonBytes),
      "syntax.json:2:");
  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("overflow.json", "[1e999]"), kMaxCameraJsonBytes),
                    "overflow.json");
}

TEST_CASE("JSON whose parsed form would outgrow its memory bound is refused while it is read") {
  TempDir dir;
  // 4 MB of empty arrays: ~100 bytes of DOM per 3 bytes of text, over 3 x size + 64 MiB.
  std::string tiny = "[";
  while (tiny.size() < (size_t{4} << 20)) tiny += "[],";
  tiny += "[]]";
  CHECK_INPUT_ERROR(ReadJsonFile(dir.Write("tiny.json", tiny), kMaxCameraJsonBytes),
                    "tiny.json: invalid JSON: its structure needs more than 76 MB");
  // The same size of numbers is within the bound and reads.
  std::string numbers = "[";
  while (numbers.size() < (size_t{4} << 20)) numbers += "0.25,";
  numbers += "1]";
  const nlohmann::ordered_json json =
      ReadJsonFile(dir.Write("numbers.json", numbers), kMaxCameraJsonBytes);
  CHECK(json.size() == (numbers.size() - 2) / 5 + 1);
  CHECK(json.back().get<double>() == 1.0);
}

#if defined(__SANITIZE_ADDRESS__)
#define SSME_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SSME_TEST_ASAN 1
#endif
#endif

// The readers a child process runs on a file (the hidden test case below), by kind.
void ReadJsonOfKind(const std::string& kind, const std::string& path) {
  if (kind == "benchmark") ReadBenchmarkJson(path);
  if (kind == "cameras") ReadCamerasJson(path);
  if (kind == "topology") ReadTopologyJson(path);
  if (kind == "method") ReadMethodJson(path);
}

// A line "<key>: <n> kB" of /proc/self/status, in bytes.
size_t ProcStatusBytes(const std::string& key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  }
  return 0;
}

// Run by ReadingPeakBytes in a fresh process of this test program: reads one file and writes how
// far the process's peak resident memory (VmHWM) rose above its resident size before reading.
// The program's own few tens of MB (the shared libraries of OpenCV's image codecs) are not the
// reading's.
TEST_CASE("json memory child", "[.json-memory-child]") {
  const char* kind = std::getenv("SSME_JSON_MEMORY_KIND");
  const char* path = std::getenv("SSME_JSON_MEMORY_FILE");
  const char* out = std::getenv("SSME_JSON_MEMORY_OUT");
  REQUIRE(kind != nullptr);
  REQUIRE(path != nullptr);
  REQUIRE(out != nullptr);
  const size_t before = ProcStatusBytes("VmRSS");
  try {
    ReadJsonOfKind(kind, path);
  } catch (const InputError&) {
  }
  const size_t peak = ProcStatusBytes("VmHWM");
  std::ofstream(out) << (peak > before ? peak - before : 0) << "\n";
}

// How much resident memory reading `path` as `kind` takes, in bytes, measured in a new process of
// this test program (a forked or spawned child would count this process's pages).
size_t ReadingPeakBytes(const std::string& kind, const std::string& path) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string out = path + ".peak";
  const std::string kind_env = "SSME_JSON_MEMORY_KIND=" + kind;
  const std::string file_env = "SSME_JSON_MEMORY_FILE=" + path;
  const std::string out_env = "SSME_JSON_MEMORY_OUT=" + out;
  std::vector<char*> argv = {const_cast<char*>(self.c_str()),
                             const_cast<char*>("json memory child"), nullptr};
  std::vector<char*> envp = {const_cast<char*>(kind_env.c_str()),
                             const_cast<char*>(file_env.c_str()),
                             const_cast<char*>(out_env.c_str()), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), envp.data()) == 0);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  size_t bytes = 0;
  std::ifstream(out) >> bytes;
  REQUIRE(bytes > 0);
  return bytes;
}

// A file of at most `limit` bytes: `head`, then item(0), item(1), ... joined by ',', then `tail`.
std::string FillTo(size_t limit, const std::string& head,
                   const std::function<std::string(size_t)>& item, const std::string& tail) {
  std::string text = head;
  text.reserve(limit);
  for (size_t i = 0;; ++i) {
    const std::string next = (i ? "," : "") + item(i);
    if (text.size() + next.size() + tail.size() > limit) break;
    text += next;
  }
  return text + tail;
}

TEST_CASE("reading any JSON file up to its size limit peaks below 4 x its size + 100 MB",
          "[memory]") {
#if defined(SSME_TEST_ASAN)
  WARN("AddressSanitizer's shadow memory makes resident sizes meaningless: not measured");
  return;
#endif
  TempDir dir;
  struct Case {
    std::string name, kind;
    size_t limit;
    std::string head;
    std::function<std::string(size_t)> item;
    std::string tail;
  };
  const auto same = [](std::string text) { return [text](size_t) { return text; }; };
  const std::string camera = R"({"K": [[1,0,0],[0,1,0],[0,0,1]], "R": [[1,0,0],[0,1,0],[0,0,1]],)"
                             R"( "t": [0,0,1]})";
  const std::vector<Case> cases = {
      // The most memory per byte each kind can hold while valid, and some that are not.
      {"frames.json", "benchmark", kMaxBenchmarkJsonBytes,
       R"({"name": "b", "image_size": [64, 64], "topology": "t.json", "sequences": [)"
       R"({"id": "s", "subject": "a", "segment": "b", "camera": "c", "frames": [)",
       [](size_t i) { return "\"" + std::to_string(i) + "\""; }, "]}]}"},
      {"arrays.json", "benchmark", kMaxBenchmarkJsonBytes, R"({"extra": [)", same("[]"), "]}"},
      {"cameras.json", "cameras", kMaxCameraJsonBytes, R"({"image_size": [64, 64], "frames": {)",
       [&camera](size_t i) { return "\"" + std::to_string(i) + "\": " + camera; }, "}}"},
      {"zeros.json", "cameras", kMaxCameraJsonBytes, R"({"extra": [)", same("0"), "]}"},
      {"topology.json", "topology", kMaxTopologyJsonBytes, R"({"num_vertices": 3, "triangles": [)",
       same("[0,1,2]"), "]}"},
      {"objects.json", "method", kMaxMethodJsonBytes, R"({"extra": [)", same("{}"), "]}"},
  };
  for (const Case& c : cases) {
    std::string path;
    size_t size = 0;
    {
      const std::string text = FillTo(c.limit, c.head, c.item, c.tail);
      REQUIRE(text.size() <= c.limit);
      REQUIRE(text.size() > c.limit - 400);
      path = dir.Write(c.name, text);
      size = text.size();
    }
    const size_t peak = ReadingPeakBytes(c.kind, path);
    INFO(c.name << ": " << size << " bytes, reading took " << (peak >> 20) << " MiB");
    CHECK(peak <= 4 * size + 100'000'000);
  }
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
