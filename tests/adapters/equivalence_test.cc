// Adapter equivalence through the metrics: one predicted geometry, written in every
// adapter's native conventions, loaded through LoadMethod + OpenPrediction (the runner's path) and
// scored with ComputeSsme and ComputeCdSequence against one GT tree loaded by LoadGroundTruth.
//
// Two camera families, each with its own canonical form:
//   pinhole: perspective (canonical), perspective at 2x resolution with per-frame cameras (PLY),
//     mpt (metres, padded square crop, 512 resize), hrn (BFM-like space, f = 1015 on a 224 crop).
//     These are the same camera model: equal within 1e-3 px (SSME) and 1e-4 mm (CD).
//   orthographic: screen with y_flip none and depth smaller-is-closer (canonical), screen with
//     every other (y_flip, depth) pair, ortho_crop with prescale 1 and 0.25. Same tolerances.
// An orthographic prediction and a perspective one are different camera models (parallel rays
// vs rays through a centre): no tolerance relates them, so the families are not compared with
// each other (docs/adapters.md, "Equivalence of the adapters").
//
// The numbers are not 0 == 0: the prediction differs from the GT (other shape, other motion,
// other camera), and the test asserts SSME-bar and CD well above the tolerances.

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "adapters/test_util.h"
#include "core/error.h"
#include "metrics/chamfer.h"
#include "metrics/ssme.h"

namespace ssme {
namespace {

using test::WriteText;

constexpr int kW = 160, kH = 120, kF = 8, kGrid = 17;
const std::vector<std::string> kRegions = {"face", "eyes", "nose", "mouth"};

std::string Frame(int t) { return fmt::format("{:06d}", t); }

// The GT camera (KRT "cam0") and the prediction's own camera, both in GT pixels.
PinholeCamera GtCamera() {
  PinholeCamera c;
  c.fx = c.fy = 230;
  c.cx = 79.5;
  c.cy = 59.5;
  c.cam_from_world.translation = {0, 0, 450};
  return c;
}

PinholeCamera PredCamera() {
  PinholeCamera c;
  c.fx = c.fy = 226;
  c.cx = 80.25;
  c.cy = 58.75;
  c.cam_from_world.rotation =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, -0.2).normalized()).toRotationMatrix();
  c.cam_from_world.translation = {2, -1, 455};
  return c;
}

// Face-like relief on test::MakeFaceSurface's cap: a nose bump towards the camera (-z).
Eigen::Vector3d Relief(const Eigen::Vector3f& p) {
  const double x = p.x(), y = p.y();
  return {x, y, p.z() - 22 * std::exp(-(x * x + (y - 5) * (y - 5)) / (2 * 14.0 * 14.0))};
}

struct Scene {
  test::FaceSurface face = test::MakeFaceSurface(kGrid);
  std::string root;
  GtDataset gt;
  std::vector<std::vector<Eigen::Vector3d>> world;   // predicted X_t (mm), pinhole family
  std::vector<std::vector<Eigen::Vector3d>> screen;  // predicted (u, v, d), orthographic family
  std::string regions_json;

