// `ssme_eval prepare`'s plan (protocol 5.20): the farthest-point camera rule on rigs with a closed
// form answer, the plan of the synthetic Multiface-shaped tree (and that the GT loader reads what
// it writes), what is skipped and why, and the errors for bad roots and lists.

#include "adapters/multiface_prepare.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>

#include "adapters/ground_truth.h"
#include "adapters/test_util.h"
#include "core/error.h"
#include "io/file_io.h"
#include "io/png_io.h"
#include "synthetic/multiface_tree.h"

namespace ssme {
namespace {

namespace fs = std::filesystem;
using test::WriteText;

std::vector<std::string> Names(const std::vector<CameraAxis>& cameras,
                               const std::vector<size_t>& chosen) {
  std::vector<std::string> names;
  for (size_t i : chosen) names.push_back(cameras[i].name);
  return names;
}

// A camera at yaw `degrees` on a circle around the origin, looking at it: axis = -position.
CameraAxis ArcCamera(const std::string& name, double degrees) {
  const double a = degrees * std::numbers::pi / 180;
  return {name, -Eigen::Vector3d(std::sin(a), 0, std::cos(a))};
}

Eigen::Vector3d MeanAxis(const std::vector<CameraAxis>& cameras) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const CameraAxis& c : cameras) mean += c.axis;
  return mean / static_cast<double>(cameras.size());
}

TEST_CASE("Farthest-point cameras: six axes, the start by name when the mean is zero") {
  const std::vector<CameraAxis> axes = {
      {"1", Eigen::Vector3d::UnitX()}, {"2", -Eigen::Vector3d::UnitX()},
      {"3", Eigen::Vector3d::UnitY()}, {"4", -Eigen::Vector3d::UnitY()},
      {"5", Eigen::Vector3d::UnitZ()}, {"6", -Eigen::Vector3d::UnitZ()}};
  const Eigen::Vector3d mean = MeanAxis(axes);
  REQUIRE(mean.norm() < 1e-12);
  // No frontal direction: "1" (the first name); then its opposite (180 degrees); then the four
  // orthogonal ones tie at 90 degrees and go by name.
  CHECK(Names(axes, SelectDiverseCameras(axes, mean, 2)) == std::vector<std::string>{"1", "2"});
  CHECK(Names(axes, SelectDiverseCameras(axes, mean, 3)) ==
        std::vector<std::string>{"1", "2", "3"});
  CHECK(Names(axes, SelectDiverseCameras(axes, mean, 6)) ==
        std::vector<std::string>{"1", "2", "3", "4", "5", "6"});
  // A frontal direction -z starts at "6" (axis -z), then its opposite "5", then "1" by name.
  CHECK(Names(axes, SelectDiverseCameras(axes, -Eigen::Vector3d::UnitZ(), 3)) ==
        std::vector<std::string>{"6", "5", "1"});
  CHECK(SelectDiverseCameras(axes, mean, 0).empty());
  CHECK(SelectDiverseCameras({}, mean, 3).empty());
  CHECK(SelectDiverseCameras(axes, mean, 99).size() == 6);
}

TEST_CASE("Farthest-point cameras: a frontal arc starts at the centre, then the extremes") {
  // Yaw -60, -30, 0, 30, 60 degrees: the mean axis is the centre camera's. From it, +-60 are the
  // farthest (60 degrees; a tie, won by the first name), then the other extreme (120 degrees from
  // the first, 60 from the centre) beats the +-30 cameras (30 degrees from the nearest).
  std::vector<CameraAxis> arc = {ArcCamera("400010", -60), ArcCamera("400020", -30),
                                 ArcCamera("400030", 0), ArcCamera("400040", 30),
                                 ArcCamera("400050", 60)};
  const Eigen::Vector3d mean = MeanAxis(arc);
  CHECK(Names(arc, SelectDiverseCameras(arc, mean, 1)) == std::vector<std::string>{"400030"});
  CHECK(Names(arc, SelectDiverseCameras(arc, mean, 2)) ==
        std::vector<std::string>{"400030", "400010"});
  CHECK(Names(arc, SelectDiverseCameras(arc, mean, 3)) ==
        std::vector<std::string>{"400030", "400010", "400050"});
  CHECK(Names(arc, SelectDiverseCameras(arc, mean, 5)) ==
        std::vector<std::string>{"400030", "400010", "400050", "400020", "400040"});
  // The candidates' order does not matter, nor the axes' lengths.
  std::reverse(arc.begin(), arc.end());
  for (CameraAxis& c : arc) c.axis *= 3;
  CHECK(Names(arc, SelectDiverseCameras(arc, MeanAxis(arc), 3)) ==
        std::vector<std::string>{"400030", "400010", "400050"});
}

