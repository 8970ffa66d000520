// Analytic checks of the SSME engine (protocol 2). Scenes (ssme_scenes.h) are planes under a
// pinhole camera with f = 128 at depth 16 (one pixel = 1/8 world unit, so grid vertices and
// translations are exact in float), or screen-space (orthographic) meshes.

#include "metrics/ssme.h"

#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <functional>

#include "core/error.h"
#include "metrics/raycast.h"
#include "ssme_scenes.h"

namespace ssme {
namespace {

using test::BigPlane;
using test::Cam;
using test::Concat;
using test::Grid;
using test::kCx;
using test::kCy;
using test::kF;
using test::kH;
using test::kW;
using test::kZ;
using test::MakeGrid;
using test::MakeSource;
using test::Motion;
using test::Rotate;
using test::Translate;

SsmeSequenceResult Run(const FrameSource& gt, const FrameSource& pred, SsmeOptions options,
                       std::vector<uint32_t> masks = {},
                       std::vector<SsmeRegionInput> regions = {{"face", true}}) {
  SsmeInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.width = kW;
  input.height = kH;
  if (masks.empty()) masks.assign(gt.LoadFrame(0).vertices.size(), 1u);
  input.gt_vertex_regions = masks;
  input.regions = regions;
  return ComputeSsme(input, options);
}

SsmeOptions Opts(int windows) {
  SsmeOptions o;
  o.num_windows = windows;
  return o;
}

TEST_CASE("identical GT and prediction give zero", "[ssme]") {
  const Grid g = BigPlane();
  const Motion motion = [](const Eigen::Vector3d& x, int t, int) {
    const double a = 0.03 * t;
    return Eigen::Vector3d(std::cos(a) * x.x() - std::sin(a) * x.y() + 0.1 * t,
                           std::sin(a) * x.x() + std::cos(a) * x.y(), kZ + 0.2 * t + 0.05 * x.x());
  };
  const auto gt = MakeSource(g, 8, motion, Cam());
  const auto pred = MakeSource(g, 8, motion, Cam());
  const auto r = Run(gt, pred, Opts(4));
  REQUIRE(r.regions.size() == 1);
  REQUIRE(r.regions[0].ssme.has_value());
  CHECK(*r.regions[0].ssme < 1e-5);
  CHECK(r.regions[0].coverage == 1.0);
  CHECK(r.regions[0].gt_pixels == uint64_t{kW * kH * 8});
  CHECK(r.regions[0].windows_used == 4);
  for (const auto& v : r.regions[0].ssme_h) CHECK(*v < 1e-5);
}

TEST_CASE("fronto-parallel translation: SSME_h = h |d|", "[ssme]") {
  const Grid g = BigPlane();
  const double v = 1.0, d = 0.5;
  const auto gt = MakeSource(g, 10, Translate(v), Cam());
  const auto pred = MakeSource(g, 10, Translate(v + d), Cam());
  const auto r = Run(gt, pred, Opts(5));
  const auto& reg = r.regions[0];
  REQUIRE(reg.ssme.has_value());
  for (int h = 1; h <= 5; ++h) {
    REQUIRE(reg.ssme_h[h - 1].has_value());
    CHECK(*reg.ssme_h[h - 1] == Approx(h * d).margin(1e-6));
    CHECK(reg.frames_per_h[h - 1] == 10 - h);
  }
  CHECK(*reg.ssme == Approx(3 * d).margin(1e-6));
  CHECK(reg.windows_used == 5);
  CHECK(r.pixel_windows == uint64_t{kW * kH} * (9 + 8 + 7 + 6 + 5));
}

TEST_CASE("constant 3D offset of a translating plane", "[ssme]") {
  const Grid g = BigPlane();
  const double v = 1.0;
  const auto gt = MakeSource(g, 6, Translate(v), Cam());
  SECTION("offset parallel to the image plane: zero") {
    const auto pred = MakeSource(g, 6, Translate(v, {0.5, -0.25, 0}), Cam());
    const auto r = Run(gt, pred, Opts(3));
    REQUIRE(r.regions[0].ssme.has_value());
    CHECK(*r.regions[0].ssme < 1e-6);
  }
  SECTION("offset in depth: f h dX |1/Z - 1/(Z + c)|") {
    const double c = 2.0;
    const auto pred = MakeSource(g, 6, Translate(v, {0, 0, c}), Cam());
    const auto r = Run(gt, pred, Opts(3));
    const double dx = v * kZ / kF;
    for (int h = 1; h <= 3; ++h) {
      CHECK(*r.regions[0].ssme_h[h - 1] ==
            Approx(kF * h * dx * (1 / kZ - 1 / (kZ + c))).margin(1e-6));
    }
  }
  SECTION("orthographic prediction in screen space with any 3D offset: zero") {
    // The prediction's vertices are the GT's projections (u, v, depth) plus a constant offset.
    OrthographicCamera ortho;
    const Motion screen = [&](const Eigen::Vector3d& x, int t, int) {
      const Eigen::Vector3d w = Translate(v)(x, t, 0);
      return Eigen::Vector3d(kF * w.x() / w.z() + kCx + 3, kF * w.y() / w.z() + kCy - 2, w.z() + 5);
    };
    const auto pred = MakeSource(g, 6, screen, ortho);
    const auto r = Run(gt, pred, Opts(3));
    REQUIRE(r.regions[0].ssme.has_value());
    CHECK(*r.regions[0].ssme < 1e-6);
    CHECK(r.regions[0].coverage == 1.0);
  }
}

// Mean of |x - c| over the sample pixels of the grid (all hit).
double MeanRadius(int stride) {
  const SampleGrid grid(kW, kH, stride);
  double sum = 0;
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) sum += std::hypot(grid.U(a) - kCx, grid.V(b) - kCy);
  }
  return sum / grid.Size();
}