  Scene() {
    root = test::ScratchDir("equivalence");
    // Regions of the 10 mm grid (both topologies declare them, so every region gets a number).
    std::vector<std::vector<uint32_t>> ids(kRegions.size());
    for (uint32_t i = 0; i < face.vertices.size(); ++i) {
      const double x = face.vertices[i].x(), y = face.vertices[i].y();
      ids[0].push_back(i);
      if (y >= -45 && y <= -20 && std::abs(x) >= 10 && std::abs(x) <= 60) ids[1].push_back(i);
      if (x * x + (y - 5) * (y - 5) <= 22 * 22) ids[2].push_back(i);
      if (y >= 25 && y <= 50 && std::abs(x) <= 40) ids[3].push_back(i);
    }
    for (size_t r = 0; r < kRegions.size(); ++r) {
      std::string list;
      for (uint32_t i : ids[r]) list += (list.empty() ? "" : ", ") + std::to_string(i);
      regions_json += fmt::format("{}\"{}\": [{}]", r ? ", " : "", kRegions[r], list);
    }
    WriteGt();
    const PinholeCamera pc = PredCamera();
    // Weak-perspective screen map of the predicted camera frame: (u, v, d) = sigma Q X_c + b.
    const double sigma = pc.fx / 455;
    const Eigen::Matrix3d q =
        Eigen::AngleAxisd(0.04, Eigen::Vector3d(1, 0.4, 0).normalized()).toRotationMatrix();
    for (int t = 0; t < kF; ++t) {
      // Prediction: another expression (a smile-like lift, a flatter nose), scale and motion.
      const Eigen::Matrix3d rot =
          Eigen::AngleAxisd(0.025 * t, Eigen::Vector3d(0.1, 1, 0).normalized()).toRotationMatrix();
      std::vector<Eigen::Vector3d> x, s;
      for (const Eigen::Vector3f& v : face.vertices) {
        Eigen::Vector3d p = Relief(v);
        p.z() += 4 * std::exp(-(p.x() * p.x() + p.y() * p.y()) / 800.0);
        p.y() -= 0.6 * t * std::exp(-((p.y() - 40) * (p.y() - 40)) / 200.0) * std::abs(p.x()) / 40;
        const Eigen::Vector3d q_world =
            0.97 * (rot * p) + Eigen::Vector3d(1.8 * t, -0.7 * t, 2.0 * t);
        x.push_back(q_world);
        const Eigen::Vector3d x_c = pc.cam_from_world * q_world;
        s.push_back(sigma * (q * x_c) + Eigen::Vector3d(pc.cx, pc.cy, 0));
      }
      world.push_back(x);
      screen.push_back(s);
    }
  }

  std::string TopologyJson(const std::string& name) const {
    std::string kp;
    for (size_t k = 0; k < face.keypoints.size(); ++k) {
      kp += fmt::format("{}{{\"vertex\": {}}}", k ? ", " : "", face.keypoints[k]);
    }
    return fmt::format(
        "{{\"name\": \"{}\", \"num_vertices\": {}, \"regions\": {{{}}}, \"keypoints7\": [{}]}}",
        name, face.vertices.size(), regions_json, kp);
  }

