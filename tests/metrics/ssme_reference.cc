// The SSME engine against a brute-force evaluation of protocol 2 written from its text: every
// sample's ray against every triangle in double precision (Moller-Trumbore), carried points
// projected by hand, and EPE_{t:t+h,r}, SSME_{h,r}, SSME-bar_r and coverage accumulated as
// protocol 2.3-2.9 word them, with a missing predicted frame, overlapping regions, triangles whose
// vertices are in different regions, a prediction on another triangulation under its own camera
// (perspective with another pose, distorted, or orthographic), a distorted GT camera, and windows
// that run past the end of the sequence. The engine (Embree in float, fused kernels, refitted
// scenes, per-block reductions) must agree up to the float rounding of Embree's hits.

#include <Eigen/Geometry>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <utility>
#include <vector>

#include "grid_triangles.h"
#include "metrics/ssme.h"

// Part of metrics_ssme_test (tests/metrics/extra.cmake); its own namespace keeps its helpers
// apart from ssme_test.cc's when the unity builds compile both as one translation unit.
namespace ssme::spec_reference {
namespace {

constexpr int kW = 48, kH = 40;
constexpr int kFrames = 8;
constexpr int kMissing = 4;  // the predicted frame left out
constexpr int kRegions = 3;

struct Surface {
  std::vector<Eigen::Vector2d> local;
  std::vector<Triangle> tris;
};

// A height-field grid of nx x ny vertices over [x0, x1] x [y0, y1]; `flip` picks the other cell
// diagonal.
Surface MakeSurface(int nx, int ny, double x0, double x1, double y0, double y1, bool flip) {
  Surface s;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      s.local.emplace_back(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1));
    }
  }
  s.tris = test::GridTriangles(nx, ny, flip);
  return s;
}

// Non-rigid motion of a bumpy surface; `k` makes the prediction's differ from the GT's.
Eigen::Vector3d Move(const Eigen::Vector2d& p, int t, double k) {
  const double x = p.x(), y = p.y();
  return {x + 0.02 * k * t + 0.01 * std::sin(0.7 * t + x), y + 0.01 * t * y * k,
          0.1 * std::sin(2 * x + y) + 0.05 * std::sin(0.5 * k * t + 2 * x)};
}

InMemoryFrameSource MakeSource(const Surface& s, double k, const std::vector<Camera>& cameras,
                               const Eigen::Matrix3d& world_from_local, bool drop_missing) {
  std::vector<std::optional<MeshFrame>> frames(kFrames);
  for (int t = 0; t < kFrames; ++t) {
    if (drop_missing && t == kMissing) continue;
    MeshFrame f;
    f.camera = cameras[t];
    for (const Eigen::Vector2d& p : s.local) {
      f.vertices.push_back((world_from_local * Move(p, t, k)).cast<float>());
    }
    frames[t] = std::move(f);
  }
  return InMemoryFrameSource(s.tris, std::move(frames));
}

// ---- The reference: protocol 2 by hand. ----

Eigen::Vector3d View(const Camera& camera, const Eigen::Vector3d& x) {
  if (const auto* p = std::get_if<PinholeCamera>(&camera)) {
    return p->cam_from_world.rotation * x + p->cam_from_world.translation;
  }
  const auto& o = std::get<OrthographicCamera>(camera);
  return o.A * x + o.b;
}

// OpenCV's distortion model on the normalized image plane, coefficients (k1, k2, p1, p2, k3, k4,
// k5, k6).
Eigen::Vector2d Distort(const std::array<double, 8>& c, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y(), r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + c[0] * r2 + c[1] * r4 + c[4] * r6) / (1 + c[5] * r2 + c[6] * r4 + c[7] * r6);
  return {x * radial + 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x),
          y * radial + c[2] * (r2 + 2 * y * y) + 2 * c[3] * x * y};
}

