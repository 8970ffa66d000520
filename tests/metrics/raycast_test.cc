// Ray casting against analytic ray-triangle intersections.

#include "metrics/raycast.h"

#include <catch2/catch.hpp>
#include <cmath>

namespace ssme {
namespace {

// Moller-Trumbore in double: the ray parameter and (u, v) weights of v1, v2, or false.
bool Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
               const Eigen::Vector3d& b, const Eigen::Vector3d& c, double* t, double* u,
               double* v) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-15) return false;
  const Eigen::Vector3d s = o - a, q = s.cross(e1);
  *u = s.dot(p) / det;
  *v = d.dot(q) / det;
  *t = e2.dot(q) / det;
  return *u >= 0 && *v >= 0 && *u + *v <= 1 && *t > 0;
}

struct Scene {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;
};

// Two overlapping triangles at different depths (opposite windings) and a small far one.
Scene TestScene() {
  Scene s;
  s.vertices = {{-2, -1.5, 10}, {2.5, -1, 10.5}, {0, 2, 9.5},   // near, CCW
                {-1, -1, 14},   {1, 3, 13},      {3, -2, 12},   // far, CW
                {-4, 1, 20},    {-3.5, 2, 20},   {-3, 1, 21}};  // far, small
  s.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  return s;
}

// Reference nearest hit of a ray in double.
RayHit Reference(const Scene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 double* min_edge) {
  RayHit best;
  double best_t = INFINITY;
  *min_edge = INFINITY;
  for (uint32_t i = 0; i < s.triangles.size(); ++i) {
    double t = 0, u = 0, v = 0;
    const auto& tri = s.triangles[i];
    const bool hit =
        Intersect(o, d, s.vertices[tri[0]].cast<double>(), s.vertices[tri[1]].cast<double>(),
                  s.vertices[tri[2]].cast<double>(), &t, &u, &v);
    *min_edge = std::min(*min_edge, std::min({std::abs(u), std::abs(v), std::abs(1 - u - v)}));
    if (hit && t < best_t) {
      best_t = t;
      best.prim = i;
      best.u = static_cast<float>(u);
      best.v = static_cast<float>(v);
    }
  }
  return best;
}

// The pinhole camera of the TestScene tests (96 x 72 image).
PinholeCamera TestCamera() {
  PinholeCamera cam;
  cam.fx = 60;
  cam.fy = 55;
  cam.cx = 47.5;
  cam.cy = 35.5;
  return cam;
}

void CompareWithReference(const Scene& s, const Camera& camera, int stride) {
  const SampleGrid grid(96, 72, stride);
  std::vector<RayHit> hits(grid.Size(), RayHit{12345u, -1, -1});  // sentinel
  RayTable table;
  ViewScene scene(s.vertices, s.triangles);
  const CastStats stats = CastRays(scene, camera, grid, &table, 2, &hits);
  CHECK(stats.rays <= grid.Size());
  int checked = 0, hit_count = 0;
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) {
      const Eigen::Vector2d pixel(grid.U(a), grid.V(b));
      Eigen::Vector3d o = Eigen::Vector3d::Zero(), d;
      if (const auto* pin = std::get_if<PinholeCamera>(&camera)) {
        REQUIRE(pin->ViewRay(pixel, &d));
      } else {
        o = Eigen::Vector3d(pixel.x(), pixel.y(), scene.min().z() - 1);
        d = Eigen::Vector3d(0, 0, 1);
      }
      double edge;
      const RayHit ref = Reference(s, o, d, &edge);
      const RayHit& got = stats.rect.Contains(a, b) ? hits[grid.Index(a, b)] : RayHit{};
      if (!stats.rect.Contains(a, b)) {
        // Outside the rect the buffer is untouched and the reference must miss.
        CHECK(hits[grid.Index(a, b)].prim == 12345u);
        CHECK(ref.prim == kNoHit);
        continue;
      }
      if (edge < 1e-4) continue;  // too close to an edge for float rays
      ++checked;
      REQUIRE(got.prim == ref.prim);
      if (ref.prim != kNoHit) {
        ++hit_count;
        CHECK(got.u == Approx(ref.u).margin(1e-4));
        CHECK(got.v == Approx(ref.v).margin(1e-4));
      }
    }
  }
  CHECK(checked > 60 / (stride * stride));
  CHECK(hit_count > 100 / (stride * stride));
}

