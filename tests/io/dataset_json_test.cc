#include "io/dataset_json.h"

#include "tests/io/io_test_util.h"

namespace ssme {
namespace {

using testing::TempDir;

const char* kBenchmark = R"({
  "name": "multiface-mini",
  "image_size": [2048, 1334],
  "units": "mm",
  "topology": "topology.json",
  "sequences": [
    {"id": "6795937_E001", "subject": "m--20180227--0000--6795937--GHS",
     "segment": "E001_Neutral_Eyes_Open", "camera": "400002", "frames": ["000102", "000105"]},
    {"id": "6795937_E057", "subject": "m--20180227--0000--6795937--GHS",
     "segment": "E057_Cheeks_Puffed", "camera": "400004"}
  ],
  "options": {"apply_head_pose": true}
})";

TEST_CASE("ReadBenchmarkJson reads a valid file", "[json]") {
  TempDir dir;
  const BenchmarkSpec definition = ReadBenchmarkJson(dir.Write("benchmark.json", kBenchmark));
  CHECK(definition.name == "multiface-mini");
  CHECK(definition.width == 2048);
  CHECK(definition.height == 1334);
  CHECK(definition.units == "mm");
  CHECK(definition.topology == "topology.json");
  REQUIRE(definition.sequences.size() == 2);
  CHECK(definition.sequences[0].id == "6795937_E001");
  CHECK(definition.sequences[0].subject == "m--20180227--0000--6795937--GHS");
  CHECK(definition.sequences[0].segment == "E001_Neutral_Eyes_Open");
  CHECK(definition.sequences[0].camera == "400002");
  CHECK(definition.sequences[0].frames == std::vector<std::string>{"000102", "000105"});
  CHECK(definition.sequences[1].frames.empty());
  CHECK(definition.options["apply_head_pose"] == true);
}

// kBenchmark with one substring replaced.
std::string Edit(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  return text.replace(pos, from.size(), to);
}