TEST_CASE("rotation about the optical axis: 2 |r| sin(h dw / 2)", "[ssme]") {
  const Grid g = BigPlane();
  const double w_gt = 0.02, w_pred = 0.05;
  const auto gt = MakeSource(g, 6, Rotate(w_gt), Cam());
  const auto pred = MakeSource(g, 6, Rotate(w_pred), Cam());
  for (int stride : {1, 2, 3}) {
    SsmeOptions o = Opts(4);
    o.stride = stride;
    const auto r = Run(gt, pred, o);
    const double mean_r = MeanRadius(stride);
    for (int h = 1; h <= 4; ++h) {
      CHECK(*r.regions[0].ssme_h[h - 1] ==
            Approx(2 * mean_r * std::sin(h * (w_pred - w_gt) / 2)).margin(1e-4));
    }
    const SampleGrid grid(kW, kH, stride);
    CHECK(r.regions[0].gt_pixels == grid.Size() * 6);
  }
}

TEST_CASE("motion in depth (zoom): |r| |Z'_t / Z'_{t+h} - Z_t / Z_{t+h}|", "[ssme]") {
  const Grid g = BigPlane();
  const double dz_gt = 0.5, dz_pred = -0.3;
  auto zoom = [](double dz) {
    return [=](const Eigen::Vector3d& x, int t, int) {
      return Eigen::Vector3d(x.x(), x.y(), kZ + dz * t);
    };
  };
  const int frames = 6, nh = 3;
  const auto gt = MakeSource(g, frames, zoom(dz_gt), Cam());
  const auto pred = MakeSource(g, frames, zoom(dz_pred), Cam());
  const auto r = Run(gt, pred, Opts(nh));
  const double mean_r = MeanRadius(1);
  for (int h = 1; h <= nh; ++h) {
    double expected = 0;
    for (int t = 0; t + h < frames; ++t) {
      const double zg = (kZ + dz_gt * t) / (kZ + dz_gt * (t + h));
      const double zp = (kZ + dz_pred * t) / (kZ + dz_pred * (t + h));
      expected += mean_r * std::abs(zp - zg);
    }
    expected /= frames - h;
    CHECK(*r.regions[0].ssme_h[h - 1] == Approx(expected).margin(1e-4));
  }
}