// Its inverse by OpenCV's fixed-point iteration (cv::undistortPoints), run to convergence; the
// scenes' distortion is mild, where it converges from the distorted point.
Eigen::Vector2d Undistort(const std::array<double, 8>& c, const Eigen::Vector2d& d) {
  Eigen::Vector2d n = d;
  for (int i = 0; i < 200; ++i) {
    const double x = n.x(), y = n.y(), r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double radial =
        (1 + c[0] * r2 + c[1] * r4 + c[4] * r6) / (1 + c[5] * r2 + c[6] * r4 + c[7] * r6);
    const double dx = 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x);
    const double dy = c[2] * (r2 + 2 * y * y) + 2 * c[3] * x * y;
    n = Eigen::Vector2d((d.x() - dx) / radial, (d.y() - dy) / radial);
  }
  REQUIRE((Distort(c, n) - d).norm() < 1e-13);
  return n;
}

// proj_C of a view-space point; none behind a pinhole camera (z <= 0).
std::optional<Eigen::Vector2d> Pixel(const Camera& camera, const Eigen::Vector3d& v) {
  if (const auto* p = std::get_if<PinholeCamera>(&camera)) {
    if (v.z() <= 0) return std::nullopt;
    const Eigen::Vector2d d = Distort(p->distortion.coeffs, Eigen::Vector2d(v.x(), v.y()) / v.z());
    return Eigen::Vector2d(p->fx * d.x() + p->cx, p->fy * d.y() + p->cy);
  }
  return Eigen::Vector2d(v.x(), v.y());
}

struct RefHit {
  uint32_t tri;
  Eigen::Vector3d bary;
};

// Nearest hit of the ray of pixel (u, v) on the view-space mesh (protocol 2.1): through the pixel
// for a pinhole camera, parallel to the depth axis for an orthographic one.
std::optional<RefHit> Cast(const Camera& camera, const std::vector<Eigen::Vector3d>& view,
                           const std::vector<Triangle>& tris, double u, double v) {
  Eigen::Vector3d origin(0, 0, 0), dir(0, 0, 1);
  bool ortho = true;
  if (const auto* p = std::get_if<PinholeCamera>(&camera)) {
    // Through the undistorted pixel (protocol 2.1).
    const Eigen::Vector2d n =
        Undistort(p->distortion.coeffs, Eigen::Vector2d((u - p->cx) / p->fx, (v - p->cy) / p->fy));
    dir = Eigen::Vector3d(n.x(), n.y(), 1);
    ortho = false;
  } else {
    origin = Eigen::Vector3d(u, v, 0);
  }
  std::optional<RefHit> best;
  double best_t = INFINITY;
  for (uint32_t f = 0; f < tris.size(); ++f) {
    const Eigen::Vector3d& a = view[tris[f][0]];
    const Eigen::Vector3d e1 = view[tris[f][1]] - a, e2 = view[tris[f][2]] - a;
    const Eigen::Vector3d q = dir.cross(e2);
    const double det = e1.dot(q);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = origin - a;
    const double b1 = s.dot(q) / det;
    const Eigen::Vector3d r = s.cross(e1);
    const double b2 = dir.dot(r) / det;
    const double t = e2.dot(r) / det;
    if (b1 < 0 || b2 < 0 || b1 + b2 > 1 || (!ortho && t <= 0)) continue;
    if (t < best_t) {
      best_t = t;
      best = RefHit{f, Eigen::Vector3d(1 - b1 - b2, b1, b2)};
    }
  }
  return best;
}

struct RefRegion {
  std::vector<std::optional<double>> ssme_h;
  std::vector<int> frames_per_h;
  std::optional<double> ssme;
  uint64_t gt = 0, both = 0;
};

struct RefOutput {
  std::vector<RefRegion> regions;
  std::vector<float> map;  // mean over h of |f - f'| per sample of frame `map_frame`, NaN if none
};