TEST_CASE("ReadBenchmarkJson schema errors name the file and the JSON path", "[json]") {
  TempDir dir;
  const std::string f = dir.File("benchmark.json");
  auto check = [&](const std::string& text, const std::string& message) {
    dir.Write("benchmark.json", text);
    CHECK_INPUT_ERROR(ReadBenchmarkJson(f), f + ": " + message);
  };
  check(Edit(kBenchmark, R"("camera": "400004")", R"("cam": "400004")"),
        "sequences[1].camera: missing");
  check(Edit(kBenchmark, R"("name": "multiface-mini",)", ""), "name: missing");
  check(Edit(kBenchmark, R"("name": "multiface-mini")", R"("name": 3)"),
        "name: expected a string, got integer");
  check(Edit(kBenchmark, "[2048, 1334]", "[2048]"), "image_size: expected [width, height]");
  check(Edit(kBenchmark, "[2048, 1334]", "[2048, 0]"),
        "image_size[1]: 0 is out of range [1, 16384]");
  check(Edit(kBenchmark, "[2048, 1334]", "[20000, 1334]"), "image_size[0]: 20000 is out of range");
  check(Edit(kBenchmark, "[2048, 1334]", "[2048.5, 1334]"),
        "image_size[0]: expected an integer, got number");
  check(Edit(kBenchmark, "[2048, 1334]", "[-5, 1334]"), "image_size[0]: -5 is out of range");
  check(Edit(kBenchmark, R"("6795937_E057")", R"("6795937_E001")"),
        "sequences[1].id: duplicate sequence id '6795937_E001'");
  check(
      Edit(kBenchmark, R"("6795937_E057")", R"("../../etc")"),
      "sequences[1].id: sequence id '../../etc' cannot be used as a file name (it contains a path "
      "separator); outputs must stay inside --out");
  check(Edit(kBenchmark, R"("6795937_E057")", R"("..")"),
        "sequences[1].id: sequence id '..' cannot be used as a file name (it is a relative "
        "directory)");
  check(
      Edit(kBenchmark, R"("6795937_E057")", R"(".hidden")"),
      "sequences[1].id: sequence id '.hidden' cannot be used as a file name (it starts with '.')");
  check(Edit(kBenchmark, R"("6795937_E057")", R"("a\\b")"),
        "sequences[1].id: sequence id 'a\\b' cannot be used as a file name (it contains a path "
        "separator)");
  check(Edit(kBenchmark, R"("6795937_E057")", R"("a\tb")"),
        "sequences[1].id: sequence id 'a?b' cannot be used as a file name (it contains a control "
        "character)");
  check(Edit(kBenchmark, R"("6795937_E057")", R"("")"),
        "sequences[1].id: sequence id '' cannot be used as a file name (it is empty)");
  check(Edit(kBenchmark, R"("6795937_E057")", "\"" + std::string(129, 'x') + "\""),
        "sequences[1].id: sequence id "
        "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...' cannot be used as a "
        "file name (it is 129 bytes long, more than 128)");
  check(Edit(kBenchmark, R"("E057_Cheeks_Puffed")", R"("../E057")"),
        "sequences[1].segment: segment");
  check(Edit(kBenchmark, R"(["000102", "000105"])", R"(["000102", "000102"])"),
        "sequences[0].frames[1]: duplicate frame '000102'");
  check(Edit(kBenchmark, R"(["000102", "000105"])", "[]"), "sequences[0].frames: empty frame list");
  check(Edit(kBenchmark, R"(["000102", "000105"])", "[102]"),
        "sequences[0].frames[0]: expected a string");
  check(Edit(kBenchmark, R"({"apply_head_pose": true})", "[]"),
        "options: expected an object, got array");
  // protocol 5.3: "mm" is the only unit.
  check(Edit(kBenchmark, R"("units": "mm")", R"("units": "cm")"),
        "units: \"cm\" is not accepted: the only unit is \"mm\"");
  check(Edit(kBenchmark, R"("units": "mm")", R"("units": "")"),
        "units: \"\" is not accepted: the only unit is \"mm\"");
  check(Edit(kBenchmark, R"("units": "mm")", R"("units": 1)"),
        "units: expected a string, got integer");
  // Without "units": millimetres.
  CHECK(ReadBenchmarkJson(dir.Write("no_units.json", Edit(kBenchmark, R"("units": "mm",)", "")))
            .units == "mm");
  check(R"({"name": "x", "image_size": [1, 1], "topology": "t", "sequences": []})",
        "sequences: no sequences");
  check(R"({"name": "x", "image_size": [1, 1], "topology": "t", "sequences": [3]})",
        "sequences[0]: expected an object, got integer");
  check("[1, 2]", "(top level): expected an object, got array");
}

TEST_CASE("ReadJsonFile reports syntax errors with line and column", "[json]") {
  TempDir dir;
  const std::string f =
      dir.Write("bad.json", "{\n  \"name\": \"x\",\n  \"image_size\": [1, 2,]\n}\n");
  CHECK_INPUT_ERROR(ReadJsonFile(f, kMaxCameraJsonBytes), f + ":3:23: invalid JSON: syntax error");
  const std::string e = dir.Write("empty.json", "");
  CHECK_INPUT_ERROR(ReadJsonFile(e, kMaxCameraJsonBytes), e + ":1:1: invalid JSON");
  const std::string u = dir.Write("utf8.json", "{\"name\": \"\xff\"}");
  CHECK_INPUT_ERROR(ReadJsonFile(u, kMaxCameraJsonBytes), u + ":1:");
  CHECK_INPUT_ERROR(ReadJsonFile(dir.File("none.json"), kMaxCameraJsonBytes),
                    "none.json: no such file");
  CHECK(ReadJsonFile(dir.Write("ok.json", "{\"b\": 1, \"a\": 2}"), kMaxCameraJsonBytes)
            .begin()
            .key() == "b");
}