TEST_CASE("two regions with different errors", "[ssme]") {
  // Two separate planes with a 12 px gap; region 'left' = bit 1, 'right' = bit 2, 'face' = both.
  const double px = 1.0 / 8;  // world units per pixel at depth kZ
  const Grid left = MakeGrid(5, 5, -8, -6 * px, -8, 8);
  const Grid right = MakeGrid(5, 5, 6 * px, 8, -8, 8);
  const Grid g = Concat(left, right);
  const uint32_t n_left = static_cast<uint32_t>(left.local.size());
  std::vector<uint32_t> masks(g.local.size());
  for (uint32_t i = 0; i < masks.size(); ++i) masks[i] = 1u | (i < n_left ? 2u : 4u);
  const double v = 0.5, d_left = 0.25, d_right = -0.75;
  const auto gt = MakeSource(g, 5, Translate(v), Cam());
  const Motion pm = [&](const Eigen::Vector3d& x, int t, int i) {
    return Translate(v + (static_cast<uint32_t>(i) < n_left ? d_left : d_right))(x, t, i);
  };
  const auto pred = MakeSource(g, 5, pm, Cam());
  const auto r = Run(gt, pred, Opts(3), masks, {{"face", true}, {"left", true}, {"right", true}});
  REQUIRE(r.regions.size() == 3);
  for (int h = 1; h <= 3; ++h) {
    CHECK(*r.regions[1].ssme_h[h - 1] == Approx(h * std::abs(d_left)).margin(1e-6));
    CHECK(*r.regions[2].ssme_h[h - 1] == Approx(h * std::abs(d_right)).margin(1e-6));
    CHECK(*r.regions[0].ssme_h[h - 1] > h * std::abs(d_left) + 0.1);
    CHECK(*r.regions[0].ssme_h[h - 1] < h * std::abs(d_right) - 0.1);
  }
  CHECK(r.regions[0].gt_pixels == r.regions[1].gt_pixels + r.regions[2].gt_pixels);
  // Gap of 12 columns minus what motion uncovers: fewer GT pixels than the image.
  CHECK(r.regions[0].gt_pixels < uint64_t{kW * kH * 5});
}

TEST_CASE("windows longer than the sequence", "[ssme]") {
  const Grid g = BigPlane();
  const double d = 0.5;
  const auto gt = MakeSource(g, 4, Translate(1), Cam());
  const auto pred = MakeSource(g, 4, Translate(1 + d), Cam());
  const auto r = Run(gt, pred, Opts(6));
  const auto& reg = r.regions[0];
  REQUIRE(reg.ssme_h.size() == 6);
  for (int h = 1; h <= 3; ++h) CHECK(*reg.ssme_h[h - 1] == Approx(h * d).margin(1e-6));
  for (int h = 4; h <= 6; ++h) CHECK_FALSE(reg.ssme_h[h - 1].has_value());
  CHECK(reg.frames_per_h == std::vector<int>{3, 2, 1, 0, 0, 0});
  CHECK(reg.windows_used == 3);
  CHECK(*reg.ssme == Approx(2 * d).margin(1e-6));

  SECTION("a single frame: no window at all") {
    const auto gt1 = MakeSource(g, 1, Translate(1), Cam());
    const auto r1 = Run(gt1, gt1, Opts(3));
    CHECK_FALSE(r1.regions[0].ssme.has_value());
    CHECK(r1.regions[0].coverage == 1.0);
    CHECK_FALSE(r1.regions[0].null_reason.empty());
  }
}

TEST_CASE("a prediction covering half of the GT", "[ssme]") {
  // Motion along y keeps the prediction's edge x = 0 on u = cx = 31.5: columns 0..31 covered.
  const Grid g = BigPlane();
  const Grid half = MakeGrid(5, 9, -8, 0, -8, 8);
  auto down = [](double px) {
    return [=](const Eigen::Vector3d& x, int t, int) {
      return Eigen::Vector3d(x.x(), x.y() + t * px * kZ / kF, kZ);
    };
  };
  const double d = 0.75;
  const auto gt = MakeSource(g, 6, down(1), Cam());
  const auto pred = MakeSource(half, 6, down(1 + d), Cam());
  auto r = Run(gt, pred, Opts(3));
  CHECK(r.regions[0].coverage == 0.5);
  CHECK(r.regions[0].both_pixels == uint64_t{kW / 2 * kH * 6});
  for (int h = 1; h <= 3; ++h) CHECK(*r.regions[0].ssme_h[h - 1] == Approx(h * d).margin(1e-6));

  SsmeOptions o = Opts(3);
  o.min_coverage = 0.6;
  r = Run(gt, pred, o);
  CHECK_FALSE(r.regions[0].ssme.has_value());
  CHECK(r.regions[0].coverage == 0.5);
  CHECK(r.regions[0].windows_used == 0);
  for (const auto& v : r.regions[0].ssme_h) CHECK_FALSE(v.has_value());
  CHECK(r.regions[0].null_reason.find("coverage") != std::string::npos);
}

