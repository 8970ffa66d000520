#include "adapters/ground_truth.h"

#include <catch2/catch.hpp>
#include <thread>

#include "adapters/test_util.h"
#include "core/error.h"

namespace ssme {
namespace {

using test::WriteText;

// Multiface-style tree: subject "s1" with KRT cameras "400002" and "400004", segment "E01" with
// frames 2, 10, 1 (as .obj) and segment "E02" with .bin frames 000005, 000006.
struct Tree {
  std::string dir;
  test::FaceSurface face = test::MakeFaceSurface(5);
};

std::string KrtText() {
  return "400002\n"
         "1000 0 512\n0 1100 384\n0 0 1\n"
         "0.1 -0.01 0.001 0.002 0.0\n"
         "1 0 0 10\n0 1 0 -20\n0 0 1 1000\n\n"
         "400004\n"
         "2000 0 100\n0 2000 200\n0 0 1\n"
         "0 0 0 0 0\n"
         "0 -1 0 0\n1 0 0 0\n0 0 1 900\n\n";
}

std::vector<Eigen::Vector3f> Shifted(const std::vector<Eigen::Vector3f>& v, float dx) {
  std::vector<Eigen::Vector3f> out = v;
  for (auto& p : out) p.x() += dx;
  return out;
}

Tree MakeTree(const std::string& name, const std::string& sequences_json,
              const std::string& extra_benchmark = "", bool topology_triangles = false) {
  Tree tree;
  tree.dir = test::ScratchDir(name);
  const std::string s1 = tree.dir + "/s1";
  WriteText(s1 + "/KRT", KrtText());
  for (const auto& [frame, dx] :
       std::vector<std::pair<std::string, float>>{{"2", 2}, {"10", 10}, {"1", 1}}) {
    test::WriteObjText(s1 + "/tracked_mesh/E01/" + frame + ".obj", Shifted(tree.face.vertices, dx),
                       tree.face.triangles);
  }
  test::WriteBin(s1 + "/tracked_mesh/E02/000005.bin", Shifted(tree.face.vertices, 5));
  test::WriteBin(s1 + "/tracked_mesh/E02/000006.bin", Shifted(tree.face.vertices, 6));
  WriteText(tree.dir + "/topo.json",
            test::TopologyJson("grid5", tree.face.vertices.size(), tree.face.keypoints, true,
                               topology_triangles ? &tree.face.triangles : nullptr));
  WriteText(tree.dir + "/benchmark.json",
            fmt::format("{{\"name\": \"t\", \"image_size\": [1024, 768], \"units\": \"mm\", "
                        "\"topology\": \"topo.json\"{}, \"sequences\": [{}]}}",
                        extra_benchmark, sequences_json));
  return tree;
}

const char* kSeqE01 = R"({"id": "a", "subject": "s1", "segment": "E01", "camera": "400002"})";
const char* kSeqE02 = R"({"id": "b", "subject": "s1", "segment": "E02", "camera": "400004"})";

TEST_CASE("GT: mesh files sorted numerically, KRT camera, obj vertices") {
  const Tree tree = MakeTree("numeric", kSeqE01);
  const GtDataset gt = LoadGroundTruth(tree.dir);
  REQUIRE(gt.sequences.size() == 1);
  const GtSequence& seq = gt.sequences[0];
  CHECK(seq.definition.frames == std::vector<std::string>{"1", "2", "10"});
  CHECK(gt.definition.width == 1024);
  CHECK(seq.camera.fx == 1000);
  CHECK(seq.camera.fy == 1100);
  CHECK(seq.camera.cx == 512);
  CHECK(seq.camera.distortion.coeffs[0] == Approx(0.1));
  CHECK(seq.camera.cam_from_world.translation.z() == 1000);
  REQUIRE(seq.source->NumFrames() == 3);
  CHECK(seq.source->FrameName(2) == "10");
  const MeshFrame frame = seq.source->LoadFrame(2);
  REQUIRE(frame.vertices.size() == tree.face.vertices.size());
  CHECK(frame.vertices[3].x() == Approx(tree.face.vertices[3].x() + 10));
  CHECK(seq.source->Triangles() == tree.face.triangles);
  CHECK(std::get<PinholeCamera>(frame.camera).fx == 1000);
}

TEST_CASE("GT: frame_list.txt order and segment filter, frames from benchmark.json") {
  Tree tree = MakeTree("framelist", kSeqE01);
  WriteText(tree.dir + "/s1/frame_list.txt", "E02 000005\nE01 10\n\nE01 1\r\nE03 7\n");
  CHECK(LoadGroundTruth(tree.dir).sequences[0].definition.frames ==
        std::vector<std::string>{"10", "1"});
  tree = MakeTree("framesjson",
                  R"({"id": "a", "subject": "s1", "segment": "E01", "camera": "400002",
                      "frames": ["2", "1"]})");
  WriteText(tree.dir + "/s1/frame_list.txt", "E01 10\n");
  CHECK(LoadGroundTruth(tree.dir).sequences[0].definition.frames ==
        std::vector<std::string>{"2", "1"});
  // A frame_list.txt without lines for the segment falls back to the mesh files.
  tree = MakeTree("framelist_other", kSeqE01);
  WriteText(tree.dir + "/s1/frame_list.txt", "E02 000005\n");
  CHECK(LoadGroundTruth(tree.dir).sequences[0].definition.frames ==
        std::vector<std::string>{"1", "2", "10"});
}

TEST_CASE("GT: .bin meshes take the topology triangles, else the segment's first .obj") {
  Tree tree = MakeTree("bin_topology", kSeqE02, "", /*topology_triangles=*/true);
  GtDataset gt = LoadGroundTruth(tree.dir);
  CHECK(gt.sequences[0].definition.frames == std::vector<std::string>{"000005", "000006"});
  CHECK(gt.sequences[0].source->Triangles() == tree.face.triangles);
  const MeshFrame frame = gt.sequences[0].source->LoadFrame(1);
  CHECK(frame.vertices[7].x() == tree.face.vertices[7].x() + 6);
  CHECK(std::get<PinholeCamera>(frame.camera).cam_from_world.rotation(0, 1) == -1);

  tree = MakeTree("bin_no_triangles", kSeqE02);
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("carry no triangles"));
  std::vector<Triangle> reversed = tree.face.triangles;
  for (auto& t : reversed) std::swap(t[1], t[2]);
  test::WriteObjText(tree.dir + "/s1/tracked_mesh/E02/000004.obj", tree.face.vertices, reversed);
  WriteText(tree.dir + "/s1/frame_list.txt", "E02 000005\nE02 000006\n");
  gt = LoadGroundTruth(tree.dir);
  CHECK(gt.sequences[0].source->Triangles() == reversed);
}