TEST_CASE("pinhole rays match the analytic nearest hit", "[raycast]") {
  PinholeCamera cam = TestCamera();
  for (int stride : {1, 2, 3}) CompareWithReference(TestScene(), cam, stride);
}

TEST_CASE("distorted pinhole rays match the analytic nearest hit", "[raycast]") {
  PinholeCamera cam = TestCamera();
  cam.distortion.coeffs = {-0.25, 0.05, 0.002, -0.001, 0.01, 0, 0, 0};
  CompareWithReference(TestScene(), cam, 1);
  // The hit point re-projects onto its pixel through the distortion.
  const SampleGrid grid(96, 72, 1);
  Scene s = TestScene();
  ViewScene scene(s.vertices, s.triangles);
  std::vector<RayHit> hits(grid.Size());
  RayTable table;
  CastRays(scene, cam, grid, &table, 1, &hits);
  int n = 0;
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) {
      const RayHit& h = hits[grid.Index(a, b)];
      if (h.prim == kNoHit) continue;
      const auto& tri = s.triangles[h.prim];
      const Eigen::Vector3d p = (1.0 - h.u - h.v) * s.vertices[tri[0]].cast<double>() +
                                h.u * s.vertices[tri[1]].cast<double>() +
                                h.v * s.vertices[tri[2]].cast<double>();
      Eigen::Vector2d px;
      REQUIRE(cam.ProjectView(p, &px));
      CHECK((px - Eigen::Vector2d(a, b)).norm() < 1e-3);
      ++n;
    }
  }
  CHECK(n > 200);
}

TEST_CASE("orthographic rays match the analytic nearest hit", "[raycast]") {
  Scene s;  // screen-space triangles (u, v, depth)
  s.vertices = {{5, 5, 3}, {80, 10, 4}, {30, 60, 2}, {10, 40, -5}, {90, 65, -4}, {60, 2, -6}};
  s.triangles = {{0, 1, 2}, {3, 5, 4}};
  CompareWithReference(s, OrthographicCamera{}, 1);
  CompareWithReference(s, OrthographicCamera{}, 2);
}

TEST_CASE("bounding rect culls rays but keeps every hit", "[raycast]") {
  PinholeCamera cam;
  cam.fx = cam.fy = 100;
  cam.cx = 47.5;
  cam.cy = 35.5;
  Scene s;  // a small triangle: few rays
  s.vertices = {{0, 0, 10}, {1, 0, 10}, {0, 1, 10}};
  s.triangles = {{0, 1, 2}};
  ViewScene scene(s.vertices, s.triangles);
  const SampleGrid grid(96, 72, 1);
  std::vector<RayHit> hits(grid.Size());
  RayTable table;
  const CastStats stats = CastRays(scene, cam, grid, &table, 1, &hits);
  // Projection: u in [47.5, 57.5], v in [35.5, 45.5], widened by one pixel.
  CHECK(stats.rect.a0 == 47);
  CHECK(stats.rect.a1 == 59);
  CHECK(stats.rect.b0 == 35);
  CHECK(stats.rect.b1 == 47);
  CHECK(stats.rays == 12 * 12);
  // A mesh behind the camera: no rays are lost to culling, all miss.
  Scene back = s;
  for (auto& v : back.vertices) v.z() = -10;
  back.vertices[0].z() = 5;  // straddles z = 0: the whole image is cast
  ViewScene straddle(back.vertices, back.triangles);
  const CastStats all = CastRays(straddle, cam, grid, &table, 2, &hits);
  CHECK(all.rays == grid.Size());
}

