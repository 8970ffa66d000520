// End-to-end tests of the ssme_eval binary: a hand-built plane tree with an analytic
// answer, the synthetic tiny subset (schemas, numbers equal to the library's, shard + merge and
// resume byte-identical to a single run), the exit codes of protocol 6, and `prepare` on the
// synthetic Multiface-shaped tree (protocol 5.20) evaluated against its own posed GT.

#include <fmt/format.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "cli_fixture.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "metrics/chamfer.h"
#include "metrics/ssme.h"
#include "synthetic/multiface_tree.h"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using namespace ssme;
using namespace e2e;

TEST_CASE("Plane tree: analytic SSME through the CLI, results and leaderboard schemas") {
  const fs::path root = MakePlaneTree("plane");
  const fs::path out = root / "out";
  const RunResult run =
      Run(fmt::format("--gt {} --pred {} --out {} --windows 3 --heatmaps 0", (root / "gt").string(),
                      (root / "pred").string(), out.string()));
  INFO(run.err);
  REQUIRE(run.code == 0);
  // The plan is printed before the work.
  CHECK(run.err.find("1 sequences") != std::string::npos);
  CHECK(run.err.find("2 methods, 2 entries") != std::string::npos);
  CHECK(run.err.find("s1: 8/8 frames matched") != std::string::npos);

  const json doubled = ReadJson(out / "results" / "double.json");
  CHECK(doubled["schema"] == "ssme-results/1");
  CHECK(doubled["method"]["name"] == "Double speed");
  CHECK(doubled["config"]["windows"] == 3);
  const json& face = doubled["summary"]["face"];
  CHECK(face["ssme_h"][0].get<double>() == Approx(0.1).epsilon(1e-4));
  CHECK(face["ssme_h"][1].get<double>() == Approx(0.2).epsilon(1e-4));
  CHECK(face["ssme_h"][2].get<double>() == Approx(0.3).epsilon(1e-4));
  CHECK(face["ssme"].get<double>() == Approx(0.2).epsilon(1e-4));
  CHECK(face["windows_used"] == 3);
  CHECK(face["coverage"].get<double>() > 0.9);
  CHECK(face["coverage"].get<double>() < 1.0);
  CHECK(face["cd"]["mean"].get<double>() == Approx(0).margin(1e-3));
  const json& seq = doubled["sequences"][0];
  CHECK(seq["regions"]["face"]["frames_per_h"] == json::array({7, 6, 5}));
  CHECK(seq["cd_frames"].size() == kPlaneFrames);
  CHECK(seq["error_maps"].size() == 1);
  CHECK(fs::file_size(out / seq["error_maps"][0]["file"].get<std::string>()) > 100);

  const json exact = ReadJson(out / "results" / "exact.json");
  CHECK(exact["summary"]["face"]["ssme"].get<double>() == Approx(0).margin(1e-6));
  CHECK(exact["summary"]["face"]["coverage"].get<double>() == 1.0);

  const json board = ReadJson(out / "leaderboard.json");
  CHECK(board["schema"] == "ssme-leaderboard/1");
  CHECK(board["benchmark"] == "plane");
  REQUIRE(board["entries"].size() == 2);
  CHECK(board["entries"][0]["method"] == "Exact");
  CHECK(board["entries"][0]["rank"] == 1);
  CHECK(board["entries"][1]["rank"] == 2);
  for (const char* file : {"leaderboard.md", "leaderboard.tex", "report.html"}) {
    CHECK(fs::file_size(out / file) > 100);
  }
  CHECK(ReadFileToString((out / "report.html").string()).find("Double speed") != std::string::npos);
}

// The colours of a map's PNG, BGR packed in an int, with their pixel counts (black excluded).
std::map<int, int> MapColours(const fs::path& png) {
  // IMREAD_UNCHANGED: a grey PNG must not pass as a colour one.
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  REQUIRE(image.cols == 64);  // the plane tree's image, one sample per pixel
  REQUIRE(image.rows == 48);
  REQUIRE(image.type() == CV_8UC3);
  std::map<int, int> colours;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
      const int packed = c[0] << 16 | c[1] << 8 | c[2];
      if (packed != 0) ++colours[packed];
    }
  }
  return colours;
}

// The colour ColorizeErrorMap gives `value` on the scale [0, vmax].
int ExpectedColour(double value, double vmax) {
  ErrorMap one;
  one.width = one.height = 1;
  one.mean_epe = {static_cast<float>(value)};
  one.windows = {1};
  const std::vector<uint8_t> bgr = ColorizeErrorMap(one, vmax);
  return bgr[0] << 16 | bgr[1] << 8 | bgr[2];
}