// The tiny Multiface-shaped tree (1 subject, 2 segments x 12 frames, 5 cameras, 167 x 256),
// generated once and copied for each test.
fs::path TinyTree(const std::string& name) {
  static const fs::path pristine = [] {
    const fs::path dir = test::ScratchDir("multiface_pristine");
    synthetic::GenerateMultifaceTree(synthetic::MultifaceTreeConfigForSize("tiny"), dir.string());
    return dir;
  }();
  const fs::path dir = test::ScratchDir("multiface_" + name);
  fs::copy(pristine, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  return dir;
}

const std::string kSubject = synthetic::MultifaceSubjectName(0);

MultifacePreparePlan Plan(const fs::path& root, int k = 3, const std::string& list = "",
                          const std::string& topology = "synthetic_gt") {
  MultifacePrepareOptions options;
  options.root = root.string();
  options.topology = topology;
  options.cameras_per_segment = k;
  options.sequences_file = list;
  return PlanMultifaceBenchmark(options);
}

std::vector<std::string> Cameras(const MultifacePreparePlan& plan, const std::string& segment) {
  std::vector<std::string> cameras;
  for (const SequenceSpec& s : plan.definition.sequences) {
    if (s.segment == segment) cameras.push_back(s.camera);
  }
  return cameras;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return std::string("input: ") + e.what();
  } catch (const UsageError& e) {
    return std::string("usage: ") + e.what();
  }
  return "no error";
}

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string SkipsText(const MultifacePreparePlan& plan) {
  std::string text;
  for (const PrepareSkip& s : plan.skipped) {
    text += fmt::format("{}|{}|{}|{}\n", s.subject, s.segment, s.camera, s.reason);
  }
  return text;
}

TEST_CASE("prepare: the tiny Multiface-shaped tree, and the GT loader reads the result") {
  const fs::path root = TinyTree("plan");
  const MultifacePreparePlan plan = Plan(root);
  INFO(SkipsText(plan));
  CHECK(plan.skipped.empty());
  CHECK(plan.warnings.empty());
  CHECK(plan.benchmark_path == (root / "benchmark.json").string());
  CHECK(plan.definition.width == 167);
  CHECK(plan.definition.height == 256);
  CHECK(plan.definition.topology == "synthetic_gt");
  CHECK(plan.topology_vertices == 7614);
  REQUIRE(plan.definition.sequences.size() == 6);
  // The rig (synthetic/rig.h): 400002 frontal; +-40 degrees (400009, 400013) tie as the farthest
  // from it (400009 by name), then the other one (80 degrees away from 400009, 40 from 400002)
  // beats 400027 (25 degrees below) and 400041 (21 degrees up-left).
  const std::vector<std::string> expected = {"400002", "400009", "400013"};
  CHECK(Cameras(plan, "E001_jaw_open") == expected);
  CHECK(Cameras(plan, "E002_smile") == expected);
  const SequenceSpec& first = plan.definition.sequences[0];
  CHECK(first.id == kSubject + "--E001_jaw_open--400002");
  CHECK(first.subject == kSubject);
  REQUIRE(first.frames.size() == 12);
  CHECK(first.frames[0] == "000102");
  CHECK(first.frames[1] == "000105");
  REQUIRE(plan.subjects.size() == 1);
  CHECK(plan.subjects[0].usable);
  CHECK(plan.subjects[0].krt_cameras == 5);
  CHECK(plan.subjects[0].listed_segments == 2);
  CHECK(plan.subjects[0].listed_frames == 24);
  CHECK(plan.subjects[0].head_pose);
  REQUIRE(plan.subjects[0].segments.size() == 2);
  CHECK(plan.subjects[0].segments[0].cameras_with_images == 5);
  // No options: the transform files are applied by the rule of protocol 5.5.
  const nlohmann::ordered_json json = BenchmarkJson(plan.definition);
  CHECK_FALSE(json.contains("options"));
  CHECK(json["image_size"] == nlohmann::ordered_json::array({167, 256}));

  std::ostringstream printed;
  PrintPreparePlan(plan, printed);
  CHECK(Has(printed.str(),
            "E001_jaw_open: 12 frames, 5 cameras with every image; sequences: "
            "400002 400009 400013"));
  CHECK(Has(printed.str(), "image size 167 x 256"));
  CHECK(Has(printed.str(), "6 sequences (2 segments, 3 subject cameras), 72 frames"));

  WriteFileAtomic(plan.benchmark_path, json.dump(1) + "\n");
  const GtDataset gt = LoadGroundTruth(root.string());
  REQUIRE(gt.sequences.size() == 6);
  CHECK(gt.definition.width == 167);
  CHECK(gt.sequences[5].definition.id == kSubject + "--E002_smile--400013");
  CHECK(gt.sequences[5].source->NumFrames() == 12);
  CHECK(gt.sequences[5].source->LoadFrame(11).vertices.size() == 7614);

  // K = 1: the frontal camera only; K beyond the rig: all five.
  CHECK(Cameras(Plan(root, 1), "E002_smile") == std::vector<std::string>{"400002"});
  CHECK(Cameras(Plan(root, 9), "E002_smile").size() == 5);
}

