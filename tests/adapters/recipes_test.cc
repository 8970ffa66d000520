// The export recipes of docs/adapters.md against the transforms of the upstream code they undo.
// Each case writes out, in C++, the upstream crop / resize / restore steps quoted in
// docs/adapters.md (EMOCA's ImageTestDataset, PRNet's demo.py and api.py, SADRNet's prepare.py,
// skimage's SimilarityTransform and rescale), runs a synthetic face through them as the method
// would see it, applies the recipe to what the method returns, writes the files the recipe writes
// and loads them through LoadMethod + OpenPrediction. The face must come back where the
// original-image projection puts it, and the CD vertex set must be an isotropic copy of the face.

#include <Eigen/SVD>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <optional>

#include "adapters/prediction.h"
#include "adapters/prediction_fixture.h"
#include "core/error.h"
#include "metrics/chamfer.h"

namespace ssme {
namespace {

using test::FrameName;

constexpr int kW = 1334, kH = 2048;  // Multiface frame: 1334 px wide, 2048 px high
constexpr int kNumFrames = 3;

// skimage.transform.estimate_transform('similarity', src, dst).params: `_umeyama(src, dst, True)`
// (skimage/transform/_geometric.py), step by step. numpy's svd returns (U, S, Vh) with
// A = U diag(S) Vh, which skimage calls V.
Eigen::Matrix3d EstimateSimilarity(const std::vector<Eigen::Vector2d>& src,
                                   const std::vector<Eigen::Vector2d>& dst) {
  const double num = static_cast<double>(src.size());
  Eigen::Vector2d src_mean = Eigen::Vector2d::Zero(), dst_mean = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    src_mean += src[i] / num;
    dst_mean += dst[i] / num;
  }
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();  // A = dst_demean.T @ src_demean / num
  double src_var = 0;                           // src_demean.var(axis=0).sum()
  for (size_t i = 0; i < src.size(); ++i) {
    a += (dst[i] - dst_mean) * (src[i] - src_mean).transpose() / num;
    src_var += (src[i] - src_mean).squaredNorm() / num;
  }
  Eigen::Vector2d d(1, 1);
  if (a.determinant() < 0) d(1) = -1;
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix2d u = svd.matrixU(), vh = svd.matrixV().transpose();
  const Eigen::Vector2d s = svd.singularValues();
  const double tol = s.maxCoeff() * 2 * std::numeric_limits<double>::epsilon();  // matrix_rank
  const int rank = (s.array() > tol).count();
  REQUIRE(rank > 0);
  Eigen::Matrix2d r;
  if (rank == 1) {
    if (u.determinant() * vh.determinant() > 0) {
      r = u * vh;
    } else {
      r = u * Eigen::Vector2d(1, -1).asDiagonal() * vh;
    }
  } else {
    r = u * d.asDiagonal() * vh;
  }
  const double scale = 1.0 / src_var * s.dot(d);
  Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
  t.topRightCorner<2, 1>() = dst_mean - scale * (r * src_mean);
  t.topLeftCorner<2, 2>() = scale * r;
  return t;
}

// skimage.transform.rescale(image, f): output size np.round(f * size) (half to even), then
// resize's pixel-centre mapping, input coordinate = (output + 0.5) * in / out - 0.5. These are
// the output sizes and the map from an input pixel to the output grid.
struct Rescale {
  int out_w, out_h;
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const {
    return {(p.x() + 0.5) * out_w / kW - 0.5, (p.y() + 0.5) * out_h / kH - 0.5};
  }
};
Rescale SkimageRescale(double f) {
  return {static_cast<int>(std::nearbyint(f * kW)), static_cast<int>(std::nearbyint(f * kH))};
}

// The GT sequence and the truth: frame t's vertex i at (u, v) in the original image (the GT
// camera's projection) with depth d (pixels, away from the camera, fx (z_c - z_0) / z_0), every
// number a multiple of 1/256 so that float storage of a correct export is exact.
struct Scene {
  test::FaceSurface face = test::MakeFaceSurface(21);
  GtDataset gt;
  std::vector<std::vector<Eigen::Vector3d>> truth;  // (u, v, d) per frame
  std::string root;

