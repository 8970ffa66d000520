// End-to-end tests of the ssme_eval binary (issue 7.5): a hand-built plane tree with an analytic
// answer, the synthetic tiny subset (schemas, numbers equal to the library's, shard + merge and
// resume byte-identical to a single run), and the exit codes of SPEC 6.

#include <fmt/format.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/atomic_write.h"
#include "metrics/chamfer.h"
#include "metrics/error_map.h"
#include "metrics/ssme.h"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using namespace ssme;

namespace {

const fs::path kWork = fs::current_path() / "e2e_cli_work";

struct RunResult {
  int code = -1;
  std::string err;
};

RunResult Run(const std::string& args) {
  static int counter = 0;
  const fs::path err = kWork / fmt::format("stderr_{}.txt", counter++);
  fs::create_directories(kWork);
  const std::string command =
      fmt::format("{} {} > {}.stdout 2> {}", SSME_EVAL_EXE, args, err.string(), err.string());
  const int status = std::system(command.c_str());
  RunResult result;
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = ReadWholeFile(err.string());
  return result;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

json ReadJson(const fs::path& path) { return json::parse(ReadWholeFile(path.string())); }

// Every output file below `dir` except the cache, relative path -> bytes.
std::map<std::string, std::string> Outputs(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& item : fs::recursive_directory_iterator(dir)) {
    const std::string relative = fs::relative(item.path(), dir).generic_string();
    if (!item.is_regular_file() || relative.rfind("cache/", 0) == 0) continue;
    files[relative] = ReadWholeFile(item.path().string());
  }
  return files;
}

void CheckSameOutputs(const fs::path& a, const fs::path& b) {
  const auto fa = Outputs(a), fb = Outputs(b);
  std::set<std::string> names_a, names_b;
  for (const auto& [name, bytes] : fa) names_a.insert(name);
  for (const auto& [name, bytes] : fb) names_b.insert(name);
  REQUIRE(names_a == names_b);
  for (const auto& [name, bytes] : fa) {
    INFO(name);
    CHECK(bytes == fb.at(name));
  }
}

// ---- A hand-built tree: a fronto-parallel plane grid translating in X ----
// Camera fx = fy = 50, image 64 x 48; plane at Z = 100 mm, 9 x 7 vertices 10 mm apart. The GT moves
// by 0.2 mm per frame (0.1 px per frame). The "double" prediction moves by 0.4 mm per frame, so
// |f - f'| = 0.1 h px for every pixel and SSME_h = 0.1 h, SSME-bar = 0.1 (N_H + 1) / 2. The "exact"
// prediction is the GT itself: SSME 0, CD 0, coverage 1.
constexpr int kPlaneFrames = 8;

std::string PlaneObj(double shift_x) {
  std::string obj;
  for (int j = 0; j < 7; ++j) {
    for (int i = 0; i < 9; ++i) {
      obj += fmt::format("v {} {} 100\n", -40 + 10 * i + shift_x, -30 + 10 * j);
    }
  }
  for (int j = 0; j + 1 < 7; ++j) {
    for (int i = 0; i + 1 < 9; ++i) {
      const int a = j * 9 + i + 1, b = a + 1, c = a + 9, d = c + 1;
      obj += fmt::format("f {} {} {}\nf {} {} {}\n", a, b, d, a, d, c);
    }
  }
  return obj;
}

std::string PlaneTopology() {
  // Keypoints at grid vertices (x, y): eyes at y = -10, subnasale (0, 10), mouth corners y = 20.
  auto vid = [](int x, int y) { return (y + 30) / 10 * 9 + (x + 40) / 10; };
  json topo = {{"name", "plane"}, {"num_vertices", 63}};
  std::vector<int> all(63);
  for (int i = 0; i < 63; ++i) all[i] = i;
  topo["regions"] = {{"face", all}};
  json keypoints = json::array();
  for (auto [x, y] : std::vector<std::pair<int, int>>{
           {-20, -10}, {-10, -10}, {10, -10}, {20, -10}, {0, 10}, {-10, 20}, {10, 20}}) {
    keypoints.push_back({{"vertex", vid(x, y)}});
  }
  topo["keypoints7"] = keypoints;
  return topo.dump(1);
}

std::vector<std::string> PlaneFrames() {
  std::vector<std::string> frames;
  for (int t = 0; t < kPlaneFrames; ++t) frames.push_back(fmt::format("{:06d}", t));
  return frames;
}

void AddPlaneMethod(const fs::path& pred, const std::string& folder, const std::string& name,
                    double speed, const std::string& category = "sequence") {
  const fs::path dir = pred / folder;
  WriteText(dir / "method.json", json({{"name", name},
                                       {"adapter", "perspective"},
                                       {"topology", "topology.json"},
                                       {"category", category},
                                       {"options", json::object()}})
                                     .dump(1));
  WriteText(dir / "topology.json", PlaneTopology());
  WriteText(dir / "s1" / "cameras.json",
            R"({"image_size": [64, 48], "camera": {"K": [[50, 0, 31.5], [0, 50, 23.5], [0, 0, 1]],
                "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 0], "dist": [0, 0, 0, 0]}})");
  const auto frames = PlaneFrames();
  for (int t = 0; t < kPlaneFrames; ++t) {
    WriteText(dir / "s1" / "meshes" / (frames[t] + ".obj"), PlaneObj(speed * t));
  }
}

fs::path MakePlaneTree(const std::string& name) {
  const fs::path root = kWork / name;
  fs::remove_all(root);
  const fs::path gt = root / "gt";
  const auto frames = PlaneFrames();
  WriteText(gt / "benchmark.json", json({{"name", "plane"},
                                         {"image_size", {64, 48}},
                                         {"units", "mm"},
                                         {"topology", "topology.json"},
                                         {"sequences",
                                          {{{"id", "s1"},
                                            {"subject", "subj"},
                                            {"segment", "seg"},
                                            {"camera", "cam0"},
                                            {"frames", frames}}}}})
                                       .dump(1));
  WriteText(gt / "topology.json", PlaneTopology());
  WriteText(gt / "subj" / "KRT",
            "cam0\n50 0 31.5\n0 50 23.5\n0 0 1\n0 0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n\n");
  for (int t = 0; t < kPlaneFrames; ++t) {
    WriteText(gt / "subj" / "tracked_mesh" / "seg" / (frames[t] + ".obj"), PlaneObj(0.2 * t));
  }
  AddPlaneMethod(root / "pred", "double", "Double speed", 0.4);
  AddPlaneMethod(root / "pred", "exact", "Exact", 0.2);
  return root;
}

}  // namespace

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
  CHECK(ReadWholeFile((out / "report.html").string()).find("Double speed") != std::string::npos);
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
  json spec = ReadJson(method);
  REQUIRE(spec["category"] == "sequence");
  spec["options"]["temporal_sigma"] = 1.5;
  WriteText(method, spec.dump(1));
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
  const std::string table = ReadWholeFile((out / "leaderboard.md").string());
  CHECK(table.find("| Exact |") != std::string::npos);
  CHECK(table.find("| Exact (smoothed) |") != std::string::npos);
  CHECK(table.find("| Double speed |") != std::string::npos);
}

