// The adapters' camera conventions as functions (adapters/camera_conventions.h), on numbers whose
// answers follow from protocol 5.8-5.10 by hand.

#include "adapters/camera_conventions.h"

#include <catch2/catch.hpp>

#include "core/error.h"

namespace ssme {
namespace {

TEST_CASE("Screen conventions flip y and depth as protocol 5.9 states") {
  const Eigen::Vector3f v(3.5f, 10.25f, 5.0f);
  const ScreenConvention h = MakeScreenConvention("H", "larger-is-closer", 100, "w");
  CHECK(h.Apply(v) == Eigen::Vector3f(3.5f, 89.75f, -5.0f));
  const ScreenConvention h1 = MakeScreenConvention("H-1", "larger-is-closer", 100, "w");
  CHECK(h1.Apply(v) == Eigen::Vector3f(3.5f, 88.75f, -5.0f));
  const ScreenConvention none = MakeScreenConvention("none", "smaller-is-closer", 100, "w");
  CHECK(none.Apply(v) == v);
  CHECK_THROWS_MATCHES(MakeScreenConvention("h", "larger-is-closer", 100, "cfg"), InputError,
                       Catch::Message("cfg: y_flip must be \"none\", \"H\" (3DDFA-V2) or \"H-1\" "
                                      "(PRNet), not \"h\""));
  CHECK_THROWS_MATCHES(MakeScreenConvention("H", "closer", 100, "cfg"), InputError,
                       Catch::Message("cfg: depth must be \"larger-is-closer\" or "
                                      "\"smaller-is-closer\", not \"closer\""));
}

TEST_CASE("A pinhole camera of a rescaled image is folded into GT pixels (protocol 5.8)") {
  PinholeCamera camera;
  camera.fx = 400;
  camera.fy = 300;
  camera.cx = 49.5;
  camera.cy = 24.5;
  camera.cam_from_world.translation = Eigen::Vector3d(1, -2, 500);
  const Eigen::Vector3d x(10, 20, 30);
  Eigen::Vector2d small, large;
  REQUIRE(camera.Project(x, &small));
  // The prediction's image is 100 x 50, the GT's 300 x 200: u = (u_p + 0.5) 3 - 0.5,
  // v = (v_p + 0.5) 4 - 0.5.
  const PinholeCamera folded = PinholeInGtPixels(camera, 100, 50, 300, 200);
  REQUIRE(folded.Project(x, &large));
  CHECK(large.x() == Approx((small.x() + 0.5) * 3 - 0.5).epsilon(1e-12));
  CHECK(large.y() == Approx((small.y() + 0.5) * 4 - 0.5).epsilon(1e-12));
  const PinholeCamera same = PinholeInGtPixels(camera, 300, 200, 300, 200);
  CHECK(same.fx == camera.fx);
  CHECK(same.cx == camera.cx);
  CHECK(same.cy == camera.cy);
}

TEST_CASE("The checked ortho_crop camera refuses what the adapter refuses (protocol 5.10)") {
  const Eigen::Matrix3d tform = Eigen::Vector3d(2, 2, 1).asDiagonal();
  const OrthographicCamera checked = CheckedOrthoCropCamera(4, 0.1, -0.2, tform, 224, 1, "w");
  const OrthographicCamera plain = OrthoCropCamera(4, 0.1, -0.2, tform, 224, 1);
  CHECK(checked.A == plain.A);
  CHECK(checked.b == plain.b);
  // X = 0 maps to crop pixel c = 112 (s tx + 1, 1 - s ty) and image pixel c / 2.
  Eigen::Vector2d pixel;
  REQUIRE(checked.Project(Eigen::Vector3d::Zero(), &pixel));
  CHECK(pixel.x() == Approx(56 * 1.4));
  CHECK(pixel.y() == Approx(56 * 1.8));
  CHECK_THROWS_MATCHES(CheckedOrthoCropCamera(0, 0, 0, tform, 224, 1, "f"), InputError,
                       Catch::Message("f.cam: scale s = 0 must be positive"));
  CHECK_THROWS_MATCHES(CheckedOrthoCropCamera(1, 0, 0, tform, -1, 1, "f"), InputError,
                       Catch::Message("f: crop_size must be positive"));
  CHECK_THROWS_MATCHES(CheckedOrthoCropCamera(1, 0, 0, tform, 224, 0, "f"), InputError,
                       Catch::Message("f: prescale must be positive"));
  CHECK_THROWS_MATCHES(CheckedOrthoCropCamera(1, NAN, 0, tform, 224, 1, "f"), InputError,
                       Catch::Message("f.cam: non-finite number"));
  Eigen::Matrix3d projective = tform;
  projective(2, 0) = 0.5;
  CHECK_THROWS_WITH(CheckedOrthoCropCamera(1, 0, 0, projective, 224, 1, "f"),
                    Catch::StartsWith("f.tform: last row is [0.5, 0, 1], not [0, 0, 1]"));
}

}  // namespace
}  // namespace ssme