  explicit Scene(const std::string& name) {
    root = test::ScratchDir(name);
    gt.dir = root + "/gt";
    gt.definition.name = "recipes";
    gt.definition.width = kW;
    gt.definition.height = kH;
    gt.topology = test::MakeTopology(face);
    GtSequence seq;
    seq.definition.id = "seq";
    PinholeCamera& c = seq.camera;
    c.fx = c.fy = 6000;
    c.cx = 667;
    c.cy = 1024;
    const double z0 = 1500;
    std::vector<std::optional<MeshFrame>> gt_frames;
    for (int t = 0; t < kNumFrames; ++t) {
      seq.definition.frames.push_back(FrameName(t));
      c.cam_from_world.rotation =
          Eigen::AngleAxisd(0.04 * t, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
      c.cam_from_world.translation = {-30.0 + 12 * t, 40.0 - 9 * t, z0};
      MeshFrame g{face.vertices, c};
      std::vector<Eigen::Vector3d> frame;
      for (const Eigen::Vector3f& x : face.vertices) {
        const Eigen::Vector3d x_c = c.cam_from_world * x.cast<double>();
        const Eigen::Vector3d s(c.fx * x_c.x() / x_c.z() + c.cx, c.fy * x_c.y() / x_c.z() + c.cy,
                                c.fx * (x_c.z() - z0) / z0);
        frame.push_back((s * 256).array().round() / 256);
      }
      truth.push_back(frame);
      gt_frames.push_back(g);
    }
    seq.source =
        std::make_shared<InMemoryFrameSource>(face.triangles, gt_frames, seq.definition.frames);
    gt.definition.sequences.push_back(seq.definition);
    gt.sequences.push_back(seq);
  }

  // <root>/pred/<name> with method.json (sanity checks as errors unless `options` says otherwise)
  // and the prediction topology.
  std::string MethodDir(const std::string& name, const std::string& adapter,
                        const std::string& options) const {
    const std::string dir = root + "/pred/" + name;
    std::string all = options;
    if (options.find("sanity_check") == std::string::npos) {
      all = (options.empty() ? "" : options + ", ") + "\"sanity_check\": \"error\"";
    }
    test::WriteText(
        dir + "/method.json",
        fmt::format("{{\"name\": \"{}\", \"adapter\": \"{}\", \"topology\": "
                    "\"topo.json\", \"category\": \"single-image\", \"options\": {{{}}}}}",
                    name, adapter, all));
    test::WriteText(dir + "/topo.json",
                    test::TopologyJson("pred", face.vertices.size(), face.keypoints));
    return dir;
  }

  void WriteMesh(const std::string& dir, int t, const std::vector<Eigen::Vector3d>& v) const {
    std::vector<Eigen::Vector3f> f;
    for (const Eigen::Vector3d& x : v) f.push_back(x.cast<float>());
    test::WriteObjText(dir + "/seq/meshes/" + FrameName(t) + ".obj", f, face.triangles);
  }

  std::vector<MeshFrame> Load(const std::string& dir) const {
    const PredictionSequence p = OpenPrediction(LoadMethod(dir).front(), gt, 0);
    REQUIRE(p.missing_frames.empty());
    std::vector<MeshFrame> frames;
    for (int t = 0; t < kNumFrames; ++t) frames.push_back(p.source->LoadFrame(t));
    return frames;
  }

  // Largest distance between the loaded frames' projections and the truth (u, v), in pixels.
  double MaxPixelError(const std::vector<MeshFrame>& frames) const {
    double worst = 0;
    for (int t = 0; t < kNumFrames; ++t) {
      for (size_t i = 0; i < truth[t].size(); ++i) {
        Eigen::Vector2d p;
        REQUIRE(ProjectView(frames[t].camera,
                            ToView(frames[t].camera, frames[t].vertices[i].cast<double>()), &p));
        worst = std::max(worst, (p - truth[t][i].head<2>()).norm());
      }
    }
    return worst;
  }

  // Fraction of frame t's vertices projecting inside [-0.5, W - 0.5] x [-0.5, H - 0.5].
  static double InsideFraction(const MeshFrame& frame) {
    size_t inside = 0;
    for (const Eigen::Vector3f& v : frame.vertices) {
      Eigen::Vector2d p;
      ProjectView(frame.camera, ToView(frame.camera, v.cast<double>()), &p);
      inside += p.x() >= -0.5 && p.x() <= kW - 0.5 && p.y() >= -0.5 && p.y() <= kH - 0.5;
    }
    return static_cast<double>(inside) / frame.vertices.size();
  }

  // Per-axis least-squares scale of the CD vertex set against the truth (u, v, d) of frame t.
  Eigen::Vector3d AxisScales(const MeshFrame& frame, int t) const {
    const size_t n = truth[t].size();
    Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_b = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      mean_a += frame.vertices[i].cast<double>() / n;
      mean_b += truth[t][i] / n;
    }
    Eigen::Vector3d cov = Eigen::Vector3d::Zero(), var = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d a = frame.vertices[i].cast<double>() - mean_a, b = truth[t][i] - mean_b;
      cov += a.cwiseProduct(b);
      var += b.cwiseProduct(b);
    }
    return cov.cwiseQuotient(var);
  }