TEST_CASE("prepare: the PNG header gives the image size") {
  const std::vector<uint8_t> png = EncodeUniformPng(1334, 2048, 7);
  CHECK(png.size() < 20000);  // one colour compresses to a few KB
  const PngSize size = ParsePngSize(png, "x.png");
  CHECK(size.width == 1334);
  CHECK(size.height == 2048);
  std::vector<uint8_t> damaged = png;
  damaged[18] ^= 1;  // a bit of the width: the IHDR CRC no longer matches
  CHECK(Has(Message([&] { ParsePngSize(damaged, "x.png"); }), "x.png: byte 29: IHDR CRC"));
  CHECK(Has(Message([&] { ParsePngSize({1, 2, 3}, "x.png"); }), "too short"));
  std::vector<uint8_t> jpeg = png;
  jpeg[1] = 'J';
  CHECK(Has(Message([&] { ParsePngSize(jpeg, "x.png"); }), "x.png: not a PNG"));
}

TEST_CASE("prepare: an explicit list, in file order") {
  const fs::path root = TinyTree("list");
  const std::string list = (root / "list.txt").string();
  WriteText(list, fmt::format("# subject segment camera\n\n{0} E002_smile 400041\n{0} "
                              "E001_jaw_open 400027\n",
                              kSubject));
  const MultifacePreparePlan plan = Plan(root, 3, list);
  REQUIRE(plan.definition.sequences.size() == 2);
  CHECK(plan.definition.sequences[0].id == kSubject + "--E002_smile--400041");
  CHECK(plan.definition.sequences[1].id == kSubject + "--E001_jaw_open--400027");
  CHECK(plan.definition.sequences[1].frames.size() == 12);
  CHECK(Has(plan.selection, "list.txt"));

  // Every line is checked, and the error names the list's line.
  auto error_for = [&](const std::string& line) {
    WriteText(list, fmt::format("{} E001_jaw_open 400002\n{}\n", kSubject, line));
    return Message([&] { Plan(root, 3, list); });
  };
  const std::string krt = (root / kSubject / "KRT").string();
  CHECK(Has(error_for(kSubject + " E001_jaw_open 400099"),
            fmt::format("list.txt:2: camera \"400099\" is not in {} (cameras: 400002, 400009, "
                        "400013, 400027, 400041)",
                        krt)));
  CHECK(Has(error_for(kSubject + " E009 400002"), "list.txt:2: segment E009 is not listed in"));
  CHECK(Has(error_for("m--nobody--GHS E001_jaw_open 400002"),
            "list.txt:2: subject folder " + (root / "m--nobody--GHS").string() + " does not "));
  CHECK(Has(error_for(kSubject + " E001_jaw_open"),
            "list.txt:2: expected \"<subject> <segment> "
            "<camera>\", found 2 fields"));
  CHECK(Has(error_for(kSubject + " E001_jaw_open 400002"),
            "list.txt:2: the same sequence as line 1"));
  fs::remove(root / kSubject / "images" / "E001_jaw_open" / "400013" / "000108.png");
  CHECK(Has(error_for(kSubject + " E001_jaw_open 400013"),
            "list.txt:2: 1 of 12 frames have no image in"));
  WriteText(list, "# nothing\n");
  CHECK(Has(Message([&] { Plan(root, 3, list); }), "list.txt: lists no sequence"));
}