TEST_CASE("Error maps: --heatmap-max puts every map on one colour scale") {
  // Frame 0 of "double": every pixel's mean |f - f'| over h = 1..3 is 0.2 px (0.1 h).
  const fs::path root = MakePlaneTree("scale");
  const std::string args = fmt::format("--gt {} --pred {} --windows 3 --cd-every 0 --heatmaps 0",
                                       (root / "gt").string(), (root / "pred").string());
  const fs::path own = root / "own", fixed = root / "fixed";
  REQUIRE(Run(args + " --out " + own.string()).code == 0);
  REQUIRE(Run(args + " --out " + fixed.string() + " --heatmap-max 0.8").code == 0);

  const json own_result = ReadJson(own / "results" / "double.json");
  const json fixed_result = ReadJson(fixed / "results" / "double.json");
  CHECK(own_result["config"]["heatmap_max"].is_null());
  CHECK(fixed_result["config"]["heatmap_max"] == 0.8);
  const json& own_map = own_result["sequences"][0]["error_maps"][0];
  const json& fixed_map = fixed_result["sequences"][0]["error_maps"][0];
  CHECK(own_map["vmax"].get<double>() == Approx(0.2).epsilon(1e-6));
  CHECK(fixed_map["vmax"] == 0.8);
  // Exact (zero error) on the fixed scale: level 0, not the own scale's fallback range.
  CHECK(ReadJson(fixed / "results" / "exact.json")["sequences"][0]["error_maps"][0]["vmax"] == 0.8);

  // Every valid pixel: the top of the scale on its own range, level round(255 * 0.2 / 0.8) = 64
  // on the fixed one.
  const std::map<int, int> own_colours = MapColours(own / own_map["file"].get<std::string>());
  const std::map<int, int> fixed_colours = MapColours(fixed / fixed_map["file"].get<std::string>());
  REQUIRE(own_colours.size() == 1);
  REQUIRE(fixed_colours.size() == 1);
  CHECK(own_colours.begin()->first == ExpectedColour(1, 1));
  CHECK(fixed_colours.begin()->first == ExpectedColour(64.0 / 255.0, 1));
  CHECK(fixed_colours.begin()->first == ExpectedColour(0.2, 0.8));
  CHECK(own_colours.begin()->second == fixed_colours.begin()->second);
  CHECK(own_colours.begin()->second > 500);

  // The numbers do not change with the scale.
  CHECK(own_result["summary"] == fixed_result["summary"]);
  CHECK(own_map["valid_pixels"] == own_colours.begin()->second);

  // The last frame has no window: an all-black map that says so; a frame beyond the sequence
  // gets a warning before the work.
  const fs::path last = root / "last";
  const RunResult run = Run(fmt::format(
      "--gt {} --pred {} --windows 3 --cd-every 0 --heatmaps "
      "{},99 --out {}",
      (root / "gt").string(), (root / "pred").string(), kPlaneFrames - 1, last.string()));
  INFO(run.err);
  REQUIRE(run.code == 0);
  CHECK(run.err.find("warning: --heatmaps frame 99 is beyond the last frame of 1 of 1 sequences") !=
        std::string::npos);
  const json last_maps = ReadJson(last / "results" / "double.json")["sequences"][0]["error_maps"];
  REQUIRE(last_maps.size() == 1);
  CHECK(last_maps[0]["valid_pixels"] == 0);
  CHECK(MapColours(last / last_maps[0]["file"].get<std::string>()).empty());
}

TEST_CASE("temporal_sigma on a sequence method: a second entry with a row of its own") {
  const fs::path root = MakePlaneTree("seq_sigma");
  const fs::path method = root / "pred" / "exact" / "method.json";
  json definition = ReadJson(method);
  REQUIRE(definition["category"] == "sequence");
  definition["options"]["temporal_sigma"] = 1.5;
  WriteText(method, definition.dump(1));
  const fs::path out = root / "out";
  const RunResult run =
      Run(fmt::format("--gt {} --pred {} --out {} --windows 3 --cd-every 0", (root / "gt").string(),
                      (root / "pred").string(), out.string()));
  INFO(run.err);
  REQUIRE(run.code == 0);
  const json smoothed = ReadJson(out / "results" / "exact_smoothed.json");
  CHECK(smoothed["method"]["category"] == "sequence");
  CHECK(smoothed["method"]["temporal_sigma"] == 1.5);
  // The plane moves at constant speed: a Gaussian filter of a linear motion is that motion,
  // except near the ends, so the smoothed exact prediction is still nearly exact.
  CHECK(smoothed["summary"]["face"]["ssme"].get<double>() < 0.05);
  const std::string table = ReadFileToString((out / "leaderboard.md").string());
  CHECK(table.find("| Exact |") != std::string::npos);
  CHECK(table.find("| Exact (smoothed) |") != std::string::npos);
  CHECK(table.find("| Double speed |") != std::string::npos);
}