RefOutput Reference(const InMemoryFrameSource& gt, const InMemoryFrameSource& pred, int stride,
                    int nh, const std::vector<uint32_t>& masks, int map_frame) {
  struct Frame {
    Camera camera;
    std::vector<Eigen::Vector3d> view;
  };
  auto load = [](const InMemoryFrameSource& src) {
    std::vector<std::optional<Frame>> out(kFrames);
    for (int t = 0; t < kFrames; ++t) {
      if (!src.HasFrame(t)) continue;
      const MeshFrame m = src.LoadFrame(t);
      Frame f{m.camera, {}};
      for (const Eigen::Vector3f& x : m.vertices)
        f.view.push_back(View(m.camera, x.cast<double>()));
      out[t] = std::move(f);
    }
    return out;
  };
  const auto g = load(gt), p = load(pred);
  const auto& gtris = gt.Triangles();
  const auto& ptris = pred.Triangles();
  auto carried = [](const Frame& f, const std::vector<Triangle>& tris, const RefHit& hit) {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) x += hit.bary[k] * f.view[tris[hit.tri][k]];
    return Pixel(f.camera, x);  // the view transform is affine: carrying commutes with it
  };
  // sum[t][h][r], count[t][h][r]
  std::vector<double> sum(kFrames * (nh + 1) * kRegions, 0.0);
  std::vector<int> count(sum.size(), 0);
  auto at = [&](int t, int h, int r) { return (t * (nh + 1) + h) * kRegions + r; };
  RefOutput out;
  out.regions.resize(kRegions);
  for (int t = 0; t < kFrames; ++t) {
    for (int b = 0; stride * b + (stride - 1) / 2.0 <= kH - 1; ++b) {
      for (int a = 0; stride * a + (stride - 1) / 2.0 <= kW - 1; ++a) {
        const double u = stride * a + (stride - 1) / 2.0, v = stride * b + (stride - 1) / 2.0;
        const auto gh = Cast(g[t]->camera, g[t]->view, gtris, u, v);
        if (!gh) continue;
        int k = 0;  // the vertex of largest weight, ties to the first (protocol 2.4)
        if (gh->bary[1] > gh->bary[k]) k = 1;
        if (gh->bary[2] > gh->bary[k]) k = 2;
        const uint32_t mask = masks[gtris[gh->tri][k]];
        for (int r = 0; r < kRegions; ++r) out.regions[r].gt += (mask >> r) & 1;
        if (!p[t]) continue;  // a missing predicted frame is uncovered (protocol 2.8)
        const auto ph = Cast(p[t]->camera, p[t]->view, ptris, u, v);
        if (!ph) continue;
        for (int r = 0; r < kRegions; ++r) out.regions[r].both += (mask >> r) & 1;
        const auto gx0 = carried(*g[t], gtris, *gh);  // x'_t: the re-projection, not (u, v)
        const auto px0 = carried(*p[t], ptris, *ph);
        double total = 0;
        int windows = 0;
        for (int h = 1; h <= nh && t + h < kFrames; ++h) {
          if (!p[t + h]) continue;  // protocol 2.9
          const auto gxh = carried(*g[t + h], gtris, *gh);
          const auto pxh = carried(*p[t + h], ptris, *ph);
          if (!gx0 || !px0 || !gxh || !pxh) continue;  // protocol 2.3
          const double e = ((*pxh - *px0) - (*gxh - *gx0)).norm();
          total += e;
          ++windows;
          for (int r = 0; r < kRegions; ++r) {
            if ((mask >> r) & 1) {
              sum[at(t, h, r)] += e;
              ++count[at(t, h, r)];
            }
          }
        }
        if (t == map_frame) {
          if (out.map.empty()) out.map.assign(static_cast<size_t>(kW) * kH, NAN);
          const int cols = static_cast<int>(std::floor((kW - 1 - (stride - 1) / 2.0) / stride)) + 1;
          if (windows > 0) out.map[static_cast<size_t>(b) * cols + a] = total / windows;
        }
      }
    }
  }
  for (int r = 0; r < kRegions; ++r) {
    RefRegion& reg = out.regions[r];
    double bar = 0;
    int used = 0;
    for (int h = 1; h <= nh; ++h) {
      double epe_sum = 0;
      int frames = 0;
      for (int t = 0; t + h < kFrames; ++t) {
        if (count[at(t, h, r)] > 0) {  // EPE_{t:t+h,r} is defined (protocol 2.5)
          epe_sum += sum[at(t, h, r)] / count[at(t, h, r)];
          ++frames;
        }
      }
      reg.frames_per_h.push_back(frames);
      reg.ssme_h.push_back(frames > 0 ? std::optional<double>(epe_sum / frames) : std::nullopt);
      if (frames > 0) {
        bar += epe_sum / frames;
        ++used;
      }
    }
    if (used > 0) reg.ssme = bar / used;
  }
  return out;
}