TEST_CASE("a pixel whose undistortion fails is a miss", "[raycast]") {
  PinholeCamera cam;
  cam.fx = cam.fy = 20;
  cam.cx = cam.cy = 10;
  cam.distortion.coeffs = {-1.5, 0, 0, 0, 0, 0, 0, 0};  // folds over beyond r ~ 0.47
  Scene s;                                              // a huge plane in front of the camera
  s.vertices = {{-100, -100, 1}, {100, -100, 1}, {0, 200, 1}};
  s.triangles = {{0, 1, 2}};
  ViewScene scene(s.vertices, s.triangles);
  const SampleGrid grid(21, 21, 1);
  std::vector<RayHit> hits(grid.Size());
  RayTable table;
  CastRays(scene, cam, grid, &table, 1, &hits);
  int misses = 0;
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) {
      Eigen::Vector3d d;
      const bool ok = cam.ViewRay({double(a), double(b)}, &d);
      CHECK((hits[grid.Index(a, b)].prim != kNoHit) == ok);
      misses += !ok;
    }
  }
  CHECK(misses > 0);
  CHECK(hits[grid.Index(10, 10)].prim == 0);
}

bool SameHit(const RayHit& x, const RayHit& y) {
  return x.prim == y.prim && x.u == y.u && x.v == y.v;
}

// CastGtAndPrediction against two separate CastRays calls: the GT hits are the same, and the
// prediction's are the same where the GT hit, misses elsewhere in the clipped rect, and untouched
// outside it.
// With `wanted` (per GT triangle), only GT hits on wanted triangles get a predicted ray.
void ComparePairWithSeparateCasts(const Scene& gt_mesh, const Camera& gt_cam,
                                  const Scene& pred_mesh, const Camera& pred_cam,
                                  const std::vector<uint8_t>& wanted = {}) {
  const SampleGrid grid(96, 72, 1);
  const RayHit sentinel{12345u, -1, -1};
  const ViewScene gt_scene(gt_mesh.vertices, gt_mesh.triangles);
  const ViewScene pred_scene(pred_mesh.vertices, pred_mesh.triangles);
  RayTable t1, t2, t3, t4;
  std::vector<RayHit> gt_ref(grid.Size(), sentinel), pred_ref(grid.Size(), sentinel);
  const CastStats gs = CastRays(gt_scene, gt_cam, grid, &t1, 1, &gt_ref);
  const CastStats ps = CastRays(pred_scene, pred_cam, grid, &t2, 1, &pred_ref);
  std::vector<RayHit> gt_hits(grid.Size(), sentinel), pred_hits(grid.Size(), sentinel);
  const PairCastStats pair =
      CastGtAndPrediction(CastTarget{&gt_scene, &gt_cam, &t3, &gt_hits},
                          CastTarget{&pred_scene, &pred_cam, &t4, &pred_hits}, grid, 2,
                          wanted.empty() ? nullptr : wanted.data());
  CHECK(pair.gt.rays == gs.rays);
  CHECK(pair.gt.rect.a0 == gs.rect.a0);
  CHECK(pair.gt.rect.b1 == gs.rect.b1);
  const SampleRect& pr = pair.pred.rect;
  CHECK(pr.a0 == std::max(gs.rect.a0, ps.rect.a0));
  CHECK(pr.a1 == std::min(gs.rect.a1, ps.rect.a1));
  CHECK(pr.b0 == std::max(gs.rect.b0, ps.rect.b0));
  CHECK(pr.b1 == std::min(gs.rect.b1, ps.rect.b1));
  uint64_t gt_hit_in_pred_rect = 0;
  int both = 0;
  for (int b = 0; b < grid.rows; ++b) {
    for (int a = 0; a < grid.cols; ++a) {
      const size_t i = grid.Index(a, b);
      REQUIRE(SameHit(gt_hits[i], gt_ref[i]));
      const bool gt_hit = gs.rect.Contains(a, b) && gt_ref[i].prim != kNoHit &&
                          (wanted.empty() || wanted[gt_ref[i].prim] != 0);
      if (!pr.Contains(a, b)) {
        CHECK(SameHit(pred_hits[i], sentinel));
      } else if (gt_hit) {
        ++gt_hit_in_pred_rect;
        REQUIRE(SameHit(pred_hits[i], pred_ref[i]));
        both += pred_ref[i].prim != kNoHit;
      } else {
        CHECK(pred_hits[i].prim == kNoHit);
      }
    }
  }
  // Undistorted or orthographic: every such sample gets a ray. Distorted: not those outside the
  // prediction's normalized box, whose hits are then misses (checked above).
  const bool distorted = std::holds_alternative<PinholeCamera>(pred_cam) &&
                         !std::get<PinholeCamera>(pred_cam).distortion.IsZero();
  if (distorted) {
    CHECK(pair.pred.rays <= gt_hit_in_pred_rect);
    CHECK(pair.pred.rays > 0);
  } else {
    CHECK(pair.pred.rays == gt_hit_in_pred_rect);
  }
  CHECK(both > 20);

  // PairCast in bands of 5 rows from row 3 (not aligned with the 8x8 tiles), each into its own
  // band buffer: the same hits inside the rects, the same rays.
  const PairCast cast(CastTarget{&gt_scene, &gt_cam, &t3, nullptr},
                      CastTarget{&pred_scene, &pred_cam, &t4, nullptr}, grid, 2,
                      wanted.empty() ? nullptr : wanted.data());
  CHECK(cast.gt_rect().b0 == pair.gt.rect.b0);
  CHECK(cast.pred_rect().a1 == pr.a1);
  const PairCast::StreamsPtr streams = cast.NewStreams();
  uint64_t band_rays[2] = {0, 0};
  std::vector<RayHit> gt_band(5 * grid.cols), pred_band(5 * grid.cols);
  for (int row0 = 3 - 5; row0 < grid.rows; row0 += 5) {
    std::fill(gt_band.begin(), gt_band.end(), sentinel);
    std::fill(pred_band.begin(), pred_band.end(), sentinel);
    cast.CastRows(row0, row0 + 5, streams.get(), gt_band.data(), pred_band.data(), band_rays);
    for (int b = std::max(row0, 0); b < row0 + 5 && b < grid.rows; ++b) {
      for (int a = 0; a < grid.cols; ++a) {
        const RayHit& g = gt_band[(b - row0) * grid.cols + a];
        const RayHit& p = pred_band[(b - row0) * grid.cols + a];
        const size_t i = grid.Index(a, b);
        REQUIRE(SameHit(g, pair.gt.rect.Contains(a, b) ? gt_hits[i] : sentinel));
        REQUIRE(SameHit(p, pr.Contains(a, b) ? pred_hits[i] : sentinel));
      }
    }
  }
  CHECK(band_rays[0] == pair.gt.rays);
  CHECK(band_rays[1] == pair.pred.rays);

  // Without a prediction only the GT is cast.
  std::vector<RayHit> untouched(grid.Size(), sentinel);
  const PairCastStats alone =
      CastGtAndPrediction(CastTarget{&gt_scene, &gt_cam, &t3, &gt_hits},
                          CastTarget{nullptr, &pred_cam, &t4, &untouched}, grid, 2);
  CHECK(alone.gt.rays == gs.rays);
  CHECK(alone.pred.rays == 0);
  CHECK(alone.pred.rect.Empty());
  CHECK(SameHit(untouched[grid.Index(48, 36)], sentinel));
}