void WriteHeadPoses(const Tree& tree, const std::vector<std::string>& frames) {
  for (const std::string& frame : frames) {
    // "10" also carries the optional 4th row.
    WriteText(
        tree.dir + "/s1/tracked_mesh/E01/" + frame + "_transform.txt",
        frame == "10" ? "0 -1 0 5\n1 0 0 6\n0 0 1 7\n0 0 0 1\n" : "0 -1 0 5\n1 0 0 6\n0 0 1 7\n");
  }
}

// Frame "1" (x shifted by 1) under the transform of WriteHeadPoses.
void CheckPoseApplied(const GtDataset& gt, const Tree& tree) {
  const MeshFrame frame = gt.sequences[0].source->LoadFrame(0);
  const Eigen::Vector3f x = tree.face.vertices[4] + Eigen::Vector3f(1, 0, 0);
  CHECK(frame.vertices[4].x() == Approx(-x.y() + 5));
  CHECK(frame.vertices[4].y() == Approx(x.x() + 6));
  CHECK(frame.vertices[4].z() == Approx(x.z() + 7));
  CHECK_NOTHROW(gt.sequences[0].source->LoadFrame(2));
}

TEST_CASE("GT: head pose X' = R X + t from <frame>_transform.txt, by default") {
  // Every frame has a transform: applied without any option, by benchmark.json true or GtOptions.
  for (int how = 0; how < 3; ++how) {
    const Tree tree = MakeTree(fmt::format("headpose{}", how), kSeqE01,
                               how == 1 ? ", \"options\": {\"apply_head_pose\": true}" : "");
    WriteHeadPoses(tree, {"1", "2", "10"});
    GtOptions options;
    if (how == 2) options.apply_head_pose = true;
    const GtDataset gt = LoadGroundTruth(tree.dir, options);
    const GtSequence& seq = gt.sequences[0];
    CHECK(seq.head_pose_applied);
    CHECK(seq.head_pose_files == 3);
    REQUIRE(seq.head_pose_paths.size() == 3);
    CHECK(seq.head_pose_paths[2] == tree.dir + "/s1/tracked_mesh/E01/10_transform.txt");
    CheckPoseApplied(gt, tree);
  }
  // No transform file: nothing to apply.
  {
    const Tree tree = MakeTree("headpose_none", kSeqE01);
    const GtDataset gt = LoadGroundTruth(tree.dir);
    CHECK_FALSE(gt.sequences[0].head_pose_applied);
    CHECK(gt.sequences[0].head_pose_files == 0);
    CHECK(gt.sequences[0].head_pose_paths.empty());
    CHECK(gt.sequences[0].source->LoadFrame(0).vertices[4] ==
          tree.face.vertices[4] + Eigen::Vector3f(1, 0, 0));
  }
  // apply_head_pose false: the files are ignored (also a broken one).
  {
    const Tree tree =
        MakeTree("headpose_off", kSeqE01, ", \"options\": {\"apply_head_pose\": false}");
    WriteHeadPoses(tree, {"1", "2"});
    WriteText(tree.dir + "/s1/tracked_mesh/E01/10_transform.txt", "not a pose\n");
    const GtDataset gt = LoadGroundTruth(tree.dir);
    CHECK_FALSE(gt.sequences[0].head_pose_applied);
    CHECK(gt.sequences[0].head_pose_files == 3);
    CHECK(gt.sequences[0].head_pose_paths.empty());
    CHECK(gt.sequences[0].source->LoadFrame(0).vertices[4] ==
          tree.face.vertices[4] + Eigen::Vector3f(1, 0, 0));
    // GtOptions overrides benchmark.json.
    GtOptions options;
    options.apply_head_pose = true;
    REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir, options),
                        Catch::Contains("10_transform.txt:1") && Catch::Contains("4 numbers"));
  }
}