TEST_CASE("distorted camera", "[ssme]") {
  PinholeCamera cam = Cam();
  cam.distortion.coeffs = {-0.3, 0.05, 0.001, -0.002, 0, 0, 0, 0};
  const Grid g = BigPlane(17);
  const double v = 1.0, d = 0.5;
  const int frames = 5, nh = 3;
  const auto gt = MakeSource(g, frames, Translate(v), cam);
  const auto pred = MakeSource(g, frames, Translate(v + d), cam);
  const auto r = Run(gt, pred, Opts(nh));
  // Both surfaces sit at depth kZ: pixel p sees the normalized point n = undistort(p) on both;
  // x_{t+h} = K distort(n + h dX / Z).
  for (int h = 1; h <= nh; ++h) {
    double sum = 0;
    int count = 0;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        Eigen::Vector3d ray;
        REQUIRE(cam.ViewRay({double(x), double(y)}, &ray));
        const Eigen::Vector2d n = ray.head<2>();
        const Eigen::Vector2d sg = cam.distortion.Apply(n + Eigen::Vector2d(h * v / kF, 0));
        const Eigen::Vector2d sp = cam.distortion.Apply(n + Eigen::Vector2d(h * (v + d) / kF, 0));
        sum += kF * (sp - sg).norm();
        ++count;
      }
    }
    const double expected = sum / count;
    CHECK(std::abs(expected - h * d) > 0.01);  // the distortion matters at this scale
    CHECK(*r.regions[0].ssme_h[h - 1] == Approx(expected).margin(1e-4));
  }
  CHECK(r.regions[0].coverage == 1.0);
}

TEST_CASE("same surface on two triangulations", "[ssme]") {
  // A tilted plane under a rigid motion plus an affine deformation: piecewise-linear
  // interpolation is exact for any triangulation, so SSME must vanish up to float rounding.
  const Grid a = BigPlane(9, false);
  const Grid b = BigPlane(6, true);
  const Motion motion = [](const Eigen::Vector3d& x, int t, int) {
    const double s = 0.04 * t;
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(s, Eigen::Vector3d(0.3, 1, 0.2).normalized())).toRotationMatrix();
    Eigen::Vector3d p(x.x() * (1 + 0.02 * t), x.y() + 0.01 * t * x.x(), 0.3 * x.x());
    return Eigen::Vector3d(R * p + Eigen::Vector3d(0.1 * t, -0.05 * t, kZ + 0.1 * t));
  };
  const auto gt = MakeSource(a, 8, motion, Cam());
  const auto pred = MakeSource(b, 8, motion, Cam());
  const auto r = Run(gt, pred, Opts(5));
  REQUIRE(r.regions[0].ssme.has_value());
  CHECK(*r.regions[0].ssme < 0.01);
  for (const auto& v : r.regions[0].ssme_h) CHECK(*v < 0.01);
  CHECK(r.regions[0].coverage > 0.99);
}

TEST_CASE("missing predicted frames skip their windows", "[ssme]") {
  const Grid g = BigPlane();
  const double d = 0.5;
  const auto gt = MakeSource(g, 8, Translate(1), Cam());
  const auto pred = MakeSource(g, 8, Translate(1 + d), Cam(), {3});
  const auto r = Run(gt, pred, Opts(3));
  CHECK(r.missing_frames == std::vector<size_t>{3});
  const auto& reg = r.regions[0];
  CHECK(reg.frames_per_h == std::vector<int>{5, 4, 3});
  for (int h = 1; h <= 3; ++h) CHECK(*reg.ssme_h[h - 1] == Approx(h * d).margin(1e-6));
  CHECK(reg.coverage == Approx(7.0 / 8.0).epsilon(1e-12));
}

