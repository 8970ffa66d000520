// libFuzzer target: the Multiface GT loader (LoadGroundTruth + every frame's LoadFrame) on a
// minimal valid tree in which one file is replaced by the input. The first byte picks the file:
// benchmark.json, the topology, KRT, frame_list.txt, an .obj frame, a .bin frame, a head pose.
// Loading must succeed or throw InputError.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "adapters/ground_truth.h"
#include "core/error.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

namespace fs = std::filesystem;

constexpr const char* kBenchmark = R"({"name": "fuzz", "image_size": [64, 48],
 "topology": "topology.json",
 "sequences": [{"id": "s0", "subject": "p", "segment": "seg", "camera": "c0"}]})";
constexpr const char* kTopology =
    R"({"name": "tri", "num_vertices": 3, "regions": {"face": [0, 1, 2]}})";
constexpr const char* kKrt =
    "c0\n50 0 32\n0 50 24\n0 0 1\n0 0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 100\n\n";
constexpr const char* kFrameList = "seg 0\nseg 1\n";
constexpr const char* kObj = "v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n";
constexpr const char* kPose = "1 0 0 0\n0 1 0 0\n0 0 1 0\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using ssme::fuzz::WriteFile;
  if (size < 1) return 0;
  const int which = data[0] % 7;
  const std::string_view input = ssme::fuzz::AsText(data + 1, size - 1);
  const fs::path root = fs::path(ssme::fuzz::ScratchDir()) / "gt";
  const fs::path meshes = root / "p" / "tracked_mesh" / "seg";
  std::error_code ec;
  fs::remove_all(root, ec);
  fs::create_directories(meshes);
  WriteFile((root / "benchmark.json").string(), which == 0 ? input : kBenchmark);
  WriteFile((root / "topology.json").string(), which == 1 ? input : kTopology);
  WriteFile((root / "p" / "KRT").string(), which == 2 ? input : kKrt);
  WriteFile((root / "p" / "frame_list.txt").string(), which == 3 ? input : kFrameList);
  WriteFile((meshes / "0.obj").string(), which == 4 ? input : kObj);
  if (which == 5) {
    WriteFile((meshes / "1.bin").string(), input);
  } else {
    WriteFile((meshes / "1.obj").string(), kObj);
  }
  ssme::GtOptions options;
  if (which == 6) {
    options.apply_head_pose = true;
    WriteFile((meshes / "0_transform.txt").string(), input);
    WriteFile((meshes / "1_transform.txt").string(), kPose);
  }
  try {
    const ssme::GtDataset gt = ssme::LoadGroundTruth(root.string(), options);
    for (const ssme::GtSequence& sequence : gt.sequences) {
      for (size_t t = 0; t < sequence.source->NumFrames(); ++t) sequence.source->LoadFrame(t);
    }
  } catch (const ssme::InputError&) {
  }
  return 0;
}