TEST_CASE("GT: head pose files on some frames only, or on none with apply_head_pose true") {
  const Tree tree = MakeTree("headpose_mixed", kSeqE01);
  WriteHeadPoses(tree, {"2"});
  // Frames 1 and 10 have none: listed, with the count and the folder.
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir),
                      Catch::Contains("benchmark.json: sequences[0] (\"a\")") &&
                          Catch::Contains("2 of 3 frames have no head pose") &&
                          Catch::Contains("tracked_mesh/E01") && Catch::Contains(": 1, 10;") &&
                          Catch::Contains("apply_head_pose"));
  GtOptions off;
  off.apply_head_pose = false;
  CHECK_FALSE(LoadGroundTruth(tree.dir, off).sequences[0].head_pose_applied);

  // Many frames: the first five and the count of the others.
  const Tree many = MakeTree("headpose_many", kSeqE02, "", true);
  for (int f = 7; f < 20; ++f) {
    test::WriteBin(many.dir + fmt::format("/s1/tracked_mesh/E02/{:06d}.bin", f),
                   many.face.vertices);
  }
  WriteText(many.dir + "/s1/tracked_mesh/E02/000012_transform.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  REQUIRE_THROWS_WITH(LoadGroundTruth(many.dir),
                      Catch::Contains("14 of 15 frames") &&
                          Catch::Contains("000005, 000006, 000007, 000008, 000009, ... (9 more)"));

  const Tree none =
      MakeTree("headpose_missing", kSeqE01, ", \"options\": {\"apply_head_pose\": true}");
  REQUIRE_THROWS_WITH(LoadGroundTruth(none.dir), Catch::Contains("frame 1:") &&
                                                     Catch::Contains("1_transform.txt") &&
                                                     Catch::Contains("apply_head_pose is true"));
  WriteText(tree.dir + "/bad_transform.txt", "1 0 0 0\n0 2 0 0\n0 0 1 0\n");
  REQUIRE_THROWS_WITH(ReadHeadPose(tree.dir + "/bad_transform.txt"),
                      Catch::Contains("bad_transform.txt") && Catch::Contains("not a rotation"));
  WriteText(tree.dir + "/short_transform.txt", "1 0 0 0\n0 1 0\n");
  REQUIRE_THROWS_WITH(ReadHeadPose(tree.dir + "/short_transform.txt"),
                      Catch::Contains("short_transform.txt:2"));
  // A broken transform of an applied sequence is refused when the tree is loaded.
  WriteHeadPoses(tree, {"1", "10"});
  WriteText(tree.dir + "/s1/tracked_mesh/E01/10_transform.txt", "1 0 0 0\n0 1 0 0\n0 0 -1 0\n");
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir),
                      Catch::Contains("E01/10_transform.txt") && Catch::Contains("not a rotation"));
}