TEST_CASE("1 and 2 threads are bit-identical", "[ssme]") {
  PinholeCamera cam = Cam();
  cam.distortion.coeffs = {-0.1, 0.01, 0, 0, 0, 0, 0, 0};
  const Grid a = BigPlane(13, false);
  const Grid b = BigPlane(8, true);
  const Motion gm = [](const Eigen::Vector3d& x, int t, int) {
    return Eigen::Vector3d(x.x() + 0.1 * t, x.y() + 0.02 * t * x.x(),
                           kZ + 0.4 * std::sin(x.x() + 0.3 * t) + 0.1 * x.y() * x.y());
  };
  const Motion pm = [](const Eigen::Vector3d& x, int t, int) {
    return Eigen::Vector3d(x.x() + 0.12 * t, x.y(), kZ + 0.3 * std::sin(x.x() + 0.2 * t));
  };
  const auto gt = MakeSource(a, 9, gm, cam);
  const auto pred = MakeSource(b, 9, pm, cam);
  std::vector<uint32_t> masks(a.local.size());
  for (size_t i = 0; i < masks.size(); ++i) masks[i] = 1u | (a.local[i].y() < 0 ? 2u : 4u);
  const std::vector<SsmeRegionInput> regions = {{"face", true}, {"up", true}, {"down", true}};
  SsmeOptions o1 = Opts(4), o2 = Opts(4);
  o1.num_threads = 1;
  o2.num_threads = 2;
  o1.error_map_frames = o2.error_map_frames = {2};
  const auto r1 = Run(gt, pred, o1, masks, regions);
  const auto r2 = Run(gt, pred, o2, masks, regions);
  REQUIRE(r1.regions.size() == 3);
  for (size_t r = 0; r < 3; ++r) {
    REQUIRE(r1.regions[r].ssme.has_value());
    CHECK(*r1.regions[r].ssme > 0.01);  // a non-trivial value
    CHECK(r1.regions[r].ssme == r2.regions[r].ssme);
    CHECK(r1.regions[r].ssme_h == r2.regions[r].ssme_h);
    CHECK(r1.regions[r].gt_pixels == r2.regions[r].gt_pixels);
    CHECK(r1.regions[r].both_pixels == r2.regions[r].both_pixels);
  }
  REQUIRE(r1.error_maps.size() == 1);
  CHECK(std::memcmp(r1.error_maps[0].mean_epe.data(), r2.error_maps[0].mean_epe.data(),
                    r1.error_maps[0].mean_epe.size() * sizeof(float)) == 0);
  CHECK(r1.pixel_windows == r2.pixel_windows);
}