TEST_CASE("ReadMethodJson", "[json]") {
  TempDir dir;
  const std::string f =
      dir.Write("method.json",
                R"({"name": "flowface", "adapter": "perspective", "topology": "flame.json",
          "category": "sequence", "options": {"temporal_sigma": 2.5}})");
  const MethodSpec m = ReadMethodJson(f);
  CHECK(m.name == "flowface");
  CHECK(m.adapter == "perspective");
  CHECK(m.topology == "flame.json");
  CHECK(m.category == "sequence");
  CHECK(m.options["temporal_sigma"] == 2.5);
  dir.Write("method.json", R"({"name": "deca", "adapter": "ortho_crop", "topology": "flame",
                              "category": "single-image"})");
  CHECK(ReadMethodJson(f).options.empty());
  dir.Write("method.json", R"({"name": "deca", "adapter": "ortho_crop", "topology": "flame",
                              "category": "video"})");
  CHECK_INPUT_ERROR(ReadMethodJson(f),
                    f + ": category: 'video' is not one of \"single-image\", \"sequence\"");
  // Method names are display names: '/' is fine, a ".." path component is not.
  dir.Write("method.json",
            R"({"name": "<script>alert(1)</script>", "adapter": "x", "topology": "t",
                "category": "sequence"})");
  CHECK(ReadMethodJson(f).name == "<script>alert(1)</script>");
  dir.Write("method.json",
            R"({"name": "../../x", "adapter": "x", "topology": "t", "category": "sequence"})");
  CHECK_INPUT_ERROR(ReadMethodJson(f),
                    f + ": name: method name cannot be used (it contains a '..' path component)");
  CHECK(UnsafeDisplayNameReason("/etc") == "it starts with a path separator");
  CHECK(UnsafeDisplayNameReason("DECA / coarse").empty());
  CHECK(UnsafeDisplayNameReason("a\x01b") == "it contains a control character");
  CHECK(UnsafeDisplayNameReason("") == "it is empty");
  CHECK(UnsafeDisplayNameReason(".") == "it contains a '.' path component");
  CHECK(UnsafeDisplayNameReason("x/./y") == "it contains a '.' path component");
  CHECK(UnsafeDisplayNameReason("a\\b") == "it contains a backslash");
  CHECK(UnsafeDisplayNameReason(".hidden").empty());
  CHECK(UnsafeDisplayNameReason(std::string(129, 'a')) == "it is 129 bytes long, more than 128");
  dir.Write("method.json", R"({"name": "a", "topology": "t", "category": "sequence"})");
  CHECK_INPUT_ERROR(ReadMethodJson(f), f + ": adapter: missing");
}

const char* kCameras = R"({"image_size": [512, 512],
  "camera": {"K": [[1000, 0, 256], [0, 1001, 255.5], [0, 0, 1]],
             "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [1, 2, 800],
             "dist": [0.1, -0.2, 0.001, 0.002, 0.05]}})";

