#include "core/camera.h"

#include <catch2/catch.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "core/opencv_calib3d_shim.h"

namespace ssme {
namespace {

PinholeCamera MakeCamera(const std::array<double, 8>& dist) {
  PinholeCamera cam;
  cam.fx = 7000.5;
  cam.fy = 6990.25;
  cam.cx = 667.3;
  cam.cy = 1023.8;
  cam.distortion.coeffs = dist;
  cam.cam_from_world.rotation =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, -0.1).normalized()).toRotationMatrix();
  cam.cam_from_world.translation = {12.0, -30.0, 1000.0};
  return cam;
}

const std::array<double, 8> kMultifaceLike = {-0.12, 0.35, 1e-3, -5e-4, -0.8, 0, 0, 0};
const std::array<double, 8> kRational = {0.05, -0.02, 2e-4, 1e-4, 0.01, 0.02, -0.01, 0.005};

// Random points in front of the camera, filling roughly a 1334 x 2048 image.
std::vector<Eigen::Vector3d> RandomWorldPoints(const PinholeCamera& cam, int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-95, 95), uy(-146, 146), uz(800, 1200);
  const Rigid3d world_from_cam = cam.cam_from_world.Inverse();
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double z = uz(rng);
    points.push_back(world_from_cam * Eigen::Vector3d(ux(rng) * z / 1000, uy(rng) * z / 1000, z));
  }
  return points;
}

std::vector<cv::Point2d> OpenCvProject(const PinholeCamera& cam,
                                       const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> object;
  for (const auto& p : points) object.emplace_back(p.x(), p.y(), p.z());
  cv::Mat rvec, K, tvec;
  const Eigen::AngleAxisd axis_angle(cam.cam_from_world.rotation);
  cv::eigen2cv(Eigen::Vector3d(axis_angle.angle() * axis_angle.axis()), rvec);
  cv::eigen2cv(cam.K(), K);
  cv::eigen2cv(cam.cam_from_world.translation, tvec);
  std::vector<double> dist(cam.distortion.coeffs.begin(), cam.distortion.coeffs.end());
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, rvec, tvec, K, dist, image);
  return image;
}

TEST_CASE("pinhole projection matches cv::projectPoints", "[camera]") {
  for (const auto& dist : {std::array<double, 8>{}, kMultifaceLike, kRational}) {
    const PinholeCamera cam = MakeCamera(dist);
    const auto points = RandomWorldPoints(cam, 2000);
    const auto reference = OpenCvProject(cam, points);
    double max_diff = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d uv;
      REQUIRE(cam.Project(points[i], &uv));
      max_diff = std::max(max_diff, (uv - Eigen::Vector2d(reference[i].x, reference[i].y)).norm());
    }
    CAPTURE(dist[0], dist[4]);
    CHECK(max_diff < 1e-6);
  }
}

TEST_CASE("pixel -> ray -> projection returns the pixel", "[camera]") {
  for (const auto& dist : {std::array<double, 8>{}, kMultifaceLike, kRational}) {
    PinholeCamera cam = MakeCamera(dist);
    double max_diff = 0;
    for (double v = 0; v < 2048; v += 37.3) {
      for (double u = 0; u < 1334; u += 29.1) {
        Eigen::Vector3d dir;
        REQUIRE(cam.ViewRay({u, v}, &dir));
        Eigen::Vector2d back;
        REQUIRE(cam.ProjectView(dir * 950.0, &back));
        max_diff = std::max(max_diff, (back - Eigen::Vector2d(u, v)).norm());
      }
    }
    CHECK(max_diff < 1e-6);
  }
}

TEST_CASE("undistortion agrees with cv::undistortPoints run to convergence", "[camera]") {
  const PinholeCamera cam = MakeCamera(kMultifaceLike);
  std::vector<cv::Point2d> pixels, normalized;
  for (double u = 0; u < 1334; u += 133) pixels.emplace_back(u, 0.7 * u + 300);
  cv::Mat K;
  cv::eigen2cv(cam.K(), K);
  std::vector<double> dist(cam.distortion.coeffs.begin(), cam.distortion.coeffs.end());
  cv::undistortPoints(pixels, normalized, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 0));
  for (size_t i = 0; i < pixels.size(); ++i) {
    Eigen::Vector3d dir;
    REQUIRE(cam.ViewRay({pixels[i].x, pixels[i].y}, &dir));
    CHECK(dir.x() == Approx(normalized[i].x).margin(1e-9));
    CHECK(dir.y() == Approx(normalized[i].y).margin(1e-9));
  }
}

TEST_CASE("points at or behind the camera have no projection", "[camera]") {
  const PinholeCamera cam = MakeCamera({});
  Eigen::Vector2d uv;
  CHECK_FALSE(cam.ProjectView({0.1, 0.2, 0.0}, &uv));
  CHECK_FALSE(cam.ProjectView({0.1, 0.2, -5.0}, &uv));
  CHECK(cam.ProjectView({0.0, 0.0, 5.0}, &uv));
  CHECK(uv.x() == Approx(cam.cx));
}

TEST_CASE("undistortion that cannot converge is reported", "[camera]") {
  PinholeCamera cam = MakeCamera({-2.0, 0, 0, 0, 0, 0, 0, 0});
  // With k1 = -2 the distortion folds over at r^2 = 1/6; a distorted radius beyond its maximum
  // (about 0.27) has no undistorted preimage.
  Eigen::Vector3d dir;
  CHECK_FALSE(cam.ViewRay({cam.cx + 0.5 * cam.fx, cam.cy}, &dir));
  CHECK(cam.ViewRay({cam.cx + 0.1 * cam.fx, cam.cy}, &dir));
}

TEST_CASE("orthographic camera maps through screen_from_world", "[camera]") {
  OrthographicCamera cam;
  cam.A << 2, 0, 0, 0, -2, 0, 0, 0, -2;
  cam.b = {100, 200, 0};
  Camera camera = cam;
  const Eigen::Vector3d view = ToView(camera, {1, 2, 3});
  CHECK(view.isApprox(Eigen::Vector3d(102, 196, -6)));
  Eigen::Vector2d uv;
  REQUIRE(ProjectView(camera, view, &uv));
  CHECK(uv.isApprox(Eigen::Vector2d(102, 196)));
  CHECK(IsOrthographic(camera));
}

}  // namespace
}  // namespace ssme