TEST_CASE("prepare: incomplete segments and cameras are reported and skipped") {
  const fs::path root = TinyTree("skips");
  const fs::path subject = root / kSubject;
  // A missing image: 400009 is no candidate for E002; the rule then takes 400002, 400013 and
  // 400027 (25 degrees below 400002 beats 400041's 21 degrees).
  // (E001 lists frames 000102-000135, E002 000168-000201.)
  fs::remove(subject / "images" / "E002_smile" / "400009" / "000171.png");
  // An image folder of a camera KRT does not have; a mesh folder frame_list.txt does not list.
  fs::create_directories(subject / "images" / "E001_jaw_open" / "400099");
  fs::create_directories(subject / "tracked_mesh" / "E077_extra");
  MultifacePreparePlan plan = Plan(root);
  std::string skips = SkipsText(plan);
  INFO(skips);
  CHECK(Cameras(plan, "E001_jaw_open") == std::vector<std::string>{"400002", "400009", "400013"});
  CHECK(Cameras(plan, "E002_smile") == std::vector<std::string>{"400002", "400013", "400027"});
  CHECK(Has(skips, "|E002_smile|400009|1 of 12 frames have no image in"));
  CHECK(Has(skips, "(first: 000171.png)"));
  CHECK(Has(skips, "|E001_jaw_open|400099|"));
  CHECK(Has(skips, "is not a camera of"));
  CHECK(Has(skips, "1 folder of " + (subject / "tracked_mesh").string() + " is not listed in"));
  CHECK(Has(skips, "E077_extra"));
  std::ostringstream printed;
  PrintPreparePlan(plan, printed);
  CHECK(Has(printed.str(), "not used (3):"));

  // A listed frame without a mesh: the segment is skipped, naming the frame.
  fs::remove(subject / "tracked_mesh" / "E002_smile" / "000177.obj");
  fs::remove(subject / "tracked_mesh" / "E002_smile" / "000177.bin");
  plan = Plan(root);
  skips = SkipsText(plan);
  CHECK(Cameras(plan, "E002_smile").empty());
  CHECK(plan.definition.sequences.size() == 3);
  CHECK(Has(skips, "|E002_smile||1 of 12 listed frames have neither <frame>.obj nor <frame>.bin"));
  CHECK(Has(skips, "(first: 000177)"));

  // Head poses for some frames only (protocol 5.5): E001 is skipped too, and with nothing left
  // the plan is an input error that gives the first reasons.
  fs::remove(subject / "tracked_mesh" / "E001_jaw_open" / "000105_transform.txt");
  const std::string none = Message([&] { Plan(root); });
  CHECK(Has(none, "input: " + root.string() + ": no usable sequence"));
  CHECK(Has(none, kSubject + "/E001_jaw_open: 11 of 12 frames have a <frame>_transform.txt"));
  CHECK(Has(none, "(first without: 000105)"));
  CHECK(Has(none, kSubject + "/E002_smile: 1 of 12 listed frames have neither"));

  // Segments of frame_list.txt that were not downloaded are summarised in one line.
  const fs::path fresh = TinyTree("not_downloaded");
  fs::remove_all(fresh / kSubject / "tracked_mesh" / "E002_smile");
  fs::remove_all(fresh / kSubject / "images" / "E002_smile");
  plan = Plan(fresh);
  CHECK(plan.definition.sequences.size() == 3);
  REQUIRE(plan.skipped.size() == 1);
  CHECK(Has(plan.skipped[0].reason, "1 segment of"));
  CHECK(Has(plan.skipped[0].reason, "(not downloaded): E002_smile"));
  // A subject without KRT is skipped; with no other subject nothing is usable.
  fs::remove(fresh / kSubject / "KRT");
  CHECK(Has(Message([&] { Plan(fresh); }), "KRT does not exist"));
}