TEST_CASE("fused and general kernel paths are bit-identical", "[ssme]") {
  // Without error maps a window whose frames share one camera kind per mesh goes through the
  // fused pass; frames with an error map, and windows of mixed kinds, through the general one.
  // Both must give the same bits (N_H = 9: two chunks of windows, one partly masked).
  PinholeCamera distorted = Cam();
  distorted.distortion.coeffs = {-0.1, 0.01, 0.001, 0, 0, 0, 0, 0};
  const Grid a = BigPlane(13, false);
  const Grid b = BigPlane(8, true);
  const int frames = 12;
  const Motion gm = [](const Eigen::Vector3d& x, int t, int) {
    return Eigen::Vector3d(x.x() + 0.1 * t, x.y() + 0.02 * t * x.x(),
                           kZ + 0.4 * std::sin(x.x() + 0.3 * t) + 0.1 * x.y() * x.y());
  };
  const Motion pm = [](const Eigen::Vector3d& x, int t, int) {
    return Eigen::Vector3d(x.x() + 0.12 * t, x.y(), kZ + 0.3 * std::sin(x.x() + 0.2 * t));
  };
  // The prediction's screen-space form (u, v, depth) under Cam(), for orthographic frames.
  const auto screen = [&](const Eigen::Vector3d& x, int t) {
    const Eigen::Vector3d w = pm(x, t, 0);
    return Eigen::Vector3d(kF * w.x() / w.z() + kCx, kF * w.y() / w.z() + kCy, w.z());
  };
  // Kind of frame t: 0 pinhole, 1 distorted pinhole, 2 orthographic.
  const auto make_pred = [&](const std::function<int(int)>& kind) {
    std::vector<std::optional<MeshFrame>> out(frames);
    for (int t = 0; t < frames; ++t) {
      MeshFrame f;
      const int k = kind(t);
      if (k == 2) {
        f.camera = OrthographicCamera{};
      } else {
        f.camera = k == 0 ? Cam() : distorted;
      }
      for (const Eigen::Vector3d& x : b.local) {
        f.vertices.push_back((k == 2 ? screen(x, t) : pm(x, t, 0)).cast<float>());
      }
      out[t] = std::move(f);
    }
    return InMemoryFrameSource(b.tris, std::move(out));
  };
  std::vector<uint32_t> masks(a.local.size());
  for (size_t i = 0; i < masks.size(); ++i) masks[i] = 1u | (a.local[i].y() < 0 ? 2u : 4u);
  const std::vector<SsmeRegionInput> regions = {{"face", true}, {"up", true}, {"down", true}};
  // N_H = 9 runs the fused pass with the compile-time ring stride, N_H = 33 (> 31) with the
  // run-time one.
  const int nh = GENERATE(9, 33);
  INFO("N_H = " << nh);
  SsmeOptions fast = Opts(nh), general = Opts(nh);
  for (int t = 0; t < frames; ++t) general.error_map_frames.push_back(t);

  const std::vector<std::pair<std::string, std::function<int(int)>>> cases = {
      {"pinhole", [](int) { return 0; }},
      {"distorted", [](int) { return 1; }},
      {"orthographic", [](int) { return 2; }},
      {"mixed", [](int t) { return t % 3; }}};
  for (const Camera& gt_camera : {Camera(Cam()), Camera(distorted)}) {
    const auto gt = MakeSource(a, frames, gm, gt_camera);
    for (const auto& [name, kind] : cases) {
      INFO("prediction frames: " << name);
      const auto pred = make_pred(kind);
      const auto r1 = Run(gt, pred, fast, masks, regions);
      const auto r2 = Run(gt, pred, general, masks, regions);
      CHECK(r2.error_maps.size() == static_cast<size_t>(frames));
      for (size_t r = 0; r < regions.size(); ++r) {
        REQUIRE(r1.regions[r].ssme.has_value());
        CHECK(*r1.regions[r].ssme > 0.01);  // a non-trivial value
        CHECK(r1.regions[r].ssme == r2.regions[r].ssme);
        CHECK(r1.regions[r].ssme_h == r2.regions[r].ssme_h);
        CHECK(r1.regions[r].both_pixels == r2.regions[r].both_pixels);
      }
      CHECK(r1.pixel_windows == r2.pixel_windows);
    }
  }
}

TEST_CASE("carried points behind the camera: fused and general paths agree", "[ssme]") {
  // The prediction moves towards the camera and through it, tilted so that its far side crosses
  // z = 0 frames after its near side: windows then mix carried points in front of the camera with
  // points behind it (ok = 0), which the fused pass must mask exactly as the general one does.
  const Grid a = BigPlane(13, false);
  const Grid b = BigPlane(8, true);
  const int frames = 12;
  const auto gt = MakeSource(a, frames, Translate(0.5), Cam());
  const Motion through = [](const Eigen::Vector3d& x, int t, int) {
    return Eigen::Vector3d(x.x(), x.y(), kZ - 2.2 * t + 0.5 * x.x());
  };
  const auto pred = MakeSource(b, frames, through, Cam());
  SsmeOptions fast = Opts(9), general = Opts(9);
  for (int t = 0; t < frames; ++t) general.error_map_frames.push_back(t);
  const auto r1 = Run(gt, pred, fast);
  const auto r2 = Run(gt, pred, general);
  REQUIRE(r1.regions[0].ssme.has_value());
  CHECK(r1.regions[0].ssme == r2.regions[0].ssme);
  CHECK(r1.regions[0].ssme_h == r2.regions[0].ssme_h);
  CHECK(r1.pixel_windows == r2.pixel_windows);
  // Not vacuous: some pixels keep only part of their windows (the others went behind the camera).
  int partly_masked = 0;
  for (const ErrorMap& m : r2.error_maps) {
    const int hmax = std::min(9, frames - 1 - m.frame);
    for (int n : m.windows) partly_masked += n > 0 && n < hmax;
  }
  CHECK(partly_masked > 20);
}