TEST_CASE("Exit codes for bad input (SPEC 6)") {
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
      CHECK(ReadWholeFile(item.path().string()).find("NaN") == std::string::npos);
    }
  }

  // Recompute one method with the library and compare.
  const std::vector<MethodEntry> method = LoadMethod((kTinyPred / "flowface_like").string());
  const MethodEntry& entry = method.front();
  const json result = ReadJson(out / "results" / (entry.id + ".json"));
  std::vector<double> sum_h(5, 0.0);
  std::vector<int> count_h(5, 0);
  for (size_t s = 0; s < gt.sequences.size(); ++s) {
    const PredictionSequence prediction = OpenPrediction(entry, gt, s);
    SsmeInput input;
    input.gt = gt.sequences[s].source.get();
    input.pred = prediction.source.get();
    input.width = gt.spec.width;
    input.height = gt.spec.height;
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
      INFO(gt.sequences[s].spec.id << " " << name);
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
  // SPEC 4, computed here independently: mean over sequences per h, then over h.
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
  const fs::path merged = kWork / "tiny_merged";
  fs::remove_all(merged);
  // An incomplete merge is an input error naming the missing pairs.
  const RunResult partial =
      Run(fmt::format("merge {} {} --out {}", shard_dirs[0], shard_dirs[1], merged.string()));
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
    CHECK(ReadWholeFile((rebuilt / name).string()) == ReadWholeFile((single / name).string()));
  }
}
