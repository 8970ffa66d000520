#pragma once

// Shared by the end-to-end tests of the ssme_eval binary (cli_test.cc, cli_tools_test.cc): running
// the program, reading its outputs, and a hand-built plane tree with an analytic answer. Each test
// program works in its own folder, SSME_E2E_WORK (a compile definition), so that ctest -j runs
// them side by side.

#include <fmt/format.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "io/file_io.h"

namespace e2e {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using ssme::ReadFileToString;

inline const fs::path kWork = fs::current_path() / SSME_E2E_WORK;

struct RunResult {
  int code = -1;
  std::string err;
  std::string out;  // stdout
};

inline RunResult Run(const std::string& args) {
  static int counter = 0;
  const fs::path err = kWork / fmt::format("stderr_{}.txt", counter++);
  fs::create_directories(kWork);
  const std::string command =
      fmt::format("{} {} > {}.stdout 2> {}", SSME_EVAL_EXE, args, err.string(), err.string());
  const int status = std::system(command.c_str());
  RunResult result;
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = ReadFileToString(err.string());
  result.out = ReadFileToString(err.string() + ".stdout");
  return result;
}

inline void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

inline json ReadJson(const fs::path& path) { return json::parse(ReadFileToString(path.string())); }

// Every output file below `dir` except the cache, relative path -> bytes.
inline std::map<std::string, std::string> Outputs(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& item : fs::recursive_directory_iterator(dir)) {
    const std::string relative = fs::relative(item.path(), dir).generic_string();
    if (!item.is_regular_file() || relative.rfind("cache/", 0) == 0) continue;
    files[relative] = ReadFileToString(item.path().string());
  }
  return files;
}

inline void CheckSameOutputs(const fs::path& a, const fs::path& b) {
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
inline constexpr int kPlaneFrames = 8;

inline std::string PlaneFaces() {
  std::string obj;
  for (int j = 0; j + 1 < 7; ++j) {
    for (int i = 0; i + 1 < 9; ++i) {
      const int a = j * 9 + i + 1, b = a + 1, c = a + 9, d = c + 1;
      obj += fmt::format("f {} {} {}\nf {} {} {}\n", a, b, d, a, d, c);
    }
  }
  return obj;
}

inline std::string PlaneObj(double shift_x) {
  std::string obj;
  for (int j = 0; j < 7; ++j) {
    for (int i = 0; i < 9; ++i) {
      obj += fmt::format("v {} {} 100\n", -40 + 10 * i + shift_x, -30 + 10 * j);
    }
  }
  return obj + PlaneFaces();
}

// A head pose (world from head) of frame t with a non-trivial rotation and translation.
inline Eigen::Isometry3d PlaneHeadPose(int t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::AngleAxisd((20.0 + 2 * t) * M_PI / 180, Eigen::Vector3d(0.2, 0.1, 1).normalized())
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(3 + 0.5 * t, -2, 1.5);
  return pose;
}

// PlaneObj(shift_x) stored head-relative, X_head = pose^-1 X_world (Multiface's layout), and the
// pose as <frame>_transform.txt text.
inline std::string HeadRelativePlaneObj(double shift_x, const Eigen::Isometry3d& pose) {
  std::string obj;
  for (int j = 0; j < 7; ++j) {
    for (int i = 0; i < 9; ++i) {
      const Eigen::Vector3d head =
          pose.inverse() * Eigen::Vector3d(-40 + 10 * i + shift_x, -30 + 10 * j, 100);
      obj += fmt::format("v {:.17g} {:.17g} {:.17g}\n", head.x(), head.y(), head.z());
    }
  }
  return obj + PlaneFaces();
}

inline std::string TransformText(const Eigen::Isometry3d& pose) {
  std::string text;
  for (int r = 0; r < 3; ++r) {
    text += fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}\n", pose(r, 0), pose(r, 1), pose(r, 2),
                        pose(r, 3));
  }
  return text;
}

inline std::string PlaneTopology() {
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

inline std::vector<std::string> PlaneFrames() {
  std::vector<std::string> frames;
  for (int t = 0; t < kPlaneFrames; ++t) frames.push_back(fmt::format("{:06d}", t));
  return frames;
}

inline void AddPlaneMethod(const fs::path& pred, const std::string& folder, const std::string& name,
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

inline fs::path MakePlaneTree(const std::string& name) {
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

}  // namespace e2e