  // GT tree (protocol 5): the relief face, rotating and translating, with a moving mouth.
  void WriteGt() {
    const std::string dir = root + "/gt";
    const PinholeCamera c = GtCamera();
    WriteText(dir + "/s1/KRT",
              fmt::format("cam0\n{} 0 {}\n0 {} {}\n0 0 1\n0 0 0 0 0\n"
                          "1 0 0 0\n0 1 0 0\n0 0 1 {}\n\n",
                          c.fx, c.cx, c.fy, c.cy, c.cam_from_world.translation.z()));
    std::string frames;
    for (int t = 0; t < kF; ++t) {
      const Eigen::Matrix3d rot =
          Eigen::AngleAxisd(0.03 * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
      std::vector<Eigen::Vector3f> g;
      for (const Eigen::Vector3f& v : face.vertices) {
        Eigen::Vector3d p = Relief(v);
        p.y() += 0.8 * t * std::exp(-((p.y() - 40) * (p.y() - 40)) / 150.0);
        g.push_back((rot * p + Eigen::Vector3d(2.0 * t, -1.0 * t, 3.0 * t)).cast<float>());
      }
      test::WriteObjText(fmt::format("{}/s1/tracked_mesh/E01/{}.obj", dir, Frame(t)), g,
                         face.triangles);
      frames += fmt::format("{}\"{}\"", t ? ", " : "", Frame(t));
    }
    WriteText(dir + "/topo.json", TopologyJson("gt_grid"));
    WriteText(dir + "/benchmark.json",
              fmt::format("{{\"name\": \"equivalence\", \"image_size\": [{}, {}], \"units\": "
                          "\"mm\", \"topology\": \"topo.json\", \"sequences\": [{{\"id\": \"seq\", "
                          "\"subject\": \"s1\", \"segment\": \"E01\", \"camera\": \"cam0\", "
                          "\"frames\": [{}]}}]}}",
                          kW, kH, frames));
    gt = LoadGroundTruth(dir);
  }

  std::string MethodDir(const std::string& name, const std::string& adapter,
                        const std::string& options) const {
    const std::string dir = root + "/pred/" + name;
    // "error": every sanity check must pass on every frame for the geometry to count as equal.
    WriteText(dir + "/method.json",
              fmt::format("{{\"name\": \"{}\", \"adapter\": \"{}\", \"topology\": \"topo.json\", "
                          "\"category\": \"single-image\", \"options\": {{{}{}\"sanity_check\": "
                          "\"error\"}}}}",
                          name, adapter, options, options.empty() ? "" : ", "));
    WriteText(dir + "/topo.json", TopologyJson("pred_grid"));
    return dir;
  }

  void WriteMeshes(const std::string& dir, const std::vector<std::vector<Eigen::Vector3d>>& frames,
                   bool ply = false) const {
    for (int t = 0; t < kF; ++t) {
      std::vector<Eigen::Vector3f> v;
      for (const auto& p : frames[t]) v.push_back(p.cast<float>());
      const std::string path =
          fmt::format("{}/seq/meshes/{}.{}", dir, Frame(t), ply ? "ply" : "obj");
      if (!ply) {
        test::WriteObjText(path, v, face.triangles);
        continue;
      }
      std::string text = fmt::format(
          "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n"
          "property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
          v.size(), face.triangles.size());
      for (const auto& p : v) text += fmt::format("{:.9g} {:.9g} {:.9g}\n", p.x(), p.y(), p.z());
      for (const auto& f : face.triangles) text += fmt::format("3 {} {} {}\n", f[0], f[1], f[2]);
      WriteText(path, text);
    }
  }

  static std::string CameraJson(const Eigen::Matrix3d& k, const Rigid3d& pose) {
    return fmt::format("{{\"K\": {}, \"R\": {}, \"t\": {}, \"dist\": [0, 0, 0, 0, 0]}}",
                       test::MatrixJson(k), test::MatrixJson(pose.rotation),
                       test::VectorJson(pose.translation));
  }

  // --- pinhole family ---
  std::string WritePerspective() const {
    const std::string dir = MethodDir("perspective", "perspective", "");
    WriteMeshes(dir, world);
    const PinholeCamera c = PredCamera();
    WriteText(dir + "/seq/cameras.json", fmt::format("{{\"image_size\": [{}, {}], \"camera\": {}}}",
                                                     kW, kH, CameraJson(c.K(), c.cam_from_world)));
    return dir;
  }

  // The same camera for an image twice the GT size: u_p = (u + 0.5) 2 - 0.5 (protocol 5).
  std::string WritePerspectiveDouble() const {
    const std::string dir = MethodDir("perspective_2x", "perspective", "");
    WriteMeshes(dir, world, /*ply=*/true);
    const PinholeCamera c = PredCamera();
    Eigen::Matrix3d k = c.K();
    k(0, 0) *= 2;
    k(1, 1) *= 2;
    k(0, 2) = (c.cx + 0.5) * 2 - 0.5;
    k(1, 2) = (c.cy + 0.5) * 2 - 0.5;
    std::string frames;
    for (int t = 0; t < kF; ++t) {
      frames +=
          fmt::format("{}\"{}\": {}", t ? ", " : "", Frame(t), CameraJson(k, c.cam_from_world));
    }
    WriteText(
        dir + "/seq/cameras.json",
        fmt::format("{{\"image_size\": [{}, {}], \"frames\": {{{}}}}}", 2 * kW, 2 * kH, frames));
    return dir;
  }

  // mpt: metres; square crop box x0 = -25 (25 px of padding), y0 = -30, size 190, resized to 512.
  std::string WriteMpt(const std::string& name = "mpt",
                       const std::string& options = "\"units_to_mm\": 1000") const {
    const std::string dir = MethodDir(name, "mpt", options);
    std::vector<std::vector<Eigen::Vector3d>> metres = world;
    for (auto& f : metres) {
      for (auto& v : f) v /= 1000;
    }
    WriteMeshes(dir, metres);
    const PinholeCamera c = PredCamera();
    const double x0 = -25, y0 = -30, size = 190;
    const Eigen::Matrix3d k = test::MptProcessedK(c.fx, c.fy, c.cx, c.cy, x0, y0, size);
    std::string frames;
    for (int t = 0; t < kF; ++t) {
      // numpy shapes of the checkpoints: K, R (1, 3, 3), t (1, 3).
      frames +=
          fmt::format("{}\"{}\": {{\"K\": [{}], \"R\": [{}], \"t\": [{}]}}", t ? ", " : "",
                      Frame(t), test::MatrixJson(k), test::MatrixJson(c.cam_from_world.rotation),
                      test::VectorJson(c.cam_from_world.translation / 1000));
    }
    WriteText(dir + "/seq/tracker.json",
              fmt::format("{{\"image_size\": [512, 512], \"crop\": {{\"x0\": {}, \"y0\": {}, "
                          "\"size\": {}}}, \"frames\": {{{}}}}}",
                          x0, y0, size, frames));
    return dir;
  }

  // hrn: BFM-like Y = R0 (lambda Rz^T X_c - t0) and tform = K_crop Rz^T K^-1, so that HRN's fixed
  // camera (f 1015, centre 112, distance 10) maps through inv(tform) to exactly PredCamera's image.
  std::string WriteHrn() const {
    const std::string dir = MethodDir("hrn", "hrn", "");
    const PinholeCamera c = PredCamera();
    const double f = 1015, center = 112, distance = 10, crop = 224, lambda = 10.0 / 455;
    Eigen::Matrix3d k_crop;
    k_crop << f, 0, center, 0, f, crop - 1 - center, 0, 0, 1;
    const Eigen::Matrix3d rz =
        Eigen::AngleAxisd(-0.07, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d tform = k_crop * rz.transpose() * c.K().inverse();
    std::vector<std::vector<Eigen::Vector3d>> bfm = world;
    for (auto& frame : bfm) {
      for (auto& v : frame) {
        v = Eigen::Vector3d(1, -1, -1).asDiagonal() *
            (lambda * rz.transpose() * (c.cam_from_world * v) - Eigen::Vector3d(0, 0, distance));
      }
    }
    WriteMeshes(dir, bfm);
    std::string frames;
    for (int t = 0; t < kF; ++t) {
      frames += fmt::format("{}\"{}\": {{\"tform\": {}}}", t ? ", " : "", Frame(t),
                            test::MatrixJson(tform));
    }
    WriteText(dir + "/seq/hrn_cams.json",
              fmt::format("{{\"focal\": {}, \"center\": {}, \"camera_distance\": {}, "
                          "\"crop_size\": {}, \"frames\": {{{}}}}}",
                          f, center, distance, crop, frames));
    return dir;
  }

  // --- orthographic family ---
  // screen: file y = y_img | H - y_img | H - 1 - y_img, z = d (smaller-is-closer) or -d.
  std::string WriteScreen(const std::string& name, const std::string& flip, bool larger_is_closer,
                          const std::string& written_flip = "", bool written_larger = false,
                          bool use_written = false) const {
    const std::string file_flip = use_written ? written_flip : flip;
    const bool file_larger = use_written ? written_larger : larger_is_closer;
    const std::string dir =
        MethodDir(name, "screen",
                  fmt::format("\"y_flip\": \"{}\", \"depth\": \"{}\"", flip,
                              larger_is_closer ? "larger-is-closer" : "smaller-is-closer"));
    std::vector<std::vector<Eigen::Vector3d>> frames(kF);
    for (int t = 0; t < kF; ++t) {
      for (const Eigen::Vector3d& s : screen[t]) {
        double y = s.y();
        if (file_flip == "H") y = kH - s.y();
        if (file_flip == "H-1") y = kH - 1 - s.y();
        frames[t].emplace_back(s.x(), y, file_larger ? -s.z() : s.z());
      }
    }
    WriteMeshes(dir, frames);
    return dir;
  }

  // ortho_crop: tform maps (pre-scaled) original pixels to 224 crop pixels (upsampling by 2.2 /
  // prescale, rotated by 0.1 rad, face centre to the crop centre). FLAME-like X inverts protocol
  // 5's projection per vertex; its depth scale keeps X a proper similarity of (u, v, d).
  static Eigen::Matrix3d CropTform(double prescale) {
    const double mu = 2.2 / prescale;
    Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
    t.topLeftCorner<2, 2>() = mu * Eigen::Rotation2Dd(0.1).toRotationMatrix();
    t.topRightCorner<2, 1>() =
        Eigen::Vector2d(112, 112) - t.topLeftCorner<2, 2>() * Eigen::Vector2d(80, 60) * prescale;
    return t;
  }

  std::string WriteOrthoCrop(const std::string& name, double prescale, bool write_prescale = true,
                             const Eigen::Matrix3d* written_tform = nullptr) const {
    const std::string dir =
        MethodDir(name, "ortho_crop",
                  write_prescale && prescale != 1 ? fmt::format("\"prescale\": {}", prescale) : "");
    const Eigen::Matrix3d tform = CropTform(prescale);
    const double s = 7.5, tx = 0.012, ty = -0.018, crop = 224, k = crop / 2;
    const double mu = std::sqrt(tform.topLeftCorner<2, 2>().determinant());
    const double lambda = prescale * mu / k;
    std::vector<std::vector<Eigen::Vector3d>> flame(kF);
    for (int t = 0; t < kF; ++t) {
      for (const Eigen::Vector3d& sc : screen[t]) {
        // Pre-scaled pixel p' = (u + 0.5) prescale - 0.5 (protocol 5.10), crop c = tform p'.
        const Eigen::Vector3d c = tform * Eigen::Vector3d((sc.x() + 0.5) * prescale - 0.5,
                                                          (sc.y() + 0.5) * prescale - 0.5, 1);
        const double x_ndc = c.x() / k - 1, y_ndc = c.y() / k - 1;
        flame[t].emplace_back(x_ndc / s - tx, -y_ndc / s - ty, -(lambda * sc.z()) / s);
      }
    }
    WriteMeshes(dir, flame);
    std::string frames;
    for (int t = 0; t < kF; ++t) {
      frames += fmt::format("{}\"{}\": {{\"cam\": [{}, {}, {}], \"tform\": {}, \"crop_size\": {}}}",
                            t ? ", " : "", Frame(t), s, tx, ty,
                            test::MatrixJson(written_tform ? *written_tform : tform), crop);
    }
    WriteText(dir + "/seq/cams.json", fmt::format("{{\"frames\": {{{}}}}}", frames));
    return dir;
  }
};

struct Scores {
  SsmeSequenceResult ssme;
  CdSequenceResult cd;
  std::vector<std::string> warnings;
};

// The runner's path (benchmark/runner.cc EvaluatePair): LoadMethod, OpenPrediction, ComputeSsme
// with the GT's region masks, ComputeCdSequence on every frame.
Scores Score(const Scene& scene, const std::string& dir,
             CdAlignment alignment = CdAlignment::kSimilarity, bool strict = true) {
  const std::vector<MethodEntry> entries = LoadMethod(dir);
  REQUIRE(entries.size() == 1);
  const PredictionSequence pred = OpenPrediction(entries[0], scene.gt, 0, strict);
  Scores scores;
  scores.warnings = pred.warnings;
  const GtSequence& seq = scene.gt.sequences[0];
  SsmeInput input;
  input.gt = seq.source.get();
  input.pred = pred.source.get();
  input.width = kW;
  input.height = kH;
  input.gt_vertex_regions = scene.gt.topology.VertexRegionMasks();
  for (const std::string& name : kRegions) {
    input.regions.push_back({name, entries[0].topology.HasRegion(name)});
  }
  SsmeOptions options;
  options.num_windows = kF - 1;
  scores.ssme = ComputeSsme(input, options);
  CdInput cd;
  cd.gt = seq.source.get();
  cd.pred = pred.source.get();
  cd.gt_topology = &scene.gt.topology;
  cd.pred_topology = &entries[0].topology;
  cd.regions = kRegions;
  CdOptions cd_options;
  cd_options.alignment = alignment;
  scores.cd = ComputeCdSequence(cd, cd_options);
  return scores;
}

struct Differences {
  double ssme = 0, cd = 0, coverage = 0;
};

// Max over regions (and h) of |a - b| for SSME-bar, SSME_h, CD mean, coverage; every value of
// `a` must be defined wherever `b`'s is.
Differences Compare(const Scores& a, const Scores& b) {
  Differences d;
  REQUIRE(a.ssme.regions.size() == b.ssme.regions.size());
  for (size_t r = 0; r < a.ssme.regions.size(); ++r) {
    const SsmeRegionResult &x = a.ssme.regions[r], &y = b.ssme.regions[r];
    INFO("region " << x.name);
    REQUIRE(x.ssme.has_value() == y.ssme.has_value());
    if (x.ssme) d.ssme = std::max(d.ssme, std::abs(*x.ssme - *y.ssme));
    REQUIRE(x.ssme_h.size() == y.ssme_h.size());
    for (size_t h = 0; h < x.ssme_h.size(); ++h) {
      REQUIRE(x.ssme_h[h].has_value() == y.ssme_h[h].has_value());
      if (x.ssme_h[h]) d.ssme = std::max(d.ssme, std::abs(*x.ssme_h[h] - *y.ssme_h[h]));
    }
    d.coverage = std::max(d.coverage, std::abs(x.coverage - y.coverage));
    const CdRegionResult &cx = a.cd.regions[r], &cy = b.cd.regions[r];
    REQUIRE(cx.cd.has_value() == cy.cd.has_value());
    if (cx.cd) d.cd = std::max(d.cd, std::abs(cx.cd->mean - cy.cd->mean));
  }
  return d;
}

// The canonical numbers must be non-trivial: every region defined, SSME and CD clearly above the
// tolerances (so that equality is not 0 == 0), coverage high.
void CheckNonTrivial(const Scores& s) {
  for (size_t r = 0; r < kRegions.size(); ++r) {
    INFO("region " << kRegions[r]);
    REQUIRE(s.ssme.regions[r].ssme.has_value());
    CHECK(*s.ssme.regions[r].ssme > 0.05);
    CHECK(s.ssme.regions[r].windows_used == kF - 1);
    CHECK(s.ssme.regions[r].coverage > 0.75);
    CHECK(s.ssme.regions[r].gt_pixels > 20 * kF);
    REQUIRE(s.cd.regions[r].cd.has_value());
    CHECK(s.cd.regions[r].cd->mean > 0.05);
  }
  CHECK(s.cd.frames.size() == static_cast<size_t>(kF));
}

void Report(const std::string& label, const Scores& s, const Differences& d) {
  fmt::print(
      "{:<34} SSME-bar face {:.6f} px  CD face {:.6f} mm  |dSSME| {:.2e}  |dCD| {:.2e}  "
      "|dcov| {:.2e}\n",
      label, *s.ssme.regions[0].ssme, s.cd.regions[0].cd->mean, d.ssme, d.cd, d.coverage);
}

// Each (label, method folder) scores like `canonical`: SSME and coverage within 1e-3 (px; a
// silhouette pixel may flip with rounding, none expected), similarity CD within 1e-4 mm (GT
// units), and without sanity warnings.
void CheckEquivalent(const Scene& scene, const Scores& canonical,
                     const std::vector<std::pair<std::string, std::string>>& methods) {
  for (const auto& [label, dir] : methods) {
    INFO(label);
    const Scores s = Score(scene, dir);
    CHECK(s.warnings.empty());
    const Differences d = Compare(s, canonical);
    Report(label, s, d);
    CHECK(d.ssme < 1e-3);
    CHECK(d.cd < 1e-4);
    CHECK(d.coverage < 1e-3);
  }
}

TEST_CASE("Equivalence through the metrics: pinhole family (perspective, 2x, mpt, hrn)") {
  const Scene scene;
  const Scores canonical = Score(scene, scene.WritePerspective());
  CheckNonTrivial(canonical);
  CHECK(canonical.warnings.empty());
  Report("perspective (canonical)", canonical, {});
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"perspective 2x image, PLY", scene.WritePerspectiveDouble()},
      {"mpt (m, crop + pad + 512)", scene.WriteMpt()},
      {"hrn (f 1015, 224 crop)", scene.WriteHrn()}};
  CheckEquivalent(scene, canonical, methods);
  // Rigid CD needs millimetres: mpt with units_to_mm = 1000 equals the mm canonical.
  const Scores rigid = Score(scene, scene.WritePerspective(), CdAlignment::kRigid);
  const Scores mpt_rigid = Score(scene, scene.WriteMpt(), CdAlignment::kRigid);
  const Differences d = Compare(mpt_rigid, rigid);
  Report("mpt rigid CD vs perspective rigid", mpt_rigid, d);
  CHECK(d.cd < 1e-4);
  // The prediction is 0.97 times the GT's size: rigid CD is larger than similarity CD.
  CHECK(rigid.cd.regions[0].cd->mean > canonical.cd.regions[0].cd->mean + 0.1);
}