  // The similarity CD of the loaded method against the GT (the runner's ComputeCdSequence, every
  // frame): its face mean, mm.
  double FaceCd(const std::string& dir) const {
    const std::vector<MethodEntry> entries = LoadMethod(dir);
    const PredictionSequence p = OpenPrediction(entries.front(), gt, 0);
    CdInput input;
    input.gt = gt.sequences[0].source.get();
    input.pred = p.source.get();
    input.gt_topology = &gt.topology;
    input.pred_topology = &entries.front().topology;
    input.regions = {"face"};
    const CdSequenceResult cd = ComputeCdSequence(input, CdOptions{});
    REQUIRE(cd.regions.front().cd);
    return cd.regions.front().cd->mean;
  }

  // The face written straight from the truth as a screen file, (u, v, z = -d): what a method
  // working on the uncropped image would dump, the reference for the CD of the recipes.
  std::string WriteTruth(const std::string& name) const {
    const std::string dir =
        MethodDir(name, "screen", R"("y_flip": "none", "depth": "larger-is-closer")");
    for (int t = 0; t < kNumFrames; ++t) {
      std::vector<Eigen::Vector3d> v;
      for (const Eigen::Vector3d& s : truth[t]) v.emplace_back(s.x(), s.y(), -s.z());
      WriteMesh(dir, t, v);
    }
    return dir;
  }
};

// ---- EMOCA (radekd91/emoca gdl/datasets/ImageTestDataset.py, TestData.__getitem__) ----

// The crop tform of the image EMOCA reads, from the pixels of its 68 FAN landmarks (here: every
// vertex of the face): FAN.run's box [min x, min y, max x, max y] of type 'kpt68',
// bbox2point(type='kpt68'), size = int(old_size * 1.25) (list branch, max_detection set), the
// three box corners onto [0, 223], estimate_transform('similarity').
Eigen::Matrix3d EmocaTform(const std::vector<Eigen::Vector2d>& landmarks) {
  double left = 1e300, right = -1e300, top = 1e300, bottom = -1e300;
  for (const Eigen::Vector2d& p : landmarks) {
    left = std::min(left, p.x());
    right = std::max(right, p.x());
    top = std::min(top, p.y());
    bottom = std::max(bottom, p.y());
  }
  const double old_size = (right - left + bottom - top) / 2 * 1.1;
  const double cx = right - (right - left) / 2.0, cy = bottom - (bottom - top) / 2.0;
  const double size = std::trunc(old_size * 1.25);
  const std::vector<Eigen::Vector2d> src = {{cx - size / 2, cy - size / 2},
                                            {cx - size / 2, cy + size / 2},
                                            {cx + size / 2, cy - size / 2}};
  const Eigen::Matrix3d tform = EstimateSimilarity(src, {{0, 0}, {0, 223}, {223, 0}});
  // A similarity without rotation, scale 223 / size.
  CHECK(tform(0, 0) == Approx(223 / size).epsilon(1e-12));
  CHECK(std::abs(tform(0, 1)) < 1e-12);
  return tform;
}

