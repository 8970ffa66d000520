// The GT render of the error-map figures (metrics/gt_render.h) on analytic scenes: a plane facing
// a pinhole camera (shade = 0.2 + 0.8 / |(x', y', 1)|), a tilted plane under an orthographic one
// (shade = 0.2 + 0.8 cos(tilt) everywhere), and the face box of a half-labelled plane.

#include "metrics/gt_render.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"

namespace ssme {
namespace {

// The square [-s, s]^2 at depth z as two triangles.
MeshFrame Square(double s, double z, const Camera& camera) {
  MeshFrame frame;
  frame.vertices = {{float(-s), float(-s), float(z)},
                    {float(s), float(-s), float(z)},
                    {float(s), float(s), float(z)},
                    {float(-s), float(s), float(z)}};
  frame.camera = camera;
  return frame;
}

const std::vector<Triangle> kSquareTriangles = {{0, 1, 2}, {0, 2, 3}};

PinholeCamera TestPinhole() {
  PinholeCamera camera;
  camera.fx = camera.fy = 20;
  camera.cx = 19.5;
  camera.cy = 14.5;
  return camera;
}

}  // namespace

TEST_CASE("GT render: a plane facing a pinhole camera is lit by the cosine of the view ray") {
  const PinholeCamera camera = TestPinhole();
  const SampleGrid grid(40, 30, 1);
  // The square covers the whole image at depth 5 (it spans +-1.2 in x/z, the image +-1).
  const GtRender render =
      RenderGt(Square(6, 5, camera), kSquareTriangles, std::vector<uint32_t>(4, 1), 1, grid, 1);
  REQUIRE(render.width == 40);
  REQUIRE(render.height == 30);
  for (int b = 0; b < grid.rows; b += 7) {
    for (int a = 0; a < grid.cols; a += 5) {
      const double x = (grid.U(a) - camera.cx) / camera.fx, y = (grid.V(b) - camera.cy) / camera.fy;
      const double expected = 0.2 + 0.8 / std::sqrt(x * x + y * y + 1);
      INFO("sample " << a << ", " << b);
      CHECK(render.shade[grid.Index(a, b)] == Approx(expected).epsilon(1e-5));
    }
  }
  CHECK(render.face_box.a0 == 0);
  CHECK(render.face_box.a1 == 40);
  CHECK(render.face_box.b0 == 0);
  CHECK(render.face_box.b1 == 30);
}

TEST_CASE("GT render: misses are NaN, the box holds the labelled samples only") {
  PinholeCamera camera = TestPinhole();
  camera.cx = 19.3;  // off the samples' grid, so no sample lies on a triangle edge or a tie
  camera.cy = 14.4;
  const SampleGrid grid(40, 30, 1);
  // A square of half-size 0.5 at depth 5: sample (a, b) sees (x, y) / 0.5 = ((a - 19.3) / 2,
  // (b - 14.4) / 2), so a in 18..21 and b in 13..16 hit. Its left vertices (0, 3) are in the
  // face region (bit 2), the right ones in another (bit 1).
  const GtRender render =
      RenderGt(Square(0.5, 5, camera), kSquareTriangles, {2, 1, 1, 2}, 2, grid, 2);
  CHECK(std::isnan(render.shade[grid.Index(0, 0)]));
  CHECK(std::isnan(render.shade[grid.Index(22, 14)]));
  CHECK_FALSE(std::isnan(render.shade[grid.Index(21, 16)]));
  CHECK(render.shade[grid.Index(19, 14)] > 0.99f);
  // A sample is in the face where a left vertex weighs most of its triangle's three (protocol
  // 2.4): x / 0.5 = -0.65 and -0.15 (a = 18, 19) in every row, none of a = 20, 21 (0.35, 0.85).
  CHECK(render.face_box.a0 == 18);
  CHECK(render.face_box.a1 == 20);
  CHECK(render.face_box.b0 == 13);
  CHECK(render.face_box.b1 == 17);
  // No region asked for: no box.
  CHECK(RenderGt(Square(0.5, 5, camera), kSquareTriangles, {2, 1, 1, 2}, 4, grid, 1)
            .face_box.Empty());
}

TEST_CASE("GT render: a tilted plane under an orthographic camera has one shade") {
  OrthographicCamera camera;  // screen = world: view along +z
  const double tilt = 0.6;    // about the x axis
  MeshFrame frame;
  frame.camera = camera;
  for (auto [x, y] : {std::pair{-1.0, -1.0}, {30.0, -1.0}, {30.0, 30.0}, {-1.0, 30.0}}) {
    frame.vertices.push_back({float(x), float(y), float(10 + y * std::tan(tilt))});
  }
  const GtRender render =
      RenderGt(frame, kSquareTriangles, std::vector<uint32_t>(4, 1), 1, SampleGrid(20, 20, 1), 1);
  const double expected = 0.2 + 0.8 * std::cos(tilt);
  for (float shade : render.shade) REQUIRE(shade == Approx(expected).epsilon(1e-5));
}

TEST_CASE("GT render: inconsistent inputs are input errors") {
  const PinholeCamera camera = TestPinhole();
  const SampleGrid grid(8, 8, 1);
  CHECK_THROWS_AS(RenderGt(Square(1, 5, camera), kSquareTriangles, {1, 1}, 1, grid, 1), InputError);
  CHECK_THROWS_AS(
      RenderGt(Square(1, 5, camera), {{0, 1, 7}}, std::vector<uint32_t>(4, 1), 1, grid, 1),
      InputError);
}

}  // namespace ssme