TEST_CASE("the paired cast equals separate casts where the GT hit", "[raycast]") {
  PinholeCamera cam = TestCamera();
  // Prediction: the GT scene moved right and down (partial overlap), same camera.
  Scene moved = TestScene();
  for (auto& v : moved.vertices) v += Eigen::Vector3f(0.8f, 0.5f, 0.3f);
  ComparePairWithSeparateCasts(TestScene(), cam, moved, cam);
  // Only the GT hits on the two far triangles get a predicted ray.
  ComparePairWithSeparateCasts(TestScene(), cam, moved, cam, {0, 1, 1});
  // Prediction in screen space with an orthographic camera: a large triangle and a small one.
  Scene screen;
  screen.vertices = {{30, 10, 3}, {95, 30, 4}, {40, 70, 2}, {0, 0, 1}, {20, 0, 1}, {0, 20, 1}};
  screen.triangles = {{0, 1, 2}, {3, 4, 5}};
  ComparePairWithSeparateCasts(TestScene(), cam, screen, OrthographicCamera{});
  // Distorted cameras (ray directions from the undistortion table, with the box test), also with
  // triangles that get no predicted ray.
  PinholeCamera distorted = cam;
  distorted.distortion.coeffs = {-0.25, 0.05, 0.002, -0.001, 0.01, 0, 0, 0};
  ComparePairWithSeparateCasts(TestScene(), distorted, moved, distorted);
  ComparePairWithSeparateCasts(TestScene(), distorted, moved, distorted, {1, 0, 1});
}