struct EmocaOutput {
  std::vector<Eigen::Matrix3d> tform;               // batch['tform'][j]: skimage tform.params
  std::vector<Eigen::Vector3d> cam;                 // vals['cam'][j]
  std::vector<std::vector<Eigen::Vector3d>> verts;  // vals['verts'][j], FLAME space
};

// A perfect EMOCA: for the image it reads (original pixels scaled by `resize`), FLAME vertices and
// cam whose DECA projection (x_ndc = s (X + tx), y_ndc = -s (Y + ty): batch_orth_proj, then the
// y flip of decode) puts vertex i on the crop pixel c = (ndc + 1) 112 of its image pixel.
EmocaOutput RunEmoca(const Scene& scene, const std::optional<Rescale>& resize) {
  EmocaOutput out;
  for (int t = 0; t < kNumFrames; ++t) {
    std::vector<Eigen::Vector2d> seen;
    for (const Eigen::Vector3d& s : scene.truth[t]) {
      seen.push_back(resize ? resize->Apply(s.head<2>()) : Eigen::Vector2d(s.head<2>()));
    }
    const Eigen::Matrix3d tform = EmocaTform(seen);
    const double s = 9.5 - 0.3 * t, tx = 0.004 * t, ty = -0.01 + 0.002 * t;
    const double mu = tform(0, 0) * (resize ? double(resize->out_h) / kH : 1);  // crop px / px
    std::vector<Eigen::Vector3d> flame;
    for (size_t i = 0; i < seen.size(); ++i) {
      const Eigen::Vector3d c = tform * Eigen::Vector3d(seen[i].x(), seen[i].y(), 1);
      const double depth_ndc = mu * scene.truth[t][i].z() / 112;  // = -s Z
      flame.emplace_back((c.x() / 112 - 1) / s - tx, -(c.y() / 112 - 1) / s - ty, -depth_ndc / s);
    }
    out.tform.push_back(tform);
    out.cam.emplace_back(s, tx, ty);
    out.verts.push_back(flame);
  }
  return out;
}

// The recipe's dump: meshes/<frame>.obj from vals['verts'][j], cams.json with cam, tform (times
// `compose`, the resize composed into it) and crop_size 224.
std::string WriteEmoca(const Scene& scene, const std::string& name, const EmocaOutput& out,
                       const Eigen::Matrix3d& compose, const std::string& options) {
  const std::string dir = scene.MethodDir(name, "ortho_crop", options);
  std::string frames;
  for (int t = 0; t < kNumFrames; ++t) {
    scene.WriteMesh(dir, t, out.verts[t]);
    frames += fmt::format("{}\"{}\": {{\"cam\": {}, \"tform\": {}, \"crop_size\": 224}}",
                          t ? ", " : "", FrameName(t), test::VectorJson(out.cam[t]),
                          test::MatrixJson(out.tform[t] * compose));
  }
  test::WriteText(dir + "/seq/cams.json", fmt::format("{{\"frames\": {{{}}}}}", frames));
  return dir;
}

// The resize composed into the tform for EMOCA runs with scaling_factor f (docs/adapters.md):
// original pixel -> pixel of the image rescaled by skimage.
Eigen::Matrix3d ResizeMatrix(const Rescale& r) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a(0, 0) = double(r.out_w) / kW;
  a(1, 1) = double(r.out_h) / kH;
  a(0, 2) = 0.5 * r.out_w / kW - 0.5;
  a(1, 2) = 0.5 * r.out_h / kH - 0.5;
  return a;
}