TEST_CASE("GT: frame spacing, the usual step and its gaps (protocol 5.6)") {
  auto spacing = [](std::vector<std::string> frames) { return ComputeFrameSpacing(frames); };
  // Multiface lists every third frame; one dropped frame is a gap of 6.
  FrameSpacing s = spacing({"000102", "000105", "000108", "000114", "000117"});
  REQUIRE(s.step);
  CHECK(*s.step == 3);
  REQUIRE(s.gaps.size() == 1);
  CHECK(s.gaps[0] == FrameGap{"000108", "000114", 6});
  CHECK(FrameGapWarning(s.gaps[0], 3) ==
        "frame gap: 000108 -> 000114 is a step of 6, the usual step is 3");
  // Even count of differences: the lower middle value (a difference that occurs).
  s = spacing({"0", "1", "2", "4", "6"});  // steps 1, 1, 2, 2
  CHECK(*s.step == 1);
  CHECK(s.gaps == std::vector<FrameGap>{{"2", "4", 2}, {"4", "6", 2}});
  s = spacing({"10", "20"});
  CHECK(*s.step == 10);
  CHECK(s.gaps.empty());
  // Listed order, not numeric order: a step back is a gap too.
  s = spacing({"5", "6", "7", "3", "4"});  // steps 1, 1, -4, 1
  CHECK(*s.step == 1);
  CHECK(s.gaps == std::vector<FrameGap>{{"7", "3", -4}});
  // No step: one frame, a name that is not all digits, more than 18 significant digits.
  CHECK_FALSE(spacing({"000102"}).step);
  CHECK_FALSE(spacing({"000102", "a000105"}).step);
  CHECK(spacing({"000102", "a000105"}).gaps.empty());
  CHECK_FALSE(spacing({"1", "1234567890123456789"}).step);
  CHECK(*spacing({"0", "00999999999999999999"}).step == 999999999999999999);

  // Through the loader: frames from frame_list.txt.
  Tree tree = MakeTree("spacing", kSeqE01);
  WriteText(tree.dir + "/s1/frame_list.txt", "E01 1\nE01 2\nE01 10\n");
  const GtDataset gt = LoadGroundTruth(tree.dir);
  const GtSequence& seq = gt.sequences[0];
  CHECK(*seq.spacing.step == 1);
  CHECK(seq.spacing.gaps == std::vector<FrameGap>{{"2", "10", 8}});
  CHECK(seq.frames_source == tree.dir + "/s1/frame_list.txt");
}