TEST_CASE("prepare: bad roots, files and options are clear errors") {
  const fs::path root = TinyTree("bad");
  const fs::path subject = root / kSubject;
  const std::string missing = (root / "nowhere").string();
  CHECK(Message([&] { Plan(missing); }) ==
        "input: " + missing + ": no such folder (expected a Multiface download)");
  CHECK(Has(Message([&] { Plan(subject / "KRT"); }), "KRT: not a folder"));
  const fs::path empty = test::ScratchDir("multiface_empty");
  CHECK(
      Has(Message([&] { Plan(empty); }),
          "input: " + empty.string() + ": no Multiface subject folder (m--<date>--<n>--<id>--GHS"));
  CHECK(Has(Message([&] { Plan(subject); }), "it looks like one subject folder; pass its parent"));
  CHECK(Has(Message([&] { Plan(root, 0); }), "usage: --cameras-per-segment must be at least 1"));
  CHECK(Has(Message([&] { Plan(root, 3, "", "no_such_topology"); }),
            "usage: --topology: topology \"no_such_topology\" is neither a file"));
  CHECK(Has(Message([&] { Plan(root, 3, "", "synthetic_bfm_like"); }),
            "vertices, but the topology synthetic_bfm_like"));

  // A topology file inside the root is written relative to it; one outside, absolute.
  WriteText((root / "topo" / "gt.json").string(),
            ReadFileToString(
                (fs::path(SSME_BINARY_DIR) / "share/ssme/regions/synthetic_gt.json").string()));
  CHECK(Plan(root, 1, "", (root / "topo" / "gt.json").string()).definition.topology ==
        "topo/gt.json");
  const fs::path outside = empty / "gt.json";
  fs::copy_file(root / "topo" / "gt.json", outside);
  CHECK(Plan(root, 1, "", outside.string()).definition.topology ==
        fs::weakly_canonical(outside).string());

  // Images of different sizes among the chosen cameras.
  const std::vector<uint8_t> other = EncodeUniformPng(100, 100, 0);
  const fs::path image = subject / "images" / "E001_jaw_open" / "400009" / "000102.png";
  {
    std::ofstream out(image, std::ios::binary);
    out.write(reinterpret_cast<const char*>(other.data()),
              static_cast<std::streamsize>(other.size()));
  }
  CHECK(Has(Message([&] { Plan(root); }), image.string() + " is 100 x 100 px but"));
  WriteText(image.string(), "not a png");
  CHECK(Has(Message([&] { Plan(root); }), image.string() + ": 9 bytes: too short"));

  // Malformed KRT and frame_list.txt: the file and the line.
  const std::string krt = (subject / "KRT").string();
  std::string text = ReadFileToString(krt);
  text.replace(text.find('\n') + 1, 0, "7000 0\n");  // K's first row loses a number
  WriteText(krt, text);
  CHECK(Has(Message([&] { Plan(root); }), "input: " + krt + ":2:"));
  fs::remove(krt);
  fs::copy_file(TinyTree("bad_krt") / kSubject / "KRT", krt);
  const std::string frame_list = (subject / "frame_list.txt").string();
  WriteText(frame_list, "E001_jaw_open 000102\nE001_jaw_open 000105 extra\n");
  CHECK(Message([&] { Plan(root); }) ==
        "input: " + frame_list + ":2: expected \"<segment> <frame>\", found 3 fields");
  WriteText(frame_list, "E001_jaw_open 000102\nE001_jaw_open 000102\n");
  CHECK(Has(Message([&] { Plan(root); }), frame_list + ":2: frame 000102 of segment E001_jaw_open "
                                                       "is listed twice"));
}

}  // namespace
}  // namespace ssme