TEST_CASE("EMOCA recipe: current EMOCA crops the full-size image, tform dumped as is") {
  const Scene scene("emoca");
  const EmocaOutput out = RunEmoca(scene, std::nullopt);  // scaling_factor 1.0 (the default)
  const auto frames = scene.Load(WriteEmoca(scene, "emoca", out, Eigen::Matrix3d::Identity(), ""));
  const double error = scene.MaxPixelError(frames);
  INFO("max pixel error " << error);
  CHECK(error < 1e-3);  // float storage of the FLAME vertices
  for (int t = 0; t < kNumFrames; ++t) {
    bool reflected = true;
    std::vector<Eigen::Vector3f> truth;
    for (const Eigen::Vector3d& s : scene.truth[t]) truth.push_back(s.cast<float>());
    const double residual = test::SimilarityResidual(frames[t].vertices, truth, &reflected);
    CHECK(!reflected);
    CHECK(residual < 1e-3);  // the CD vertex set is a similarity of the face (pixels)
  }

  SECTION("composing a 0.25 resize into it (for EMOCA runs that rescaled) throws the face out") {
    const Rescale quarter = SkimageRescale(0.25);
    const std::string dir =
        WriteEmoca(scene, "emoca_quarter", out, ResizeMatrix(quarter), "\"sanity_check\": \"off\"");
    const auto wrong = scene.Load(dir);
    double inside = 0;
    for (const MeshFrame& frame : wrong) inside = std::max(inside, Scene::InsideFraction(frame));
    INFO("largest fraction of vertices inside the image " << inside);
    CHECK(inside < 0.5);
    CHECK(scene.MaxPixelError(wrong) > 500);
    REQUIRE_THROWS_AS(
        scene.Load(WriteEmoca(scene, "emoca_quarter_checked", out, ResizeMatrix(quarter), "")),
        InputError);
  }
}

TEST_CASE(
    "EMOCA recipe: runs with scaling_factor 0.25, the rounded resize composed into the tform") {
  // EMOCA's image demo passed scaling_factor=0.25 until the upstream "Fix input image scaling for
  // demos": rescale to round(0.25 H) x round(0.25 W) = 512 x 334 (skimage), detection and crop in
  // that image. The recipe multiplies the dumped tform by the exact resize and keeps prescale 1.
  const Scene scene("emoca_quarter");
  const Rescale quarter = SkimageRescale(0.25);
  REQUIRE(quarter.out_w == 334);  // 333.5 rounds half to even
  REQUIRE(quarter.out_h == 512);
  const EmocaOutput out = RunEmoca(scene, quarter);
  const auto frames =
      scene.Load(WriteEmoca(scene, "emoca_composed", out, ResizeMatrix(quarter), ""));
  const double error = scene.MaxPixelError(frames);
  INFO("max pixel error " << error);
  CHECK(error < 1e-3);
}

// ---- PRNet (YadiraF/PRNet demo.py, api.py PRN.process; face3d's position-map generation) ----

struct PrnetRun {
  Rescale rescale;
  double r;                                     // 1000 / max(h, w)
  std::vector<std::vector<Eigen::Vector3d>> v;  // prn.get_vertices(pos): rescaled-image pixels
};