TEST_CASE("Exit codes for bad input (protocol 6)") {
  const fs::path root = MakePlaneTree("bad");
  const std::string gt = (root / "gt").string(), pred = (root / "pred").string();
  const std::string out = (root / "out").string();
  CHECK(Run("--pred " + pred).code == 2);  // missing --gt
  CHECK(Run("--gt " + gt).code == 2);      // missing --pred
  CHECK(Run("--no-such-option").code == 2);
  CHECK(Run(fmt::format("--gt {} --pred {} --out {} --shard 2/2", gt, pred, out)).code == 2);
  CHECK(Run(fmt::format("--gt {} --pred {} --out {} --cd-alignment affine", gt, pred, out)).code ==
        2);
  CHECK(Run(fmt::format("--gt {} --pred {} --out {} --heatmaps 1,x", gt, pred, out)).code == 2);
  CHECK(Run(fmt::format("--gt {} --pred {} --out {} --threads -1", gt, pred, out)).code == 2);
  for (const char* bad : {"0", "-1", "nan", "inf", "abc"}) {
    INFO(bad);
    CHECK(Run(fmt::format("--gt {} --pred {} --out {} --heatmaps 0 --heatmap-max {}", gt, pred, out,
                          bad))
              .code == 2);
  }
  CHECK(Run("--help").code == 0);
  CHECK(Run(fmt::format("--gt {}/nowhere --pred {} --out {}", gt, pred, out)).code == 3);
  CHECK(Run("merge " + (root / "nothing").string() + " --out " + out).code == 3);

  // --strict turns a missing predicted frame into an error; without it the frame is listed.
  fs::remove(root / "pred" / "double" / "s1" / "meshes" / "000005.obj");
  const RunResult strict =
      Run(fmt::format("--gt {} --pred {} --out {} --windows 2 --strict", gt, pred, out));
  CHECK(strict.code == 3);
  CHECK(strict.err.find("000005") != std::string::npos);
  const RunResult lenient =
      Run(fmt::format("--gt {} --pred {} --out {} --windows 2 --quiet", gt, pred, out));
  CHECK(lenient.code == 0);
  CHECK(lenient.err.empty());  // --quiet
  const json result = ReadJson(root / "out" / "results" / "double.json");
  CHECK(result["sequences"][0]["missing_frames"] == json::array({"000005"}));
  // Windows needing frame 5 are skipped: for h = 1, t = 4 and t = 5 drop out of 7.
  CHECK(result["sequences"][0]["regions"]["face"]["frames_per_h"][0] == 5);

  // Two method folders with the same name.
  AddPlaneMethod(root / "pred", "double_copy", "Double speed", 0.4);
  const RunResult duplicate = Run(fmt::format("--gt {} --pred {} --out {}", gt, pred, out));
  CHECK(duplicate.code == 3);
  CHECK(duplicate.err.find("Double speed") != std::string::npos);
  fs::remove_all(root / "pred" / "double_copy");
  // The same name in the other category is one method evaluated both ways (Table 2's two blocks).
  AddPlaneMethod(root / "pred", "double_single", "Double speed", 0.4, "single-image");
  const RunResult both =
      Run(fmt::format("--gt {} --pred {} --out {}_both --windows 2 --quiet", gt, pred, out));
  CHECK(both.code == 0);
  std::ifstream table_file(fs::path(out + "_both") / "leaderboard.md");
  const std::string table((std::istreambuf_iterator<char>(table_file)),
                          std::istreambuf_iterator<char>());
  CHECK(table.find("| Double speed |") != std::string::npos);
  CHECK(table.find("| Double speed |", table.find("| Double speed |") + 1) == std::string::npos);
  fs::remove_all(root / "pred" / "double_single");

  // Malformed data: a truncated OBJ line, and a broken benchmark.json.
  WriteText(root / "gt" / "subj" / "tracked_mesh" / "seg" / "000003.obj", "v 1 2\n");
  const RunResult bad_mesh = Run(fmt::format("--gt {} --pred {} --out {} --quiet", gt, pred, out));
  CHECK(bad_mesh.code == 3);
  CHECK(bad_mesh.err.find("000003.obj") != std::string::npos);
  WriteText(root / "gt" / "benchmark.json", "{\"name\": ");
  CHECK(Run(fmt::format("--gt {} --pred {} --out {}", gt, pred, out)).code == 3);
  // A results file that is not one.
  CHECK(Run(fmt::format("leaderboard {}/benchmark.json --out {}", gt, out)).code == 3);
}

TEST_CASE("Head pose: Multiface's head-relative meshes and transform files (protocol 5.5)") {
  // The GT meshes of the plane tree stored head-relative, each with its <frame>_transform.txt;
  // the "exact" prediction is the world-space GT.
  const fs::path root = MakePlaneTree("head_pose");
  const fs::path gt = root / "gt", mesh_dir = gt / "subj" / "tracked_mesh" / "seg";
  const auto frames = PlaneFrames();
  for (int t = 0; t < kPlaneFrames; ++t) {
    WriteText(mesh_dir / (frames[t] + ".obj"), HeadRelativePlaneObj(0.2 * t, PlaneHeadPose(t)));
    WriteText(mesh_dir / (frames[t] + "_transform.txt"), TransformText(PlaneHeadPose(t)));
  }
  fs::remove_all(root / "pred" / "double");
  const std::string args =
      fmt::format("--gt {} --pred {} --windows 3", gt.string(), (root / "pred").string());

  // No option: applied, exact scores 0.
  const RunResult applied = Run(args + " --out " + (root / "applied").string());
  INFO(applied.err);
  REQUIRE(applied.code == 0);
  CHECK(applied.err.find("s1: 8 frames, head pose applied (8 <frame>_transform.txt files)") !=
        std::string::npos);
  const json exact = ReadJson(root / "applied" / "results" / "exact.json");
  CHECK(exact["sequences"][0]["head_pose_applied"] == true);
  CHECK(exact["summary"]["face"]["ssme"].get<double>() < 1e-3);
  CHECK(exact["summary"]["face"]["coverage"].get<double>() == 1.0);
  CHECK(exact["summary"]["face"]["cd"]["mean"].get<double>() < 1e-3);
  // The transform files are inputs of the pair: a changed one invalidates its cache record.
  const RunResult again = Run(args + " --out " + (root / "applied").string());
  CHECK(again.err.find("0 pairs evaluated, 1 taken from the cache") != std::string::npos);
  WriteText(mesh_dir / "000002_transform.txt", TransformText(PlaneHeadPose(2)) + "0 0 0 1\n");
  const RunResult changed = Run(args + " --out " + (root / "applied").string());
  CHECK(changed.err.find("1 pairs evaluated, 0 taken from the cache") != std::string::npos);

  // apply_head_pose false: the run says so, and the head-relative GT is far from the prediction.
  json benchmark = ReadJson(gt / "benchmark.json");
  benchmark["options"] = {{"apply_head_pose", false}};
  WriteText(gt / "benchmark.json", benchmark.dump(1));
  const RunResult off = Run(args + " --out " + (root / "off").string());
  INFO(off.err);
  REQUIRE(off.code == 0);
  CHECK(off.err.find("s1: 8 frames, head pose not applied (apply_head_pose is false; 8 "
                     "<frame>_transform.txt files ignored)") != std::string::npos);
  const json unapplied = ReadJson(root / "off" / "results" / "exact.json");
  CHECK(unapplied["sequences"][0]["head_pose_applied"] == false);
  CHECK(unapplied["summary"]["face"]["ssme"].get<double>() > 0.1);

  // A frame without its transform file, no option: invalid input naming the frame.
  benchmark.erase("options");
  WriteText(gt / "benchmark.json", benchmark.dump(1));
  fs::remove(mesh_dir / "000003_transform.txt");
  const RunResult mixed = Run(args + " --quiet --out " + (root / "mixed").string());
  CHECK(mixed.code == 3);
  CHECK(mixed.err.find("benchmark.json: sequences[0] (\"s1\"): 1 of 8 frames have no head pose "
                       "<frame>_transform.txt") != std::string::npos);
  CHECK(mixed.err.find(": 000003;") != std::string::npos);
  CHECK_FALSE(fs::exists(root / "mixed" / "results"));
}