TEST_CASE("Equivalence through the metrics: orthographic family (screen flips/depth, ortho_crop)") {
  const Scene scene;
  const Scores canonical = Score(scene, scene.WriteScreen("screen_none_small", "none", false));
  CheckNonTrivial(canonical);
  Report("screen none smaller (canonical)", canonical, {});
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"screen none larger-is-closer", scene.WriteScreen("s_none_l", "none", true)},
      {"screen H larger (3DDFA-V2)", scene.WriteScreen("s_h_l", "H", true)},
      {"screen H smaller", scene.WriteScreen("s_h_s", "H", false)},
      {"screen H-1 larger (PRNet)", scene.WriteScreen("s_h1_l", "H-1", true)},
      {"screen H-1 smaller", scene.WriteScreen("s_h1_s", "H-1", false)},
      {"ortho_crop prescale 1 (DECA)", scene.WriteOrthoCrop("oc1", 1)},
      {"ortho_crop prescale 0.25 (EMOCA)", scene.WriteOrthoCrop("oc4", 0.25)}};
  CheckEquivalent(scene, canonical, methods);
}

// Convention mistakes that load without an error (docs/adapters.md, "Sanity checks"): what they do
// to the metrics, so that "undetectable" is a measured statement.
TEST_CASE("Undetectable convention mistakes, measured through the metrics") {
  const Scene scene;
  // y_flip "H" for a file written with H - 1 - y (PRNet exported as 3DDFA-V2): a 1 px shift of
  // the whole face in every frame. The similarity CD removes the shift exactly; SSME changes by a
  // second-order amount (the flow is sampled 1 px away on the same surface).
  {
    const Scores right = Score(scene, scene.WriteScreen("h1_right", "H-1", true));
    const Scores wrong =
        Score(scene, scene.WriteScreen("h1_as_h", "H", true, "H-1", true, /*use_written=*/true));
    CHECK(wrong.warnings.empty());
    const Differences d = Compare(wrong, right);
    Report("y_flip H for an H-1 file", wrong, d);
    CHECK(d.cd < 1e-4);
    CHECK(d.ssme > 0);    // the pixels do move ...
    CHECK(d.ssme < 0.1);  // ... but far less than the face's SSME: not detectable from the data
  }
  // Wrong depth sign on the screen adapter. The face is a height field over the image, so each
  // orthographic ray meets it once whatever the sign: SSME is unchanged. The CD vertex set is the
  // face mirrored in depth, which no proper similarity can undo: the CD refuses the reflected
  // keypoints (an InputError naming the frame; were they nearly coplanar, the CD would grow).
  {
    const Scores right = Score(scene, scene.WriteScreen("depth_right", "none", true));
    const std::string wrong_dir =
        scene.WriteScreen("depth_wrong", "none", true, "none", false, /*use_written=*/true);
    const std::vector<MethodEntry> entries = LoadMethod(wrong_dir);
    const PredictionSequence pred = OpenPrediction(entries[0], scene.gt, 0, true);
    SsmeInput input;
    input.gt = scene.gt.sequences[0].source.get();
    input.pred = pred.source.get();
    input.width = kW;
    input.height = kH;
    input.gt_vertex_regions = scene.gt.topology.VertexRegionMasks();
    for (const std::string& name : kRegions) input.regions.push_back({name, true});
    SsmeOptions options;
    options.num_windows = kF - 1;
    const SsmeSequenceResult ssme = ComputeSsme(input, options);
    double worst = 0;
    for (size_t r = 0; r < kRegions.size(); ++r) {
      REQUIRE(ssme.regions[r].ssme);
      worst = std::max(worst, std::abs(*ssme.regions[r].ssme - *right.ssme.regions[r].ssme));
    }
    fmt::print("wrong depth sign: |dSSME| {:.2e}\n", worst);
    CHECK(worst < 1e-3);
    CdInput cd;
    cd.gt = input.gt;
    cd.pred = input.pred;
    cd.gt_topology = &scene.gt.topology;
    cd.pred_topology = &entries[0].topology;
    cd.regions = kRegions;
    // The face's keypoints are not coplanar (nose tip): the mirrored set is refused.
    CHECK_THROWS_WITH(ComputeCdSequence(cd, CdOptions{}),
                      Catch::Contains("frame 000000") && Catch::Contains("reflection"));
  }
  // mpt without units_to_mm (metres): K/R/t and the mesh scale together, so projections, SSME and
  // the similarity CD are unchanged; only the rigid CD (which needs mm) sees it.
  {
    const Scores mm = Score(scene, scene.WriteMpt("mpt_mm"));
    const Scores metres = Score(scene, scene.WriteMpt("mpt_m", ""));
    const Differences d = Compare(metres, mm);
    Report("mpt without units_to_mm", metres, d);
    CHECK(d.ssme < 1e-3);
    CHECK(d.cd < 1e-4);
    const Scores rigid_mm = Score(scene, scene.WriteMpt("mpt_mm"), CdAlignment::kRigid);
    const Scores rigid_m = Score(scene, scene.WriteMpt("mpt_m", ""), CdAlignment::kRigid);
    // A face 1000x too small, rigidly placed: the CD is about the GT face's extent.
    CHECK(rigid_m.cd.regions[0].cd->mean > 10 * rigid_mm.cd.regions[0].cd->mean);
  }
}