// demo.py with isDlib: images with a side over 1000 px are rescaled by r = 1000 / max_size; PRN
// .process crops the dlib box (center y + 0.14 old_size, size int(old_size * 1.58)) onto
// [0, 255] with estimate_transform('similarity'); a perfect network returns the position map of
// face3d's training data (x, y through tform, z times tform.params[0, 0], minus its minimum);
// process restores z / tform.params[0, 0] and inv(tform) for x, y. PRNet's z grows towards the
// viewer: z = -d.
PrnetRun RunPrnet(const Scene& scene) {
  PrnetRun run;
  run.r = 1000.0 / std::max(kW, kH);
  run.rescale = SkimageRescale(run.r);
  for (int t = 0; t < kNumFrames; ++t) {
    std::vector<Eigen::Vector3d> seen;  // (x, y, z) of the face in the rescaled image
    double left = 1e300, right = -1e300, top = 1e300, bottom = -1e300;
    for (const Eigen::Vector3d& s : scene.truth[t]) {
      const Eigen::Vector2d p = run.rescale.Apply(s.head<2>());
      seen.emplace_back(p.x(), p.y(), -s.z() * run.r);
      left = std::min(left, p.x());
      right = std::max(right, p.x());
      top = std::min(top, p.y());
      bottom = std::max(bottom, p.y());
    }
    // dlib's rectangle: integers (here the face's extent, rounded outwards).
    left = std::floor(left) + 3 * t;
    top = std::floor(top);
    right = std::ceil(right);
    bottom = std::ceil(bottom);
    const double old_size = (right - left + bottom - top) / 2;
    const Eigen::Vector2d center(right - (right - left) / 2.0,
                                 bottom - (bottom - top) / 2.0 + old_size * 0.14);
    const double size = std::trunc(old_size * 1.58);
    const std::vector<Eigen::Vector2d> src = {{center.x() - size / 2, center.y() - size / 2},
                                              {center.x() - size / 2, center.y() + size / 2},
                                              {center.x() + size / 2, center.y() - size / 2}};
    const Eigen::Matrix3d tform = EstimateSimilarity(src, {{0, 0}, {0, 255}, {255, 0}});
    // The position map (face3d examples/8_generate_posmap_300WLP.py).
    std::vector<Eigen::Vector3d> pos;
    double z_min = 1e300;
    for (const Eigen::Vector3d& p : seen) {
      const Eigen::Vector3d c = tform * Eigen::Vector3d(p.x(), p.y(), 1);
      pos.emplace_back(c.x(), c.y(), p.z() * tform(0, 0));
      z_min = std::min(z_min, pos.back().z());
    }
    for (Eigen::Vector3d& p : pos) p.z() -= z_min;
    // api.py PRN.process, "restore".
    const Eigen::Matrix3d inverse = tform.inverse();
    std::vector<Eigen::Vector3d> vertices;
    for (const Eigen::Vector3d& p : pos) {
      const double z = p.z() / tform(0, 0);
      const Eigen::Vector3d xy = inverse * Eigen::Vector3d(p.x(), p.y(), 1);
      vertices.emplace_back(xy.x(), xy.y(), z);
    }
    run.v.push_back(vertices);
  }
  return run;
}

// The recipe: x, y back to original pixels through the pixel-centre resize, z times 1 / r
// (`z_scale` = 1 leaves z in rescaled-image units).
std::string WritePrnet(const Scene& scene, const std::string& name, const PrnetRun& run,
                       double z_scale) {
  const std::string dir =
      scene.MethodDir(name, "screen", R"("y_flip": "none", "depth": "larger-is-closer")");
  for (int t = 0; t < kNumFrames; ++t) {
    std::vector<Eigen::Vector3d> v = run.v[t];
    for (Eigen::Vector3d& p : v) {
      p.x() = (p.x() + 0.5) * kW / run.rescale.out_w - 0.5;
      p.y() = (p.y() + 0.5) * kH / run.rescale.out_h - 0.5;
      p.z() *= z_scale;
    }
    scene.WriteMesh(dir, t, v);
  }
  return dir;
}