TEST_CASE("Frame gaps: a warning in the plan and the results, an error with --strict") {
  // Frame 000004 left out of the list: steps 1, 1, 1, 2, 1, 1.
  const fs::path root = MakePlaneTree("gaps");
  const fs::path gt = root / "gt";
  json benchmark = ReadJson(gt / "benchmark.json");
  benchmark["sequences"][0]["frames"] = {"000000", "000001", "000002", "000003",
                                         "000005", "000006", "000007"};
  WriteText(gt / "benchmark.json", benchmark.dump(1));
  const std::string args = fmt::format("--gt {} --pred {} --windows 3 --cd-every 0", gt.string(),
                                       (root / "pred").string());
  const RunResult run = Run(args + " --out " + (root / "out").string());
  INFO(run.err);
  REQUIRE(run.code == 0);
  const std::string warning = "frame gap: 000003 -> 000005 is a step of 2, the usual step is 1";
  CHECK(run.err.find("s1: 7 frames, head pose not applied (no <frame>_transform.txt files)\n"
                     "      warning: " +
                     warning + "\n") != std::string::npos);
  const json result = ReadJson(root / "out" / "results" / "exact.json");
  const json& seq = result["sequences"][0];
  CHECK(seq["frame_step"] == 1);
  CHECK(seq["frame_gaps"] == json::array({{{"from", "000003"}, {"to", "000005"}, {"step", 2}}}));
  CHECK(seq["warnings"] == json::array({warning}));
  CHECK(seq["head_pose_applied"] == false);
  // h counts listed frames: the exact prediction is still exact.
  CHECK(result["summary"]["face"]["ssme"].get<double>() < 1e-6);

  const RunResult strict = Run(args + " --strict --quiet --out " + (root / "strict").string());
  CHECK(strict.code == 3);
  CHECK(strict.err.find("--strict: frame gaps (protocol 5.6): sequence \"s1\" (frames of " +
                        (gt / "benchmark.json").string() +
                        ": sequences[0].frames): 1 gap where the usual step is 1: 000003 -> "
                        "000005 (step 2)") != std::string::npos);
}

namespace {

const fs::path kTinyGt = fs::path(SSME_E2E_DATA) / "gt";
const fs::path kTinyPred = fs::path(SSME_E2E_DATA) / "pred";
const std::string kTinyArgs = "--windows 5 --heatmaps 0,4";

// The single reference run on the tiny subset (computed once).
const fs::path& SingleRun() {
  static const fs::path out = [] {
    const fs::path dir = kWork / "tiny_single";
    fs::remove_all(dir);
    const RunResult run = Run(fmt::format("--gt {} --pred {} --out {} {}", kTinyGt.string(),
                                          kTinyPred.string(), dir.string(), kTinyArgs));
    INFO(run.err);
    REQUIRE(run.code == 0);
    return dir;
  }();
  return out;
}

}  // namespace