// ---- The scenes. ----

PinholeCamera GtCamera() {
  PinholeCamera c;
  c.fx = c.fy = 40;
  c.cx = 23.5;
  c.cy = 19.5;
  c.cam_from_world.rotation = Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.cam_from_world.translation = Eigen::Vector3d(0.05, -0.02, 3);
  return c;
}

// Region bits of the GT's vertices: 0 = all but a corner patch (its pixels are in no region),
// 1 = the lower half, 2 = every third vertex (many triangles mix masks: protocol 2.4's vertex
// choice).
std::vector<uint32_t> Masks(const Surface& s) {
  std::vector<uint32_t> m(s.local.size(), 0);
  for (size_t i = 0; i < m.size(); ++i) {
    const Eigen::Vector2d& p = s.local[i];
    if (!(p.x() > 0.7 && p.y() > 0.5)) m[i] |= 1;
    if (p.y() < 0) m[i] |= 2;
    if (i % 3 == 0) m[i] |= 4;
  }
  return m;
}

void Compare(const InMemoryFrameSource& gt, const InMemoryFrameSource& pred,
             const std::vector<uint32_t>& masks, int stride, int threads) {
  constexpr int kNh = 5;  // windows from t = 3 on run past the last frame
  constexpr int kMapFrame = 2;
  SsmeInput input;
  input.gt = &gt;
  input.pred = &pred;
  input.width = kW;
  input.height = kH;
  input.gt_vertex_regions = masks;
  input.regions = {{"all", true}, {"lower", true}, {"thirds", true}};
  SsmeOptions options;
  options.num_windows = kNh;
  options.stride = stride;
  options.min_coverage = 0;
  options.num_threads = threads;
  options.error_map_frames = {kMapFrame};  // that frame takes the general kernel path
  const SsmeSequenceResult got = ComputeSsme(input, options);
  const RefOutput want = Reference(gt, pred, stride, kNh, masks, kMapFrame);

  CHECK(got.missing_frames == std::vector<size_t>{kMissing});
  REQUIRE(got.regions.size() == kRegions);
  for (int r = 0; r < kRegions; ++r) {
    INFO("region " << r << ", stride " << stride);
    const SsmeRegionResult& g = got.regions[r];
    const RefRegion& w = want.regions[r];
    REQUIRE(w.gt > 100);  // non-trivial scenes: every region has pixels, most of them covered
    REQUIRE(w.both > w.gt / 2);
    CHECK(g.gt_pixels == w.gt);
    CHECK(g.both_pixels == w.both);
    CHECK(g.coverage == Approx(static_cast<double>(w.both) / w.gt).epsilon(1e-15));
    CHECK(g.frames_per_h == w.frames_per_h);
    REQUIRE(g.ssme_h.size() == w.ssme_h.size());
    for (size_t h = 0; h < w.ssme_h.size(); ++h) {
      INFO("h = " << h + 1);
      REQUIRE(g.ssme_h[h].has_value() == w.ssme_h[h].has_value());
      if (w.ssme_h[h]) CHECK(*g.ssme_h[h] == Approx(*w.ssme_h[h]).epsilon(1e-5).margin(1e-6));
    }
    REQUIRE(w.ssme.has_value());
    REQUIRE(g.ssme.has_value());
    CHECK(*w.ssme > 0.05);  // the prediction's motion really differs from the GT's
    CHECK(*g.ssme == Approx(*w.ssme).epsilon(1e-5).margin(1e-6));
    CHECK(g.windows_used == kNh);
  }
  REQUIRE(got.error_maps.size() == 1);
  const ErrorMap& map = got.error_maps[0];
  REQUIRE(static_cast<size_t>(map.width) * map.height <= want.map.size());
  int compared = 0;
  for (size_t i = 0; i < static_cast<size_t>(map.width) * map.height; ++i) {
    INFO("error map sample " << i);
    REQUIRE(std::isnan(map.mean_epe[i]) == std::isnan(want.map[i]));
    if (!std::isnan(want.map[i])) {
      CHECK(map.mean_epe[i] == Approx(want.map[i]).epsilon(1e-4).margin(1e-5));
      ++compared;
    }
  }
  CHECK(compared > 40);
}