TEST_CASE("PRNet recipe: x, y and z mapped back to original pixels by the same factor") {
  const Scene scene("prnet");
  const PrnetRun run = RunPrnet(scene);
  REQUIRE(run.rescale.out_h == 1000);
  REQUIRE(run.rescale.out_w == 651);
  const std::string dir = WritePrnet(scene, "prnet", run, 1 / run.r);
  const auto frames = scene.Load(dir);
  CHECK(scene.MaxPixelError(frames) < 1e-6);
  for (int t = 0; t < kNumFrames; ++t) {
    const Eigen::Vector3d a = scene.AxisScales(frames[t], t);
    INFO("frame " << t << " axis scales " << a.transpose());
    CHECK(std::abs(a.x() - 1) < 1e-9);
    CHECK(std::abs(a.y() - 1) < 1e-9);
    CHECK(std::abs(a.z() - a.x()) < 1e-9);
    CHECK(std::abs(a.z() - a.y()) < 1e-9);
  }

  // The CD of the recipe's dump is that of the face written straight from the truth: the
  // rescale and the crop leave no trace in it.
  const double truth_cd = scene.FaceCd(scene.WriteTruth("prnet_truth"));
  const double recipe_cd = scene.FaceCd(dir);
  INFO("face CD: truth " << truth_cd << " mm, recipe " << recipe_cd << " mm");
  CHECK(std::abs(recipe_cd - truth_cd) < 1e-5);

  SECTION("z left in rescaled-image units is squeezed by r = 1000 / 2048") {
    const std::string squeezed_dir = WritePrnet(scene, "prnet_z_rescaled", run, 1);
    const auto squeezed = scene.Load(squeezed_dir);
    CHECK(scene.MaxPixelError(squeezed) < 1e-6);  // projections do not show it
    for (int t = 0; t < kNumFrames; ++t) {
      const Eigen::Vector3d a = scene.AxisScales(squeezed[t], t);
      CHECK(std::abs(a.x() - 1) < 1e-9);
      CHECK(std::abs(a.z() - run.r) < 1e-9);
    }
    const double squeezed_cd = scene.FaceCd(squeezed_dir);
    INFO("face CD with z squeezed " << squeezed_cd << " mm, truth " << truth_cd << " mm");
    CHECK(squeezed_cd > truth_cd + 1);
  }
}

// ---- SADRNet (MCG-NJU/SADRNet src/dataset/prepare.py, src/run/predict.py) ----

constexpr double kPosmapFixRate = 280.0;  // src/configs/config_SADRN_v2_eval.py POSMAP_FIX_RATE

// 68 landmark vertices of the face (every 6th vertex of the grid, spread over it).
std::vector<size_t> SadrnetLandmarks() {
  std::vector<size_t> ids;
  for (size_t i = 0; i < 68; ++i) ids.push_back(6 * i);
  return ids;
}

struct SadrnetRun {
  std::vector<double> cx, cy, size, k;            // per frame: crop centre, side, 256 / size
  std::vector<std::vector<Eigen::Vector3d>> uvm;  // face_uvm at the face's pixels, crop pixels
};

// One sequence through the training-data crop (DataProcessor.run_offset_posmap, which also fixes
// the units of what the network predicts) and the predictor: image vertices (x, y down, z towards
// the viewer: z = -d); the box of the 68 keypoints truncated to int32 (lines 102-103, get_bbox);
// get_crop_box without jitter (MARG_RATE = 0 in config_AFLW2000.py): centre of the box,
// size = int(old_size * 1.5) (lines 69-71); T_3d (lines 112-119); position = T_3d p (line 130);
// the network learns position / POSMAP_FIX_RATE (dataloader.py line 187) and predict multiplies
// by it (predict.py line 55). A perfect network is assumed.
SadrnetRun RunSadrnet(const Scene& scene) {
  SadrnetRun run;
  for (int t = 0; t < kNumFrames; ++t) {
    double left = 1e300, right = -1e300, top = 1e300, bottom = -1e300, z_min = 1e300;
    for (size_t i : SadrnetLandmarks()) {
      const double x = std::trunc(scene.truth[t][i].x()), y = std::trunc(scene.truth[t][i].y());
      left = std::min(left, x);
      right = std::max(right, x);
      top = std::min(top, y);
      bottom = std::max(bottom, y);
    }
    for (const Eigen::Vector3d& s : scene.truth[t]) z_min = std::min(z_min, -s.z());
    const double cx = right - (right - left) / 2.0, cy = bottom - (bottom - top) / 2.0;
    const double old_size = (right - left + bottom - top) / 2.0;
    const double size = std::trunc(old_size * 1.5);
    const double k = 256 / size;  // CROPPED_IMAGE_SIZE / size
    Eigen::Matrix4d t3d = Eigen::Matrix4d::Zero();
    t3d(0, 0) = t3d(1, 1) = t3d(2, 2) = k;
    t3d(3, 3) = 1;
    t3d.topRightCorner<3, 1>() << (size / 2 - cx) * k, (size / 2 - cy) * k, -z_min * k;
    std::vector<Eigen::Vector3d> uvm;
    for (const Eigen::Vector3d& s : scene.truth[t]) {
      const Eigen::Vector3d position = (t3d * Eigen::Vector4d(s.x(), s.y(), -s.z(), 1)).head<3>();
      const Eigen::Vector3d network = position / kPosmapFixRate;
      uvm.push_back(network * kPosmapFixRate);
    }
    run.cx.push_back(cx);
    run.cy.push_back(cy);
    run.size.push_back(size);
    run.k.push_back(k);
    run.uvm.push_back(uvm);
  }
  return run;
}