TEST_CASE("Synthetic tiny subset: schemas and numbers equal to the library's") {
  const fs::path& out = SingleRun();
  const GtDataset gt = LoadGroundTruth(kTinyGt.string());
  size_t entries = 0;
  for (const auto& item : fs::directory_iterator(kTinyPred)) {
    if (fs::exists(item.path() / "method.json")) entries += LoadMethod(item.path().string()).size();
  }
  const json board = ReadJson(out / "leaderboard.json");
  CHECK(board["schema"] == "ssme-leaderboard/1");
  REQUIRE(board["entries"].size() == entries);
  // Ranked within category, single-image block first, nulls last.
  std::string previous_category;
  double previous = -1;
  bool seen_sequence = false;
  for (const json& e : board["entries"]) {
    const std::string category = e["category"];
    if (category == "sequence") seen_sequence = true;
    if (category == "single-image") CHECK_FALSE(seen_sequence);
    if (category != previous_category) previous = -1;
    previous_category = category;
    if (!e["ssme"]["face"].is_null()) {
      CHECK(e["ssme"]["face"].get<double>() >= previous);
      previous = e["ssme"]["face"].get<double>();
    }
    const json result = ReadJson(out / e["results"].get<std::string>());
    CHECK(result["schema"] == "ssme-results/1");
    for (const char* key : {"name", "category", "adapter", "folder", "temporal_sigma"}) {
      CHECK(result["method"].contains(key));
    }
    CHECK(result["sequences"].size() == gt.sequences.size());
    for (const auto& [region, value] : result["summary"].items()) {
      CHECK(value["ssme_h"].size() == 5);
      CHECK(value["coverage"].is_number());
      if (value["ssme"].is_null()) CHECK(value["ssme_reason"].is_string());
      if (value["cd"].is_null()) CHECK(value["cd_reason"].is_string());
    }
  }
  // Results and leaderboard (the cache embeds base64, where "NaN" can occur as text).
  for (const auto& item : fs::recursive_directory_iterator(out)) {
    if (item.is_regular_file() && item.path().extension() == ".json" &&
        item.path().parent_path().filename() != "cache" &&
        item.path().parent_path().parent_path().filename() != "cache") {
      CHECK(ReadFileToString(item.path().string()).find("NaN") == std::string::npos);
    }
  }

  // Recompute one method with the library and compare.
  const std::vector<MethodEntry> method = LoadMethod((kTinyPred / "flowface_like").string());
  const MethodEntry& entry = method.front();
  const json result = ReadJson(out / "results" / (entry.method.id + ".json"));
  std::vector<double> sum_h(5, 0.0);
  std::vector<int> count_h(5, 0);
  for (size_t s = 0; s < gt.sequences.size(); ++s) {
    const PredictionSequence prediction = OpenPrediction(entry, gt, s);
    SsmeInput input;
    input.gt = gt.sequences[s].source.get();
    input.pred = prediction.source.get();
    input.width = gt.definition.width;
    input.height = gt.definition.height;
    input.gt_vertex_regions = gt.topology.VertexRegionMasks();
    for (const std::string& name : gt.topology.region_names) {
      input.regions.push_back({name, entry.topology.HasRegion(name)});
    }
    SsmeOptions options;
    options.num_windows = 5;
    const SsmeSequenceResult ssme = ComputeSsme(input, options);
    CdInput cd_input{gt.sequences[s].source.get(), prediction.source.get(), &gt.topology,
                     &entry.topology, gt.topology.region_names};
    const CdSequenceResult cd = ComputeCdSequence(cd_input, CdOptions{});
    const json& regions = result["sequences"][s]["regions"];
    for (size_t r = 0; r < gt.topology.region_names.size(); ++r) {
      const std::string& name = gt.topology.region_names[r];
      INFO(gt.sequences[s].definition.id << " " << name);
      const json& region = regions[name];
      if (ssme.regions[r].ssme) {
        CHECK(region["ssme"].get<double>() == *ssme.regions[r].ssme);
      } else {
        CHECK(region["ssme"].is_null());
      }
      CHECK(region["coverage"].get<double>() == ssme.regions[r].coverage);
      for (int h = 0; h < 5; ++h) {
        const auto& v = ssme.regions[r].ssme_h[h];
        CHECK(region["ssme_h"][h].is_null() == !v.has_value());
        if (v && name == "face") {
          CHECK(region["ssme_h"][h].get<double>() == *v);
          sum_h[h] += *v;
          ++count_h[h];
        }
      }
      if (cd.regions[r].cd) {
        CHECK(region["cd"]["mean"].get<double>() == cd.regions[r].cd->mean);
        CHECK(region["cd"]["median"].get<double>() == cd.regions[r].cd->median);
      } else {
        CHECK(region["cd"].is_null());
      }
    }
  }
  // protocol 4, computed here independently: mean over sequences per h, then over h.
  double bar = 0;
  int windows = 0;
  for (int h = 0; h < 5; ++h) {
    if (count_h[h] == 0) continue;
    const double mean = sum_h[h] / count_h[h];
    CHECK(result["summary"]["face"]["ssme_h"][h].get<double>() == Approx(mean).epsilon(1e-12));
    bar += mean;
    ++windows;
  }
  REQUIRE(windows > 0);
  CHECK(result["summary"]["face"]["ssme"].get<double>() == Approx(bar / windows).epsilon(1e-12));
}