// Detectable mistakes in the default "warn" mode: the run goes on, the warning names the file,
// the frame and the likely convention, and the metrics show the damage.
TEST_CASE("Warned convention mistakes: numbers still computed, and visibly wrong") {
  const Scene scene;
  const auto warn = [](const std::string& dir) {
    const std::string path = dir + "/method.json";
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string from = "\"sanity_check\": \"error\"";
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), "\"sanity_check\": \"warn\"");
    WriteText(path, text);
    return dir;
  };
  const Scores right = Score(scene, scene.WriteScreen("flip_right", "H", true));
  // A 3DDFA-V2 file (H - y) read with y_flip "none": upside down.
  const Scores flipped = Score(
      scene, warn(scene.WriteScreen("flip_wrong", "none", true, "H", true, /*use_written=*/true)),
      CdAlignment::kNone, /*strict=*/false);
  REQUIRE(flipped.warnings.size() == 1);
  CHECK_THAT(flipped.warnings[0], Catch::Contains("000000.obj") &&
                                      Catch::Contains("frame 000000") &&
                                      Catch::Contains("upside down") && Catch::Contains("y_flip"));
  REQUIRE(right.ssme.regions[0].ssme);
  // The face region's coverage drops (the mirrored face overlaps the GT's only partly) and where
  // it is still evaluated the flows are mirrored in v.
  const SsmeRegionResult& face = flipped.ssme.regions[0];
  fmt::print("y_flip none for an H file: face coverage {:.3f} (right {:.3f}), SSME-bar {}\n",
             face.coverage, right.ssme.regions[0].coverage,
             face.ssme ? fmt::format("{:.3f} px", *face.ssme) : "null (" + face.null_reason + ")");
  CHECK(face.coverage < right.ssme.regions[0].coverage - 0.05);
  if (face.ssme) CHECK(*face.ssme > 2 * *right.ssme.regions[0].ssme);
  // Metres in a millimetre perspective setup: the face collapses onto the principal point, so no
  // region keeps the coverage SSME needs (protocol 2.8): every SSME is null with the reason.
  const std::string metres = warn(scene.WritePerspective());
  for (int t = 0; t < kF; ++t) {
    std::vector<Eigen::Vector3f> v;
    for (const auto& p : scene.world[t]) v.push_back((p / 1000).cast<float>());
    test::WriteObjText(fmt::format("{}/seq/meshes/{}.obj", metres, Frame(t)), v,
                       scene.face.triangles);
  }
  const Scores collapsed = Score(scene, metres, CdAlignment::kSimilarity, /*strict=*/false);
  REQUIRE(collapsed.warnings.size() == 1);
  CHECK_THAT(collapsed.warnings[0],
             Catch::Contains("frame 000000") && Catch::Contains("wrong units"));
  for (const SsmeRegionResult& region : collapsed.ssme.regions) {
    INFO(region.name);
    CHECK_FALSE(region.ssme.has_value());
    CHECK_THAT(region.null_reason, Catch::Contains("coverage"));
    CHECK(region.coverage < 0.05);
  }
  // The similarity CD is scale-free and still sees the same shape (units only matter for rigid).
  CHECK(std::abs(collapsed.cd.regions[0].cd->mean - right.cd.regions[0].cd->mean) < 1e-3);
}

}  // namespace
}  // namespace ssme
