// The generator: randomness, determinism (byte-identical trees for the same seed), the written
// files read back through the io readers, and every tracker's native files decoded with the
// formulas of protocol 5 / docs/adapters.md (re-implemented here independently of the adapters)
// reproducing the GT keypoint projections up to the tracker's error model.

#include "synthetic/generator.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/file_io.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "synthetic/face_model.h"
#include "synthetic/motion.h"
#include "synthetic/rig.h"

namespace ssme::synthetic {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(SSME_BINARY_DIR) / "synthetic_test_tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::map<std::string, std::string> ReadTree(const std::string& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) {
      files[fs::relative(e.path(), root).string()] = ReadFileToString(e.path().string());
    }
  }
  return files;
}

Json ReadJson(const std::string& path) { return Json::parse(ReadFileToString(path)); }

// A GT frame's world-space vertices: the head-relative .bin with its <frame>_transform.txt
// (3 rows [R|t], X_world = R X + t) applied, parsed here independently of the GT reader.
std::vector<Eigen::Vector3d> WorldVertices(const std::string& mesh_dir, const std::string& frame) {
  const std::vector<Eigen::Vector3f> head = ReadMultifaceBin(mesh_dir + "/" + frame + ".bin", {});
  std::istringstream in(ReadFileToString(mesh_dir + "/" + frame + "_transform.txt"));
  Eigen::Matrix<double, 3, 4> pose;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) in >> pose(r, c);
  REQUIRE(in);
  std::vector<Eigen::Vector3d> world;
  for (const Eigen::Vector3f& x : head) {
    world.push_back(pose.leftCols<3>() * x.cast<double>() + pose.col(3));
  }
  return world;
}

Eigen::Matrix3d ToMatrix(const Json& j) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}

TEST_CASE("Rng: uniforms in [0, 1), normals with unit variance, fixed streams", "[synthetic]") {
  Rng a(42), b(42);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = a.Uniform();
    REQUIRE(u >= 0);
    REQUIRE(u < 1);
    CHECK(u == b.Uniform());
    const double x = a.Normal();
    CHECK(x == b.Normal());
    sum += x;
    sum2 += x * x;
  }
  CHECK(sum / n == Approx(0).margin(0.01));
  CHECK(sum2 / n == Approx(1).epsilon(0.01));
  // std::mt19937_64 is specified bit for bit: the 10000th output of the default seed.
  std::mt19937_64 engine;
  engine.discard(9999);
  CHECK(engine() == 9981545732273789042ull);
  CHECK(DeriveSeed(1, "a") != DeriveSeed(1, "b"));
  CHECK(DeriveSeed(1, "a") != DeriveSeed(2, "a"));
  CHECK(DeriveSeed(7, "script/x") == DeriveSeed(7, "script/x"));
}

TEST_CASE("sizes", "[synthetic]") {
  const SynthConfig demo = ConfigForSize("demo"), full = ConfigForSize("full");
  CHECK(demo.num_sequences == 3);
  CHECK(full.num_sequences == 86);
  CHECK(full.scale == 1.0);
  CHECK_THROWS_AS(ConfigForSize("huge"), UsageError);
  const Rig rig = MultifaceRig(1.0);
  CHECK(rig.width == 1334);
  CHECK(rig.height == 2048);
  const Rig quarter = MultifaceRig(0.25);
  CHECK(quarter.width == 334);
  CHECK(quarter.height == 512);
  // K scales about pixel centres: c' = (c + 0.5) s - 0.5.
  CHECK(quarter.cameras[0].camera.cx == Approx((rig.cameras[0].camera.cx + 0.5) * 0.25 - 0.5));
  CHECK(quarter.cameras[0].camera.fx == Approx(rig.cameras[0].camera.fx * 0.25));
}