TEST_CASE("Shards + merge are byte-identical to a single run (any thread count)") {
  const fs::path& single = SingleRun();
  std::vector<std::string> shard_dirs;
  for (int i = 0; i < 3; ++i) {
    const fs::path dir = kWork / fmt::format("tiny_shard{}", i);
    fs::remove_all(dir);
    const RunResult run =
        Run(fmt::format("--gt {} --pred {} --out {} {} --shard {}/3 --threads 1 --quiet",
                        kTinyGt.string(), kTinyPred.string(), dir.string(), kTinyArgs, i));
    INFO(run.err);
    REQUIRE(run.code == 0);
    CHECK_FALSE(fs::exists(dir / "leaderboard.json"));  // shards write only the cache
    shard_dirs.push_back(dir.string());
  }
  // Shards own whole sequences (protocol 6.9): the tiny tree's two sequences go to shards 0 and
  // 1, every entry of each; shard 2 owns none.
  std::vector<std::set<std::string>> sequences_of(3);
  std::vector<size_t> records(3, 0);
  for (int i = 0; i < 3; ++i) {
    for (const auto& item : fs::recursive_directory_iterator(fs::path(shard_dirs[i]) / "cache")) {
      if (!item.is_regular_file() || item.path().filename() == "manifest.json") continue;
      sequences_of[i].insert(item.path().stem().string());
      ++records[i];
    }
  }
  CHECK(sequences_of[0].size() == 1);
  CHECK(sequences_of[1].size() == 1);
  CHECK(sequences_of[0] != sequences_of[1]);
  CHECK(records[0] == records[1]);
  CHECK(records[0] > 1);
  CHECK(records[2] == 0);
  const fs::path merged = kWork / "tiny_merged";
  fs::remove_all(merged);
  // An incomplete merge is an input error naming the missing pairs.
  const RunResult partial =
      Run(fmt::format("merge {} {} --out {}", shard_dirs[0], shard_dirs[2], merged.string()));
  CHECK(partial.code == 3);
  CHECK(partial.err.find("have no result") != std::string::npos);
  const RunResult merge = Run(fmt::format("merge {} {} {} --out {}", shard_dirs[0], shard_dirs[1],
                                          shard_dirs[2], merged.string()));
  INFO(merge.err);
  REQUIRE(merge.code == 0);
  CheckSameOutputs(single, merged);
  // Shards of a run with other options do not merge.
  const fs::path other = kWork / "tiny_other";
  fs::remove_all(other);
  REQUIRE(Run(fmt::format("--gt {} --pred {} --out {} --windows 4 --shard 0/3 --quiet",
                          kTinyGt.string(), kTinyPred.string(), other.string()))
              .code == 0);
  CHECK(Run(fmt::format("merge {} {} {} --out {}", other.string(), shard_dirs[1], shard_dirs[2],
                        (kWork / "tiny_bad_merge").string()))
            .code == 3);
}

TEST_CASE("Resume after an interrupted run gives identical outputs") {
  const fs::path& single = SingleRun();
  const fs::path dir = kWork / "tiny_resume";
  fs::remove_all(dir);
  fs::copy(single, dir, fs::copy_options::recursive);
  // Simulate an interruption: reports not written yet, two pairs not cached, a stray temp file.
  fs::remove_all(dir / "results");
  fs::remove_all(dir / "error_maps");
  fs::remove(dir / "leaderboard.json");
  fs::remove(dir / "report.html");
  std::vector<fs::path> caches;
  for (const auto& item : fs::recursive_directory_iterator(dir / "cache")) {
    if (item.is_regular_file() && item.path().filename() != "manifest.json") {
      caches.push_back(item.path());
    }
  }
  std::sort(caches.begin(), caches.end());
  REQUIRE(caches.size() > 3);
  fs::remove(caches[0]);
  fs::remove(caches[2]);
  WriteText(caches[1].string() + ".tmp.999.0", "{\"truncated");
  const RunResult rerun = Run(fmt::format("--gt {} --pred {} --out {} {}", kTinyGt.string(),
                                          kTinyPred.string(), dir.string(), kTinyArgs));
  INFO(rerun.err);
  REQUIRE(rerun.code == 0);
  CHECK(rerun.err.find(fmt::format("2 pairs evaluated, {} taken from the cache",
                                   caches.size() - 2)) != std::string::npos);
  fs::remove(caches[1].string() + ".tmp.999.0");
  CheckSameOutputs(single, dir);

  // The leaderboard subcommand rebuilds the same leaderboard and reports from the results files.
  const fs::path rebuilt = kWork / "tiny_rebuilt";
  fs::remove_all(rebuilt);
  std::string files;
  for (const auto& item : fs::directory_iterator(dir / "results")) {
    files += fmt::format(" {}", item.path().string());
  }
  REQUIRE(Run(fmt::format("leaderboard{} --out {}", files, rebuilt.string())).code == 0);
  for (const char* name :
       {"leaderboard.json", "leaderboard.md", "leaderboard.tex", "report.html"}) {
    INFO(name);
    CHECK(ReadFileToString((rebuilt / name).string()) ==
          ReadFileToString((single / name).string()));
  }
}

