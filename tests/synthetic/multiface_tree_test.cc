// The synthetic Multiface-shaped tree (synthetic/multiface_tree.h): the download's layout, head
// poses that are never the identity, images of the camera's size, and byte-identical files for
// the same seed. (That the poses put the head-relative meshes where the rig sees the face is
// checked end to end: tests/e2e/cli_test.cc evaluates the posed GT against the tree, SSME 0.)

#include "synthetic/multiface_tree.h"

#include <fmt/format.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <map>

#include "adapters/ground_truth.h"
#include "io/file_io.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "io/png_io.h"

namespace ssme::synthetic {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("ssme_multiface_tree_{}_{}", name, getpid());
  fs::remove_all(dir);
  return dir;
}

std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& item : fs::recursive_directory_iterator(dir)) {
    if (item.is_regular_file()) {
      files[fs::relative(item.path(), dir).generic_string()] =
          ReadFileToString(item.path().string());
    }
  }
  return files;
}

TEST_CASE("Multiface tree: layout, head poses, images, determinism") {
  MultifaceTreeConfig config = MultifaceTreeConfigForSize("tiny");
  config.num_frames = 3;
  const fs::path a = Scratch("a"), b = Scratch("b");
  const std::vector<std::string> subjects = GenerateMultifaceTree(config, a.string());
  REQUIRE(subjects == std::vector<std::string>{"m--20240101--0000--9000001--GHS"});
  GenerateMultifaceTree(config, b.string());
  const auto files = Files(a);
  CHECK(files == Files(b));
  CHECK_FALSE(files.count("benchmark.json"));

  const fs::path subject = a / subjects[0];
  CHECK(ReadFileToString((subject / "frame_list.txt").string()) ==
        "E001_jaw_open 000102\nE001_jaw_open 000105\nE001_jaw_open 000108\n"
        "E002_smile 000141\nE002_smile 000144\nE002_smile 000147\n");
  const std::vector<KrtCamera> cameras = ReadKrt((subject / "KRT").string());
  REQUIRE(cameras.size() == 5);
  // 2 segments x 3 frames: .obj, .bin, _transform.txt and one image per camera.
  CHECK(files.size() == 2 + 6 * (3 + cameras.size()));
  for (const KrtCamera& camera : cameras) {
    const PngSize size =
        ReadPngSize((subject / "images" / "E002_smile" / camera.name / "000147.png").string());
    CHECK(size.width == 167);
    CHECK(size.height == 256);
  }
  const fs::path mesh = subject / "tracked_mesh" / "E001_jaw_open";
  const TriangleMesh obj = ReadMesh((mesh / "000105.obj").string());
  CHECK(obj.NumVertices() == 7614);
  CHECK(ReadMultifaceBin((mesh / "000105.bin").string(), 7614) == obj.vertices);
  for (const char* frame : {"000102", "000105", "000108"}) {
    const Rigid3d pose = ReadHeadPose((mesh / (std::string(frame) + "_transform.txt")).string());
    CHECK((pose.rotation - Eigen::Matrix3d::Identity()).norm() > 1e-4);
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace ssme::synthetic