TEST_CASE("the rig looks at the face: every camera sees the nose tip near the image centre",
          "[synthetic]") {
  const Rig rig = MultifaceRig(1.0);
  REQUIRE(rig.cameras.size() == 5);
  for (const KrtCamera& c : rig.cameras) {
    INFO(c.name);
    Eigen::Vector2d px;
    REQUIRE(c.camera.Project(Eigen::Vector3d(0, -5, 20), &px));
    CHECK(std::abs(px.x() - 667) < 10);
    CHECK(std::abs(px.y() - 1024) < 10);
    const double distance = c.camera.cam_from_world.Inverse().translation.norm();
    CHECK(distance > 950);
    CHECK(distance < 1100);
    CHECK(c.camera.fx > 6900);
    CHECK(c.camera.fx < 7100);
  }
  // Frontal camera: the subject's right eye (negative x) appears on the image's left.
  Eigen::Vector2d right_eye, left_eye;
  REQUIRE(rig.cameras[0].camera.Project(Eigen::Vector3d(-44.5, 26.6, 31.7), &right_eye));
  REQUIRE(rig.cameras[0].camera.Project(Eigen::Vector3d(44.5, 26.6, 31.7), &left_eye));
  CHECK(right_eye.x() < left_eye.x());
  CHECK(right_eye.y() < 1024);  // eyes above the centre: y up in the world is up in the image
}

TEST_CASE("generation is deterministic and seed-dependent", "[synthetic]") {
  SynthConfig config = ConfigForSize("tiny");
  config.num_frames = 6;
  const std::string a = TempDir("det_a"), b = TempDir("det_b"), c = TempDir("det_c");
  GenerateDataset(config, a);
  GenerateDataset(config, b);
  config.seed = 2;
  GenerateDataset(config, c);
  const auto ta = ReadTree(a), tb = ReadTree(b), tc = ReadTree(c);
  REQUIRE(ta.size() > 50);
  CHECK(ta.size() == tb.size());
  for (const auto& [name, bytes] : ta) {
    INFO(name);
    REQUIRE(tb.count(name) == 1);
    CHECK(tb.at(name) == bytes);
  }
  int differing = 0;
  for (const auto& [name, bytes] : ta) differing += tc.count(name) && tc.at(name) != bytes;
  CHECK(differing > 20);
}

TEST_CASE("the tree reads back through the io readers", "[synthetic]") {
  const SynthConfig config = ConfigForSize("tiny");
  const std::string out = TempDir("tree");
  GenerateDataset(config, out);
  const BenchmarkSpec definition = ReadBenchmarkJson(out + "/gt/benchmark.json");
  CHECK(definition.width == 167);
  CHECK(definition.height == 256);
  CHECK(definition.topology == "synthetic_gt");
  REQUIRE(definition.sequences.size() == 2);
  const FaceModel gt = BuildGtModel();
  const Rig rig = MultifaceRig(config.scale);
  for (const SequenceSpec& s : definition.sequences) {
    INFO(s.id);
    CHECK(s.frames.size() == 12);
    const std::vector<KrtCamera> krt = ReadKrt(out + "/gt/" + s.subject + "/KRT");
    REQUIRE(krt.size() == rig.cameras.size());
    for (size_t i = 0; i < krt.size(); ++i) {
      CHECK(krt[i].name == rig.cameras[i].name);
      CHECK(krt[i].camera.fx == Approx(rig.cameras[i].camera.fx).epsilon(1e-12));
      CHECK(krt[i].camera.cy == Approx(rig.cameras[i].camera.cy).epsilon(1e-12));
      CHECK((krt[i].camera.cam_from_world.rotation - rig.cameras[i].camera.cam_from_world.rotation)
                .norm() < 1e-9);
      CHECK(krt[i].camera.distortion.coeffs == rig.cameras[i].camera.distortion.coeffs);
    }
    // Head-relative meshes with the head pose beside them (Multiface's layout): rotations that
    // move from frame to frame, and the head-relative shape staying near the canonical face.
    const std::string mesh_dir = out + "/gt/" + s.subject + "/tracked_mesh/" + s.segment;
    Eigen::Vector3d first_translation = Eigen::Vector3d::Zero();
    double moved = 0;
    for (const std::string& f : s.frames) {
      const auto v = ReadMultifaceBin(mesh_dir + "/" + f + ".bin", gt.topology.num_vertices);
      CHECK(v.size() == gt.rest.size());
      std::istringstream in(ReadFileToString(mesh_dir + "/" + f + "_transform.txt"));
      Eigen::Matrix<double, 3, 4> pose;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) in >> pose(r, c);
      REQUIRE(in);
      const Eigen::Matrix3d R = pose.leftCols<3>();
      CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-12);
      CHECK(R.determinant() > 0);
      if (f == s.frames.front()) first_translation = pose.col(3);
      moved = std::max(moved, (pose.col(3) - first_translation).norm());
      // The subnasale within a few mm of its rest position (identity and expressions only).
      const uint32_t subnasale = kKeypointVertices[4];
      CHECK((v[subnasale].cast<double>() - gt.rest[subnasale]).norm() < 15);
    }
    CHECK(moved > 0.5);  // mm: the head moves, in the transforms
  }
  for (const std::string& folder : TrackerFolders()) {
    const MethodSpec m = ReadMethodJson(out + "/pred/" + folder + "/method.json");
    CHECK_FALSE(m.adapter.empty());
    CHECK((m.topology == "synthetic_bfm_like" || m.topology == "synthetic_flame_like"));
  }
  const CamerasFile cams =
      ReadCamerasJson(out + "/pred/flowface_like/" + definition.sequences[0].id + "/cameras.json");
  REQUIRE(cams.camera.has_value());
  CHECK(cams.width == 167);
}