TEST_CASE("prepare: a Multiface-shaped tree becomes a benchmark that evaluates") {
  const fs::path root = kWork / "multiface";
  fs::remove_all(root);
  const std::string subject =
      synthetic::GenerateMultifaceTree(synthetic::MultifaceTreeConfigForSize("tiny"), root.string())
          .at(0);
  const std::string prepare = "prepare " + root.string();
  // Usage errors (exit 2) and bad roots (exit 3), before anything is written.
  CHECK(Run(prepare).code == 2);  // no --topology
  CHECK(Run(prepare + " --topology synthetic_gt --cameras-per-segment 0").code == 2);
  CHECK(Run(prepare + " --topology synthetic_gt --sequences x.txt --cameras-per-segment 2").code ==
        2);
  CHECK(Run(prepare + " --topology synthetic_gt --out " + (kWork / "elsewhere").string()).code ==
        2);
  CHECK(Run(prepare + " --topology no_such_topology").code == 2);
  const std::string krt = (root / subject / "KRT").string();
  const RunResult not_folder = Run("prepare " + krt + " --topology synthetic_gt");
  CHECK(not_folder.code == 3);
  CHECK(not_folder.err ==
        "ssme_eval: invalid input: " + krt + ": not a folder (expected a Multiface download)\n");
  const RunResult dry = Run(prepare + " --topology synthetic_gt --dry-run");
  CHECK(dry.code == 0);
  CHECK(dry.err.find("dry run") != std::string::npos);
  CHECK_FALSE(fs::exists(root / "benchmark.json"));

  const RunResult prepared =
      Run(prepare + " --topology synthetic_gt --cameras-per-segment 2 --name multiface-tiny");
  INFO(prepared.err);
  REQUIRE(prepared.code == 0);
  CHECK(prepared.err.find("E001_jaw_open: 12 frames, 5 cameras with every image; sequences: "
                          "400002 400009") != std::string::npos);
  CHECK(prepared.err.find("wrote " + (root / "benchmark.json").string() + " (4 sequences)") !=
        std::string::npos);
  const std::string written = ReadFileToString((root / "benchmark.json").string());
  // An existing benchmark.json is replaced only with --force (and the same plan, same bytes).
  CHECK(Run(prepare + " --topology synthetic_gt --cameras-per-segment 2").code == 2);
  CHECK(Run(prepare +
            " --topology synthetic_gt --cameras-per-segment 2 --name multiface-tiny "
            "--force --quiet --out " +
            root.string())
            .code == 0);
  CHECK(ReadFileToString((root / "benchmark.json").string()) == written);
  const json benchmark = json::parse(written);
  CHECK(benchmark["name"] == "multiface-tiny");
  CHECK_FALSE(benchmark.contains("options"));

  // The GT itself, posed by its transform files (world frame), as a perspective prediction.
  const fs::path pred = root.parent_path() / "multiface_pred" / "gt_posed";
  fs::remove_all(pred.parent_path());
  WriteText(pred / "method.json", json({{"name", "GT posed"},
                                        {"adapter", "perspective"},
                                        {"topology", "synthetic_gt"},
                                        {"category", "sequence"}})
                                      .dump(1));
  const std::vector<KrtCamera> cameras = ReadKrt(krt);
  for (const json& sequence : benchmark["sequences"]) {
    const fs::path dir = pred / sequence["id"].get<std::string>();
    const fs::path meshes =
        root / subject / "tracked_mesh" / sequence["segment"].get<std::string>();
    for (const json& frame : sequence["frames"]) {
      const std::string name = frame.get<std::string>();
      TriangleMesh mesh = ReadMesh((meshes / (name + ".obj")).string());
      const Rigid3d pose = ReadHeadPose((meshes / (name + "_transform.txt")).string());
      for (Eigen::Vector3f& v : mesh.vertices) v = (pose * v.cast<double>()).cast<float>();
      fs::create_directories(dir / "meshes");
      WriteObj((dir / "meshes" / (name + ".obj")).string(), mesh);
    }
    const auto camera = std::find_if(cameras.begin(), cameras.end(), [&](const KrtCamera& c) {
      return c.name == sequence["camera"].get<std::string>();
    });
    REQUIRE(camera != cameras.end());
    const PinholeCamera& c = camera->camera;
    json rotation = json::array();
    for (int r = 0; r < 3; ++r) {
      rotation.push_back({c.cam_from_world.rotation(r, 0), c.cam_from_world.rotation(r, 1),
                          c.cam_from_world.rotation(r, 2)});
    }
    const Eigen::Vector3d& t = c.cam_from_world.translation;
    WriteText(dir / "cameras.json",
              json({{"image_size", benchmark["image_size"]},
                    {"camera",
                     {{"K", {{c.fx, 0, c.cx}, {0, c.fy, c.cy}, {0, 0, 1}}},
                      {"R", rotation},
                      {"t", {t.x(), t.y(), t.z()}},
                      {"dist",
                       {c.distortion.coeffs[0], c.distortion.coeffs[1], c.distortion.coeffs[2],
                        c.distortion.coeffs[3], c.distortion.coeffs[4]}}}}})
                  .dump(1));
  }
  const fs::path out = kWork / "multiface_out";
  fs::remove_all(out);
  const RunResult evaluated =
      Run(fmt::format("--gt {} --pred {} --out {} --windows 3 --cd-every 0", root.string(),
                      pred.parent_path().string(), out.string()));
  INFO(evaluated.err);
  REQUIRE(evaluated.code == 0);
  const json result = ReadJson(out / "results" / "gt_posed.json");
  CHECK(result["benchmark"] == "multiface-tiny");
  REQUIRE(result["sequences"].size() == 4);
  CHECK(result["sequences"][0]["id"] == subject + "--E001_jaw_open--400002");
  CHECK(result["summary"]["face"]["ssme"].is_number());

  // The tree is consistent: with its transform files applied (protocol 5.5, explicit here), the
  // posed GT is exact.
  json posed = benchmark;
  posed["options"] = {{"apply_head_pose", true}};
  WriteText(root / "benchmark.json", posed.dump(1));
  const fs::path exact = kWork / "multiface_exact";
  fs::remove_all(exact);
  REQUIRE(Run(fmt::format("--gt {} --pred {} --out {} --windows 3 --cd-every 0 --quiet",
                          root.string(), pred.parent_path().string(), exact.string()))
              .code == 0);
  const json exact_face = ReadJson(exact / "results" / "gt_posed.json")["summary"]["face"];
  CHECK(exact_face["ssme"].get<double>() == Approx(0).margin(1e-6));
  CHECK(exact_face["coverage"].get<double>() == 1.0);
}