TEST_CASE("ReadCamerasJson and ToPinholeCamera", "[json]") {
  TempDir dir;
  const std::string f = dir.Write("cameras.json", kCameras);
  const CamerasFile file = ReadCamerasJson(f);
  CHECK(file.width == 512);
  REQUIRE(file.camera.has_value());
  CHECK(file.frames.empty());
  const PinholeCamera cam = ToPinholeCamera(*file.camera, "here");
  CHECK(cam.fx == 1000);
  CHECK(cam.fy == 1001);
  CHECK(cam.cx == 256);
  CHECK(cam.cy == 255.5);
  CHECK(cam.distortion.coeffs == std::array<double, 8>{0.1, -0.2, 0.001, 0.002, 0.05, 0, 0, 0});
  CHECK(cam.cam_from_world.rotation == Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  CHECK(cam.cam_from_world.translation == Eigen::Vector3d(1, 2, 800));

  dir.Write("cameras.json", R"({"image_size": [640, 480], "frames": {
    "000001": {"K": [[500, 0, 320], [0, 500, 240], [0, 0, 1]], "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
               "t": [0, 0, 0], "dist": [1, 2, 3, 4, 5, 6, 7, 8]},
    "000002": {"K": [[600, 0, 320], [0, 600, 240], [0, 0, 1]], "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
               "t": [0, 0, 5], "dist": [0.5, 0, 0, 0]}}})");
  const CamerasFile frames = ReadCamerasJson(f);
  CHECK(!frames.camera.has_value());
  REQUIRE(frames.frames.size() == 2);
  CHECK(frames.frames.at("000001").dist.coeffs == std::array<double, 8>{1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(frames.frames.at("000002").K(0, 0) == 600);
  CHECK(frames.frames.at("000002").t.z() == 5);
  CHECK(frames.frames.at("000002").dist.coeffs[0] == 0.5);

  auto check = [&](const std::string& text, const std::string& message) {
    dir.Write("cameras.json", text);
    CHECK_INPUT_ERROR(ReadCamerasJson(f), f + ": " + message);
  };
  check(Edit(kCameras, "[0, 1001, 255.5]", "[0, 1001]"), "camera.K[1]: expected 3 numbers, got 2");
  check(Edit(kCameras, "[1000, 0, 256]", "[1000, 2, 256]"),
        "camera: K has non-zero skew K[0][1] = 2");
  check(Edit(kCameras, "[0, 0, 1]]", "[0, 0, 2]]"), "camera: third row of K is [0, 0, 2]");
  check(Edit(kCameras, "[1000, 0, 256]", "[-1000, 0, 256]"),
        "camera: focal lengths must be positive");
  check(Edit(kCameras, "[0, 0, -1]]", "[0, 0, 1]]"), "camera: R is not a rotation");
  check(Edit(kCameras, "[0, 0, -1]]", "[0, 0, -1.5]]"), "camera: R is not a rotation");
  check(Edit(kCameras, "[1, 2, 800]", "[1, 2]"), "camera.t: expected 3 numbers, got 2");
  check(Edit(kCameras, "[1, 2, 800]", "[1, \"2\", 800]"),
        "camera.t[1]: expected a number, got string");
  check(Edit(kCameras, "[1, 2, 800]", "[1, 2, 1e999]"),
        "invalid JSON: number overflow parsing '1e999'");
  check(Edit(kCameras, "0.001, 0.002, 0.05", "0.001"), "camera.dist: expected 4, 5 or 8 numbers");
  check(Edit(kCameras, "\"t\": [1, 2, 800],", ""), "camera.t: missing");
  check(Edit(kCameras, "\"camera\"", "\"cameras\""), "(top level): missing \"camera\"");
  check(R"({"image_size": [1, 1], "camera": {}, "frames": {}})",
        "(top level): has both \"camera\" and \"frames\"");
  check(R"({"image_size": [1, 1], "frames": {}})", "frames: no frames");
  check(R"({"image_size": [1, 1], "frames": {"../x": {}}})",
        "frames.../x: frame name cannot be used");
  check(R"({"image_size": [1, 1], "frames": {"7": {"R": []}}})", "frames.7.K: missing");

  CameraJson skew;
  skew.K(0, 1) = 0.1;
  CHECK_INPUT_ERROR(ToPinholeCamera(skew, "pred/x/cameras.json: frames.3"),
                    "pred/x/cameras.json: frames.3: K has non-zero skew");
}

const char* kTopology = R"({"name": "tiny", "num_vertices": 6,
  "regions": {"face": [0, 1, 2, 3, 4, 5], "eyes": [0, 1], "nose": [4]},
  "keypoints7": [{"vertex": 0}, {"vertex": 1}, {"vertex": 2}, {"vertex": 3},
                 {"triangle": [3, 4, 5], "bary": [0.25, 0.25, 0.5]}, {"vertex": 5}, {"vertex": 4}],
  "triangles": [[0, 1, 2], [3, 4, 5]]})";