TEST_CASE("GT: errors name the file and the problem") {
  Tree tree = MakeTree("err_camera", R"({"id": "a", "subject": "s1", "segment": "E01",
                                         "camera": "999"})");
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("\"999\"") &&
                                                     Catch::Contains("KRT") &&
                                                     Catch::Contains("400002, 400004"));

  tree = MakeTree("err_frame", R"({"id": "a", "subject": "s1", "segment": "E01",
                                   "camera": "400002", "frames": ["1", "3"]})");
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("frame 3"));

  tree = MakeTree("err_framelist", kSeqE01);
  WriteText(tree.dir + "/s1/frame_list.txt", "E01 1\nE01 2 extra\n");
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("frame_list.txt:2"));

  tree = MakeTree("err_segment", R"({"id": "a", "subject": "s1", "segment": "E09",
                                     "camera": "400002"})");
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("tracked_mesh/E09"));

  // Vertex count checked on load, naming the mesh file.
  tree = MakeTree("err_count", kSeqE01);
  std::vector<Eigen::Vector3f> fewer(tree.face.vertices.begin(), tree.face.vertices.end() - 1);
  test::WriteObjText(tree.dir + "/s1/tracked_mesh/E01/2.obj", fewer, {{0, 1, 2}});
  const GtDataset gt = LoadGroundTruth(tree.dir);
  REQUIRE_THROWS_WITH(gt.sequences[0].source->LoadFrame(1),
                      Catch::Contains("2.obj") && Catch::Contains("24 vertices"));
  // A frame with other triangles.
  std::vector<Triangle> other = tree.face.triangles;
  other.pop_back();
  test::WriteObjText(tree.dir + "/s1/tracked_mesh/E01/10.obj", tree.face.vertices, other);
  REQUIRE_THROWS_WITH(gt.sequences[0].source->LoadFrame(2),
                      Catch::Contains("10.obj") && Catch::Contains("triangles differ"));

  tree = MakeTree("err_bin", kSeqE02, "", true);
  test::WriteBin(tree.dir + "/s1/tracked_mesh/E02/000006.bin", fewer);
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir).sequences[0].source->LoadFrame(1),
                      Catch::Contains("000006.bin"));

  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir + "/nowhere"), Catch::Contains("benchmark.json"));
  tree = MakeTree("err_dup", std::string(kSeqE01) + ", " + kSeqE01);
  REQUIRE_THROWS_WITH(LoadGroundTruth(tree.dir), Catch::Contains("sequences[1]"));
}

TEST_CASE("GT: LoadFrame is safe to call concurrently") {
  const Tree tree = MakeTree("threads", kSeqE01);
  const GtDataset gt = LoadGroundTruth(tree.dir);
  const FrameSource& source = *gt.sequences[0].source;
  std::vector<float> first_x(8 * 3);
  std::vector<std::thread> threads;
  for (int k = 0; k < 8; ++k) {
    threads.emplace_back([&, k] {
      for (size_t t = 0; t < 3; ++t) first_x[3 * k + t] = source.LoadFrame(t).vertices[0].x();
    });
  }
  for (auto& thread : threads) thread.join();
  for (int k = 0; k < 8; ++k) {
    CHECK(first_x[3 * k + 0] == tree.face.vertices[0].x() + 1);
    CHECK(first_x[3 * k + 1] == tree.face.vertices[0].x() + 2);
    CHECK(first_x[3 * k + 2] == tree.face.vertices[0].x() + 10);
  }
}

}  // namespace
}  // namespace ssme