// Keypoint pixels of each tracker, decoded from its native files with the documented formulas.
struct Decoded {
  std::vector<Eigen::Vector2d> pixels;
  bool present = false;
};

Decoded DecodeKeypoints(const std::string& dir, const Json& method, const std::string& seq,
                        const std::string& frame, int H) {
  Decoded d;
  const std::string adapter = method["adapter"];
  const std::string sd = dir + "/" + seq;
  const std::string mesh_path = sd + "/meshes/" + frame + (adapter == "mpt" ? ".ply" : ".obj");
  if (!fs::exists(mesh_path)) return d;
  d.present = true;
  const TriangleMesh mesh = ReadMesh(mesh_path);
  for (uint32_t k : kKeypointVertices) {
    const Eigen::Vector3d X = mesh.vertices[k].cast<double>();
    Eigen::Vector2d px;
    if (adapter == "perspective") {
      const Json c = ReadJson(sd + "/cameras.json")["camera"];
      CameraJson cj;
      cj.K = ToMatrix(c["K"]);
      cj.R = ToMatrix(c["R"]);
      for (int i = 0; i < 3; ++i) cj.t[i] = c["t"][i];
      for (size_t i = 0; i < c["dist"].size(); ++i) cj.dist.coeffs[i] = c["dist"][i];
      REQUIRE(ToPinholeCamera(cj, "test").Project(X, &px));
    } else if (adapter == "screen") {
      const std::string flip = method["options"]["y_flip"];
      px = {X.x(), flip == "H" ? H - X.y() : H - 1 - X.y()};
    } else if (adapter == "ortho_crop") {
      const Json e = ReadJson(sd + "/cams.json")["frames"][frame];
      const double s = e["cam"][0], tx = e["cam"][1], ty = e["cam"][2];
      const double crop = e["crop_size"];
      const Eigen::Vector3d c((s * (X.x() + tx) + 1) * crop / 2, (-s * (X.y() + ty) + 1) * crop / 2,
                              1);
      px = (ToMatrix(e["tform"]).inverse() * c).head<2>();
    } else if (adapter == "mpt") {
      const Json t = ReadJson(sd + "/tracker.json");
      const Json e = t["frames"][frame];
      const double units = method["options"]["units_to_mm"];
      Eigen::Vector3d tt;
      for (int i = 0; i < 3; ++i) tt[i] = e["t"][i];
      // Vertices and t in the same (MPT world) units: scaling both keeps the projection.
      const Eigen::Vector3d Xc = units * (ToMatrix(e["R"]) * X + tt);
      const Eigen::Matrix3d K = ToMatrix(e["K"]);
      const double up = K(0, 0) * Xc.x() / Xc.z() + K(0, 2),
                   vp = K(1, 1) * Xc.y() / Xc.z() + K(1, 2);
      const double S = t["crop"]["size"], x0 = t["crop"]["x0"], y0 = t["crop"]["y0"];
      const double Wp = t["image_size"][0], Hp = t["image_size"][1];
      px = {(up + 0.5) * S / Wp - 0.5 + x0, (vp + 0.5) * S / Hp - 0.5 + y0};
    } else if (adapter == "hrn") {
      const Json h = ReadJson(sd + "/hrn_cams.json");
      const double f = h["focal"], c = h["center"], dist = h["camera_distance"],
                   crop = h["crop_size"];
      const double zc = dist - X.z();
      const Eigen::Vector3d uc(f * X.x() / zc + c, (crop - 1) - (f * X.y() / zc + c), 1);
      px = (ToMatrix(h["frames"][frame]["tform"]).inverse() * uc).head<2>();
    } else {
      FAIL("unknown adapter " << adapter);
    }
    d.pixels.push_back(px);
  }
  return d;
}