TEST_CASE("Topology JSON read, checks and round trip", "[json]") {
  TempDir dir;
  const std::string f = dir.Write("topology.json", kTopology);
  const Topology t = ReadTopologyJson(f);
  CHECK(t.name == "tiny");
  CHECK(t.num_vertices == 6);
  CHECK(t.region_names == std::vector<std::string>{"face", "eyes", "nose"});  // file order
  CHECK(t.region_vertices[1] == std::vector<uint32_t>{0, 1});
  CHECK(t.RegionIndex("nose") == 2);
  REQUIRE(t.keypoints7.size() == 7);
  CHECK(t.keypoints7[0].vertices == std::array<uint32_t, 3>{0, 0, 0});
  CHECK(t.keypoints7[0].bary == std::array<double, 3>{1, 0, 0});
  CHECK(t.keypoints7[4].vertices == std::array<uint32_t, 3>{3, 4, 5});
  CHECK(t.keypoints7[4].bary == std::array<double, 3>{0.25, 0.25, 0.5});
  REQUIRE(t.triangles.has_value());
  CHECK(*t.triangles == std::vector<Triangle>{{0, 1, 2}, {3, 4, 5}});

  const std::string out = dir.File("written.json");
  WriteTopologyJson(out, t);
  const Topology back = ReadTopologyJson(out);
  CHECK(back.name == t.name);
  CHECK(back.num_vertices == t.num_vertices);
  CHECK(back.region_names == t.region_names);
  CHECK(back.region_vertices == t.region_vertices);
  REQUIRE(back.keypoints7.size() == 7);
  for (int k = 0; k < 7; ++k) {
    CHECK(back.keypoints7[k].vertices == t.keypoints7[k].vertices);
    CHECK(back.keypoints7[k].bary == t.keypoints7[k].bary);
  }
  CHECK(back.triangles == t.triangles);
  CHECK(testing::ReadAll(out).find("{\"vertex\":0}") != std::string::npos);

  Topology minimal;
  minimal.name = "pred";
  minimal.num_vertices = 3;
  WriteTopologyJson(out, minimal);
  const Topology m = ReadTopologyJson(out);
  CHECK(m.region_names.empty());
  CHECK(m.keypoints7.empty());
  CHECK(!m.triangles.has_value());

  auto check = [&](const std::string& text, const std::string& message) {
    dir.Write("topology.json", text);
    CHECK_INPUT_ERROR(ReadTopologyJson(f), f + ": " + message);
  };
  check(Edit(kTopology, "\"num_vertices\": 6", "\"num_vertices\": 0"),
        "num_vertices: 0 is out of range");
  check(Edit(kTopology, "[0, 1, 2, 3, 4, 5]", "[0, 1, 2, 3, 4, 6]"),
        "regions.face[5]: vertex 6 is out of range (num_vertices = 6)");
  check(Edit(kTopology, "[0, 1, 2, 3, 4, 5]", "[0, -1]"),
        "regions.face[1]: vertex -1 is out of range");
  check(Edit(kTopology, "\"nose\": [4]", "\"nose\": 4"),
        "regions.nose: expected an array, got integer");
  check(Edit(kTopology, "{\"vertex\": 5}, ", ""),
        "keypoints7: expected exactly 7 keypoints (NoW order), got 6");
  check(Edit(kTopology, "{\"vertex\": 5}", "{\"vertex\": 9}"),
        "keypoints7[5].vertex: vertex 9 is out of range");
  check(Edit(kTopology, "[0.25, 0.25, 0.5]", "[0.25, 0.25, 0.75]"),
        "keypoints7[4].bary: weights sum to 1.25 (must be 1 within 1e-6)");
  check(Edit(kTopology, "[0.25, 0.25, 0.5]", "[0.25, 0.75]"),
        "keypoints7[4].bary: expected 3 weights, got 2");
  check(Edit(kTopology, "[3, 4, 5], \"bary\"", "[3, 4, 6], \"bary\""),
        "keypoints7[4].triangle[2]: vertex 6 is out of range");
  check(Edit(kTopology, ", \"bary\": [0.25, 0.25, 0.5]", ""),
        "keypoints7[4]: expected {\"vertex\": i} or");
  check(Edit(kTopology, "{\"vertex\": 0}", "{\"vertex\": 0, \"bary\": [1, 0, 0]}"),
        "keypoints7[0]: give either");
  check(Edit(kTopology, "[[0, 1, 2], [3, 4, 5]]", "[[0, 1, 2], [3, 4]]"),
        "triangles[1]: expected 3 vertex ids, got 2");
  check(Edit(kTopology, "[[0, 1, 2], [3, 4, 5]]", "[[0, 1, 2], [3, 4, 6]]"),
        "triangles[1][2]: vertex 6 is out of range");
  check(Edit(kTopology, "\"regions\"", "\"region\""), "regions: missing");
  check(Edit(kTopology, "[0, 1, 2, 3, 4, 5]", "[0, 1.5]"),
        "regions.face[1]: expected a vertex id (integer), got number");
}

}  // namespace
}  // namespace ssme