TEST_CASE("GT pixels outside every region get no predicted ray", "[ssme]") {
  // Vertices with x > 1 belong to no region: triangles with all three of them need no predicted
  // ray (the pixel's region mask is 0 whatever its weights). The skip must not change any result:
  // frames with an error map cast every predicted ray, so the two runs compare it.
  const Grid a = BigPlane(13, false);
  const Grid b = BigPlane(8, true);
  const int frames = 8;
  const auto gt = MakeSource(a, frames, Translate(0.5), Cam());
  const auto pred = MakeSource(b, frames, Translate(0.7, Eigen::Vector3d(0.1, 0, 0)), Cam());
  std::vector<uint32_t> masks(a.local.size());
  for (size_t i = 0; i < masks.size(); ++i) {
    masks[i] = a.local[i].x() > 1 ? 0u : (a.local[i].y() < 0 ? 1u : 3u);
  }
  const std::vector<SsmeRegionInput> regions = {{"face", true}, {"up", true}};
  SsmeOptions skip = Opts(5), all = Opts(5);
  for (int t = 0; t < frames; ++t) all.error_map_frames.push_back(t);
  const auto r1 = Run(gt, pred, skip, masks, regions);
  const auto r2 = Run(gt, pred, all, masks, regions);
  for (size_t r = 0; r < regions.size(); ++r) {
    REQUIRE(r1.regions[r].ssme.has_value());
    CHECK(r1.regions[r].ssme == r2.regions[r].ssme);
    CHECK(r1.regions[r].ssme_h == r2.regions[r].ssme_h);
    CHECK(r1.regions[r].gt_pixels == r2.regions[r].gt_pixels);
    CHECK(r1.regions[r].both_pixels == r2.regions[r].both_pixels);
  }
  // (pixel_windows differs: error maps also carry the pixels outside every region.)
  // Rays: the GT's, plus the prediction's at about 70% of the GT hits instead of all of them
  // (about 30% of the GT pixels lie on triangles right of x = 1).
  CHECK(r1.rays_cast < 0.9 * r2.rays_cast);
  CHECK(r1.rays_cast > 0.7 * r2.rays_cast);
}

TEST_CASE("stride sample grid", "[ssme]") {
  const SampleGrid g1(kW, kH, 1);
  CHECK(g1.cols == kW);
  CHECK(g1.rows == kH);
  const SampleGrid g2(kW, kH, 2);  // u = 2a + 0.5 <= 63
  CHECK(g2.cols == 32);
  CHECK(g2.U(0) == 0.5);
  const SampleGrid g3(kW, kH, 3);  // u = 3a + 1 <= 63 -> a <= 20; v = 3b + 1 <= 47 -> b <= 15
  CHECK(g3.cols == 21);
  CHECK(g3.rows == 16);
  CHECK(g3.U(20) == 61);
  const SampleGrid g5(kW, kH, 5);  // u = 5a + 2 <= 63 -> a <= 12
  CHECK(g5.cols == 13);
  // With a stride the translation error is unchanged, the pixel counts follow the grid.
  const Grid g = BigPlane();
  const auto gt = MakeSource(g, 5, Translate(1), Cam());
  const auto pred = MakeSource(g, 5, Translate(1.25), Cam());
  SsmeOptions o = Opts(2);
  o.stride = 3;
  const auto r = Run(gt, pred, o);
  CHECK(r.regions[0].gt_pixels == uint64_t{21 * 16 * 5});
  CHECK(*r.regions[0].ssme_h[1] == Approx(0.5).margin(1e-6));
}