// The GT surface (motion k = 1) under `gt_camera` against the prediction `ps` (motion k, per-frame
// cameras, its own world frame, frame kMissing left out), once per (stride, threads).
void CompareWithGt(const Camera& gt_camera, const Surface& ps, double k,
                   const std::vector<Camera>& pred_cameras,
                   const Eigen::Matrix3d& pred_world_from_local,
                   std::initializer_list<std::pair<int, int>> runs) {
  const Surface gs = MakeSurface(11, 9, -1.2, 1.2, -1.0, 1.0, false);
  const auto gt = MakeSource(gs, 1.0, std::vector<Camera>(kFrames, gt_camera),
                             Eigen::Matrix3d::Identity(), false);
  const auto pred = MakeSource(ps, k, pred_cameras, pred_world_from_local, true);
  const std::vector<uint32_t> masks = Masks(gs);
  for (const auto& [stride, threads] : runs) Compare(gt, pred, masks, stride, threads);
}

TEST_CASE("SSME equals a brute-force evaluation of protocol 2: perspective prediction, own pose",
          "[ssme]") {
  const Surface ps = MakeSurface(9, 7, -1.0, 1.1, -0.9, 0.9, true);
  // The prediction's own world frame and camera: the same view of the surface, other numbers.
  const Eigen::Matrix3d world_from_local =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  PinholeCamera pc = GtCamera();
  pc.fx = pc.fy = 42;
  pc.cam_from_world.rotation = GtCamera().cam_from_world.rotation * world_from_local.transpose();
  pc.cam_from_world.translation = Eigen::Vector3d(0.03, 0.01, 3.1);
  std::vector<Camera> pred_cameras;
  for (int t = 0; t < kFrames; ++t) {  // per-frame cameras (protocol 2: the prediction's frame t)
    PinholeCamera c = pc;
    c.cam_from_world.translation.x() += 0.01 * t;
    pred_cameras.push_back(c);
  }
  CompareWithGt(GtCamera(), ps, 1.6, pred_cameras, world_from_local, {{1, 2}, {2, 1}});
}

TEST_CASE("SSME equals a brute-force evaluation of protocol 2: distorted cameras", "[ssme]") {
  const Surface ps = MakeSurface(9, 8, -1.1, 1.15, -0.95, 1.0, true);
  PinholeCamera gc = GtCamera();
  gc.fx = gc.fy = 52;  // the surface reaches the corners, where the distortion is largest
  gc.distortion.coeffs = {-0.12, 0.03, 0.002, -0.001, -0.004, 0, 0, 0};
  PinholeCamera pc = gc;
  pc.distortion.coeffs = {0.05, -0.01, -0.001, 0.0015, 0, 0.01, 0, 0};
  pc.cam_from_world.translation.z() += 0.05;
  CompareWithGt(gc, ps, 1.3, std::vector<Camera>(kFrames, pc), Eigen::Matrix3d::Identity(),
                {{1, 2}, {2, 2}});
}

TEST_CASE("SSME equals a brute-force evaluation of protocol 2: orthographic prediction", "[ssme]") {
  const Surface ps = MakeSurface(10, 8, -1.1, 1.0, -0.95, 0.9, true);
  // Screen-space vertices: (u, v, depth) = A X + b, about 13 pixels per world unit.
  OrthographicCamera oc;
  oc.A = 13.0 * Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  oc.b = Eigen::Vector3d(23.0, 19.8, 5);
  CompareWithGt(GtCamera(), ps, 0.7, std::vector<Camera>(kFrames, oc), Eigen::Matrix3d::Identity(),
                {{1, 2}, {3, 2}});
}

}  // namespace
}  // namespace ssme::spec_reference