TEST_CASE("Statistics: --ci adds intervals to the tables only; compare pairs two results") {
  const fs::path& single = SingleRun();
  // --ci with another thread count: the same files except the tables, which gain the intervals.
  const fs::path ci = kWork / "tiny_ci";
  fs::remove_all(ci);
  const RunResult run =
      Run(fmt::format("--gt {} --pred {} --out {} {} --ci --threads 1 --quiet", kTinyGt.string(),
                      kTinyPred.string(), ci.string(), kTinyArgs));
  INFO(run.err);
  REQUIRE(run.code == 0);
  const auto with_ci = Outputs(ci), without = Outputs(single);
  REQUIRE(with_ci.size() == without.size());
  for (const auto& [name, bytes] : without) {
    INFO(name);
    if (name == "leaderboard.md" || name == "leaderboard.tex") {
      CHECK(with_ci.at(name) != bytes);
      CHECK(with_ci.at(name).find("bootstrap percentile interval") != std::string::npos);
    } else if (name == "output_set.json") {
      CHECK(with_ci.at(name) != bytes);  // it lists the tables' sizes (protocol 6.6)
    } else {
      CHECK(with_ci.at(name) == bytes);
    }
  }
  // The results carry the statistics of protocol 8; each sequence its segment and view.
  const json result = ReadJson(single / "results" / "flowface_like.json");
  CHECK(result["statistics"]["seed"] == 1397968197);
  CHECK(result["summary"]["face"]["ssme_ci"].is_array());
  CHECK(result["summary"]["face"]["ssme_spread"]["sequences"] == 2);
  for (const json& sequence : result["sequences"]) {
    CHECK_FALSE(sequence["segment"].get<std::string>().empty());
    CHECK(sequence["view"]["yaw"].is_number());
  }
  CHECK(result["breakdowns"]["segment"].size() >= 1);
  // The leaderboard subcommand with --ci writes the same tables as the run with --ci.
  const fs::path rebuilt = kWork / "tiny_ci_rebuilt";
  fs::remove_all(rebuilt);
  std::string files;
  for (const auto& item : fs::directory_iterator(single / "results")) {
    files += fmt::format(" {}", item.path().string());
  }
  REQUIRE(Run(fmt::format("leaderboard{} --ci --out {} --quiet", files, rebuilt.string())).code ==
          0);
  CHECK(ReadFileToString((rebuilt / "leaderboard.md").string()) == with_ci.at("leaderboard.md"));
  CHECK(ReadFileToString((rebuilt / "leaderboard.tex").string()) == with_ci.at("leaderboard.tex"));

  // compare: a table on stdout, the JSON with --out; the same bytes every time.
  const std::string a = (single / "results" / "flowface_like.json").string();
  const std::string b = (single / "results" / "deca_like.json").string();
  const fs::path comparison = kWork / "comparison.json";
  const RunResult compare = Run(fmt::format("compare {} {} --out {}", a, b, comparison.string()));
  INFO(compare.err);
  REQUIRE(compare.code == 0);
  // deca_like's face SSME is nulled (coverage) on one of the two sequences: one SSME pair, whose
  // two sign patterns both reach |T| (p = 1), and two CD pairs (4 patterns).
  CHECK(compare.out.find("| face | SSME (px) | 1 |") != std::string::npos);
  CHECK(compare.out.find("| 1 (2/2, exact) | no |") != std::string::npos);
  CHECK(compare.out.find("| face | CD (mm) | 2 |") != std::string::npos);
  CHECK(compare.out.find("smallest possible p is 2/2^2") != std::string::npos);
  const json cmp = ReadJson(comparison);
  CHECK(cmp["schema"] == "ssme-comparison/1");
  CHECK(cmp["sequences"]["common"] == 2);
  CHECK(cmp["regions"]["face"]["ssme"]["pairs"] == 1);
  CHECK(cmp["regions"]["face"]["ssme"]["ci"].is_null());
  CHECK(cmp["regions"]["face"]["cd"]["pairs"] == 2);
  CHECK(cmp["regions"]["face"]["cd"]["p_total"] == 4);
  const std::string first = ReadFileToString(comparison.string());
  REQUIRE(Run(fmt::format("compare {} {} --out {}", a, b, comparison.string())).code == 0);
  CHECK(ReadFileToString(comparison.string()) == first);
  // An entry against itself: difference 0, p = 1.
  const RunResult same = Run(fmt::format("compare {} {} --out {}", a, a, comparison.string()));
  REQUIRE(same.code == 0);
  CHECK(ReadJson(comparison)["regions"]["face"]["ssme"]["mean_difference"] == 0.0);
  CHECK(ReadJson(comparison)["regions"]["face"]["ssme"]["p"] == 1.0);
  // Errors: one file (usage), a missing file and results of other options (input).
  CHECK(Run(fmt::format("compare {}", a)).code == 2);
  CHECK(Run(fmt::format("compare {} {}", a, (kWork / "none.json").string())).code == 3);
  const fs::path other = kWork / "tiny_other_windows";
  fs::remove_all(other);
  REQUIRE(Run(fmt::format("--gt {} --pred {} --out {} --windows 4 --cd-every 0 --quiet",
                          kTinyGt.string(), kTinyPred.string(), other.string()))
              .code == 0);
  const RunResult incomparable =
      Run(fmt::format("compare {} {}", a, (other / "results" / "deca_like.json").string()));
  CHECK(incomparable.code == 3);
  CHECK(incomparable.err.find("not comparable") != std::string::npos);
}