// The recipe: x = x_c / k + cx - size / 2 (likewise y), z = z_c / k (`scale_z` false leaves z in
// crop pixels).
std::string WriteSadrnet(const Scene& scene, const std::string& name, const SadrnetRun& run,
                         bool scale_z) {
  const std::string dir =
      scene.MethodDir(name, "screen", R"("y_flip": "none", "depth": "larger-is-closer")");
  for (int t = 0; t < kNumFrames; ++t) {
    std::vector<Eigen::Vector3d> v;
    for (const Eigen::Vector3d& c : run.uvm[t]) {
      v.emplace_back(c.x() / run.k[t] + run.cx[t] - run.size[t] / 2,
                     c.y() / run.k[t] + run.cy[t] - run.size[t] / 2,
                     scale_z ? c.z() / run.k[t] : c.z());
    }
    scene.WriteMesh(dir, t, v);
  }
  return dir;
}

TEST_CASE("SADRNet recipe: the crop's inverse applied to z as well") {
  const Scene scene("sadrnet");
  const SadrnetRun run = RunSadrnet(scene);
  for (double size : run.size) CHECK(size > 500);  // a Multiface face: z would be off by 2x+
  const std::string dir = WriteSadrnet(scene, "sadrnet", run, true);
  const auto frames = scene.Load(dir);
  CHECK(scene.MaxPixelError(frames) < 1e-6);
  for (int t = 0; t < kNumFrames; ++t) {
    const Eigen::Vector3d a = scene.AxisScales(frames[t], t);
    INFO("frame " << t << " axis scales " << a.transpose());
    CHECK(std::abs(a.x() - 1) < 1e-9);
    CHECK(std::abs(a.y() - 1) < 1e-9);
    CHECK(std::abs(a.z() - a.x()) < 1e-9);
  }
  // The CD is that of the face written straight from the truth: the crop leaves no trace.
  const double truth_cd = scene.FaceCd(scene.WriteTruth("sadrnet_truth"));
  const double recipe_cd = scene.FaceCd(dir);
  INFO("face CD: truth " << truth_cd << " mm, recipe " << recipe_cd << " mm");
  CHECK(std::abs(recipe_cd - truth_cd) < 1e-5);

  SECTION("z left in crop pixels is scaled by 256 / size") {
    const std::string crop_dir = WriteSadrnet(scene, "sadrnet_z_crop", run, false);
    const auto crop_z = scene.Load(crop_dir);
    CHECK(scene.MaxPixelError(crop_z) < 1e-6);  // projections do not show it
    for (int t = 0; t < kNumFrames; ++t) {
      const Eigen::Vector3d a = scene.AxisScales(crop_z[t], t);
      CHECK(std::abs(a.z() - run.k[t]) < 1e-8);
      CHECK(std::abs(a.z() - 1) > 0.5);
    }
    const double crop_cd = scene.FaceCd(crop_dir);
    INFO("face CD with z in crop pixels " << crop_cd << " mm, truth " << truth_cd << " mm");
    CHECK(crop_cd > truth_cd + 1);
  }
}

}  // namespace
}  // namespace ssme