TEST_CASE("native files reproduce the GT keypoint projections", "[synthetic]") {
  const SynthConfig config = ConfigForSize("tiny");  // 1/8 resolution: fx about 875 px
  const std::string out = TempDir("native");
  GenerateDataset(config, out);
  const BenchmarkSpec definition = ReadBenchmarkJson(out + "/gt/benchmark.json");
  const FaceModel gt = BuildGtModel();
  // Mean keypoint error bounds (pixels at 1/8 resolution) implied by the error models: rotation
  // jitter of about 1 degree and translations of 1-2 mm move points by about 1-2 px here.
  const std::map<std::string, double> bound = {{"flowface_like", 0.6}, {"deca_like", 6},
                                               {"3ddfa_like", 6},      {"prnet_like", 7},
                                               {"mpt_like", 2},        {"hrn_like", 5}};
  for (const std::string& folder : TrackerFolders()) {
    const std::string dir = out + "/pred/" + folder;
    const Json method = ReadJson(dir + "/method.json");
    double sum = 0;
    int count = 0;
    for (const SequenceSpec& s : definition.sequences) {
      const auto krt = ReadKrt(out + "/gt/" + s.subject + "/KRT");
      const PinholeCamera* cam = nullptr;
      for (const auto& k : krt) {
        if (k.name == s.camera) cam = &k.camera;
      }
      REQUIRE(cam);
      for (const std::string& f : s.frames) {
        const Decoded d = DecodeKeypoints(dir, method, s.id, f, definition.height);
        if (!d.present) continue;
        const std::vector<Eigen::Vector3d> v =
            WorldVertices(out + "/gt/" + s.subject + "/tracked_mesh/" + s.segment, f);
        for (int k = 0; k < 7; ++k) {
          Eigen::Vector2d g;
          REQUIRE(cam->Project(v[kKeypointVertices[k]], &g));
          sum += (d.pixels[k] - g).norm();
          ++count;
        }
        // Not mirrored: the subject's right eye (keypoint 0) is left of the left eye (3) in
        // the frontal and near-frontal views, and the eyes are above the mouth.
        if (s.camera == "400002") CHECK(d.pixels[0].x() < d.pixels[3].x());
        CHECK(d.pixels[1].y() < d.pixels[5].y());
      }
    }
    INFO(folder << ": mean keypoint error " << sum / count << " px over " << count);
    REQUIRE(count > 0);
    CHECK(sum / count < bound.at(folder));
    CHECK(sum / count > 0.005);  // every tracker has some error
  }
}

TEST_CASE("a detector failure leaves frames missing for the DECA-like tracker only",
          "[synthetic]") {
  SynthConfig config = ConfigForSize("demo");
  config.scale = 0.125;
  config.num_sequences = 2;  // the second has the head turn away from its side camera
  const std::string out = TempDir("missing");
  GenerateDataset(config, out);
  const BenchmarkSpec definition = ReadBenchmarkJson(out + "/gt/benchmark.json");
  for (const std::string& folder : TrackerFolders()) {
    for (size_t s = 0; s < definition.sequences.size(); ++s) {
      int present = 0;
      for (const auto& e : fs::directory_iterator(out + "/pred/" + folder + "/" +
                                                  definition.sequences[s].id + "/meshes")) {
        present += e.is_regular_file();
      }
      INFO(folder << " " << definition.sequences[s].id);
      if (folder == "deca_like" && s == 1) {
        CHECK(present < config.num_frames);
        CHECK(present > config.num_frames / 2);
      } else {
        CHECK(present == config.num_frames);
      }
    }
  }
}

}  // namespace
}  // namespace ssme::synthetic