TEST_CASE("regions not declared or without GT pixels are null", "[ssme]") {
  const Grid g = BigPlane();
  const auto gt = MakeSource(g, 4, Translate(1), Cam());
  const auto pred = MakeSource(g, 4, Translate(1.5), Cam());
  const std::vector<uint32_t> masks(g.local.size(), 1u);  // nothing in region 1
  const auto r = Run(gt, pred, Opts(2), masks, {{"face", false}, {"ears", true}});
  CHECK_FALSE(r.regions[0].ssme.has_value());
  CHECK(r.regions[0].null_reason == "not modelled by the prediction");
  CHECK(r.regions[0].coverage == 1.0);
  CHECK(r.regions[0].ssme_h == std::vector<std::optional<double>>(2));
  CHECK_FALSE(r.regions[1].ssme.has_value());
  CHECK(r.regions[1].null_reason == "no GT pixels in region");
  CHECK(r.regions[1].coverage == 0.0);
}

TEST_CASE("a GT behind the camera is no hit, not an error", "[ssme]") {
  const Grid g = BigPlane();
  const Motion behind = [](const Eigen::Vector3d& x, int, int) {
    return Eigen::Vector3d(x.x(), x.y(), -kZ);
  };
  const auto gt = MakeSource(g, 3, behind, Cam());
  const auto r = Run(gt, gt, Opts(2));
  CHECK(r.regions[0].gt_pixels == 0);
  CHECK(r.regions[0].null_reason == "no GT pixels in region");
  CHECK(r.rays_cast > 0);
}

TEST_CASE("invalid input is an InputError naming the frame", "[ssme]") {
  const Grid g = BigPlane();
  const auto gt = MakeSource(g, 4, Translate(1), Cam());
  SECTION("frame counts") {
    const auto pred = MakeSource(g, 3, Translate(1), Cam());
    CHECK_THROWS_AS(Run(gt, pred, Opts(2)), InputError);
  }
  SECTION("non-finite vertex") {
    const Motion bad = [](const Eigen::Vector3d& x, int t, int i) {
      Eigen::Vector3d p = Translate(1)(x, t, i);
      if (t == 2 && i == 5) p.x() = std::nan("");
      return p;
    };
    const auto pred = MakeSource(g, 4, bad, Cam());
    CHECK_THROWS_WITH(Run(gt, pred, Opts(2)),
                      Catch::Contains("frame 000002") && Catch::Contains("vertex 5"));
  }
  SECTION("vertex count below the triangles' indices") {
    std::vector<std::optional<MeshFrame>> frames(4);
    for (int t = 0; t < 4; ++t) {
      frames[t] = gt.LoadFrame(t);
      if (t == 1) frames[t]->vertices.resize(10);
    }
    const InMemoryFrameSource pred(g.tris, frames);
    CHECK_THROWS_WITH(Run(gt, pred, Opts(2)), Catch::Contains("frame 000001"));
  }
  SECTION("region labels of the wrong size") {
    CHECK_THROWS_AS(Run(gt, gt, Opts(2), std::vector<uint32_t>(3, 1u)), InputError);
  }
  SECTION("GT and prediction bad in the same frame: the GT's error, on 1 and 2 threads") {
    // The two halves load (and build their scenes) at once on 2 threads; the error must still be
    // the one the sequential order gives. Frame 1 is loaded before the first frame, frame 4 while
    // evaluating frame 2 (N_H = 2).
    for (const int bad_frame : {1, 4}) {
      const auto nan_at = [bad_frame](int vertex) -> Motion {
        return [bad_frame, vertex](const Eigen::Vector3d& x, int t, int i) {
          Eigen::Vector3d p = Translate(1)(x, t, i);
          if (t == bad_frame && i == vertex) p.y() = std::nan("");
          return p;
        };
      };
      const auto gt_bad = MakeSource(g, 6, nan_at(3), Cam());
      const auto pred_bad = MakeSource(g, 6, nan_at(5), Cam());
      const auto gt_good = MakeSource(g, 6, Translate(1), Cam());
      for (const int threads : {1, 2}) {
        SsmeOptions o = Opts(2);
        o.num_threads = threads;
        CHECK_THROWS_WITH(Run(gt_bad, pred_bad, o),
                          Catch::Contains(fmt::format("GT frame {:06d}", bad_frame)) &&
                              Catch::Contains("vertex 3"));
        CHECK_THROWS_WITH(Run(gt_good, pred_bad, o),
                          Catch::Contains(fmt::format("prediction frame {:06d}", bad_frame)) &&
                              Catch::Contains("vertex 5"));
      }
    }
  }
}

}  // namespace
}  // namespace ssme