// A 21 x 21 vertex sheet in front of TestCamera, waving and drifting with frame f: every
// triangle moves differently, so a refitted tree differs from a fresh one.
Scene WavingSheet(int f) {
  Scene s;
  const int n = 21;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = -6 + 12.0 * i / (n - 1) + 0.07 * f, y = -5 + 10.0 * j / (n - 1);
      const double z = 10 + 0.8 * std::sin(0.9 * x + 0.3 * f) * std::cos(0.7 * y - 0.1 * f);
      s.vertices.emplace_back(x + 0.05 * std::sin(3.1 * y + f), y, z);
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t k = j * n + i;
      s.triangles.push_back({k, k + 1, k + n});
      s.triangles.push_back({k + 1, k + n + 1, k + n});
    }
  }
  return s;
}

TEST_CASE("a refitted scene casts the hits of a fresh build", "[raycast]") {
  const PinholeCamera cam = TestCamera();
  const SampleGrid grid(96, 72, 1);
  const Scene first = WavingSheet(0);
  TrackedScene tracked(first.triangles);
  int compared = 0, hit = 0;
  for (int f = 0; f < 40; ++f) {
    const Scene s = WavingSheet(f);
    const ViewScene& scene = tracked.Update(s.vertices);
    const ViewScene fresh(s.vertices, s.triangles);
    CHECK(scene.min() == fresh.min());
    CHECK(scene.normalized_max() == fresh.normalized_max());
    RayTable t1, t2;
    std::vector<RayHit> a(grid.Size()), b(grid.Size());
    const CastStats sa = CastRays(scene, cam, grid, &t1, 2, &a);
    const CastStats sb = CastRays(fresh, cam, grid, &t2, 2, &b);
    CHECK(sa.rays == sb.rays);
    for (size_t i = 0; i < a.size(); ++i) {
      REQUIRE(SameHit(a[i], b[i]));
      hit += a[i].prim != kNoHit;
    }
    ++compared;
  }
  CHECK(compared == 40);
  CHECK(hit > 40 * 3000);
  // Builds on frames 0, 16 and 32 (TrackedScene::kRebuildFrames), refits on the others.
  CHECK(tracked.builds() == 3);
  CHECK(tracked.refits() == 37);
}

TEST_CASE("a tracked scene rebuilds after a collapsed frame", "[raycast]") {
  Scene s = WavingSheet(0);
  const std::vector<Eigen::Vector3f> sheet = s.vertices;
  TrackedScene tracked(s.triangles);
  std::vector<Eigen::Vector3f> collapsed(sheet.size(), Eigen::Vector3f(0.5f, 0.25f, 10));
  collapsed[7].x() += 1e-3f;  // a tree built here is no tree for the sheet
  tracked.Update(collapsed);
  tracked.Update(sheet);  // extent grew far beyond 2x: a build, not a refit
  CHECK(tracked.builds() == 2);
  CHECK(tracked.refits() == 0);
  std::vector<Eigen::Vector3f> moved = sheet;
  for (auto& v : moved) v *= 1.5f;  // 1.5x: refitted
  tracked.Update(moved);
  CHECK(tracked.builds() == 2);
  CHECK(tracked.refits() == 1);
  for (auto& v : moved) v.z() = 10;  // flat: the z extent shrank to 0, so a build
  tracked.Update(moved);
  CHECK(tracked.builds() == 3);
}

TEST_CASE("refitting checks its use", "[raycast]") {
  const Scene s = WavingSheet(0);
  ViewScene fixed(s.vertices, s.triangles);
  CHECK_THROWS_AS(fixed.Refit(s.vertices), std::logic_error);
  ViewScene refittable(s.vertices, s.triangles, ViewScene::Updates::kRefit);
  std::vector<Eigen::Vector3f> fewer(s.vertices.begin(), s.vertices.end() - 1);
  CHECK_THROWS_AS(refittable.Refit(fewer), std::invalid_argument);
}

}  // namespace
}  // namespace ssme
