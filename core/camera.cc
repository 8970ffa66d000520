#include "core/camera.h"

#include <fmt/format.h>

#include <cmath>

namespace ssme {

Rigid3d Rigid3d::Inverse() const {
  Rigid3d inv;
  inv.rotation = rotation.transpose();
  inv.translation = -(inv.rotation * translation);
  return inv;
}

bool Distortion::IsZero() const {
  for (double c : coeffs) {
    if (c != 0.0) return false;
  }
  return true;
}

Eigen::Vector2d Distortion::Apply(const Eigen::Vector2d& p) const {
  const auto& [k1, k2, p1, p2, k3, k4, k5, k6] = coeffs;
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

bool Distortion::Invert(const Eigen::Vector2d& distorted, Eigen::Vector2d* undistorted) const {
  if (IsZero()) {
    *undistorted = distorted;
    return true;
  }
  constexpr int kMaxIterations = 50;
  constexpr double kTolerance = 1e-12;
  constexpr double kStep = 1e-7;
  Eigen::Vector2d x = distorted;
  for (int it = 0; it < kMaxIterations; ++it) {
    const Eigen::Vector2d residual = Apply(x) - distorted;
    if (residual.norm() <= kTolerance) {
      *undistorted = x;
      return true;
    }
    // Central-difference Jacobian: the distortion is smooth and this keeps the rational model's
    // derivative out of the code.
    Eigen::Matrix2d J;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[k] = kStep;
      J.col(k) = (Apply(x + d) - Apply(x - d)) / (2 * kStep);
    }
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    x -= J.inverse() * residual;
    if (!x.allFinite() || x.norm() > 1e6) return false;
  }
  const Eigen::Vector2d residual = Apply(x) - distorted;
  if (residual.norm() <= kTolerance) {
    *undistorted = x;
    return true;
  }
  return false;
}

bool PinholeCamera::ProjectView(const Eigen::Vector3d& x_cam, Eigen::Vector2d* pixel) const {
  if (!(x_cam.z() > 0)) return false;
  Eigen::Vector2d n(x_cam.x() / x_cam.z(), x_cam.y() / x_cam.z());
  if (!distortion.IsZero()) n = distortion.Apply(n);
  *pixel = {fx * n.x() + cx, fy * n.y() + cy};
  return true;
}

bool PinholeCamera::Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* pixel) const {
  return ProjectView(cam_from_world * x_world, pixel);
}

bool PinholeCamera::ViewRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* direction) const {
  const Eigen::Vector2d distorted((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  Eigen::Vector2d n;
  if (!distortion.Invert(distorted, &n)) return false;
  *direction = {n.x(), n.y(), 1.0};
  return true;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

bool OrthographicCamera::Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* pixel) const {
  *pixel = ToView(x_world).head<2>();
  return true;
}

Eigen::Vector3d ToView(const Camera& camera, const Eigen::Vector3d& x_world) {
  if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
    return pinhole->cam_from_world * x_world;
  }
  return std::get<OrthographicCamera>(camera).ToView(x_world);
}

bool ProjectView(const Camera& camera, const Eigen::Vector3d& x_view, Eigen::Vector2d* pixel) {
  if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
    return pinhole->ProjectView(x_view, pixel);
  }
  *pixel = x_view.head<2>();
  return true;
}

bool IsOrthographic(const Camera& camera) {
  return std::holds_alternative<OrthographicCamera>(camera);
}

namespace {

std::string PositiveUpTo(const char* name, double value, double high, const char* unit) {
  if (std::isfinite(value) && value > 0 && value <= high) return "";
  return fmt::format("{} = {} is outside (0, {}] {}", name, value, high, unit);
}

// `values` must be finite and at most `high` in magnitude.
template <class Derived>
std::string MagnitudeUpTo(const char* name, const Eigen::MatrixBase<Derived>& values, double high,
                          const char* unit) {
  if (!values.allFinite()) return fmt::format("{} has non-finite numbers", name);
  const double largest = values.cwiseAbs().maxCoeff();
  if (largest <= high) return "";
  return fmt::format("{} has a value of magnitude {}, beyond {} {}", name, largest, high, unit);
}

std::string FirstProblem(std::initializer_list<std::string> problems) {
  for (const std::string& problem : problems) {
    if (!problem.empty()) return problem;
  }
  return "";
}

}  // namespace

std::string CameraRangeProblem(const Camera& camera) {
  if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
    const Eigen::Map<const Eigen::Matrix<double, 8, 1>> dist(pinhole->distortion.coeffs.data());
    return FirstProblem(
        {PositiveUpTo("fx", pinhole->fx, kMaxCameraPixels, "px"),
         PositiveUpTo("fy", pinhole->fy, kMaxCameraPixels, "px"),
         MagnitudeUpTo("(cx, cy)", Eigen::Vector2d(pinhole->cx, pinhole->cy), kMaxCameraPixels,
                       "px"),
         MagnitudeUpTo("R", pinhole->cam_from_world.rotation, 1.0 + 1e-3, ""),
         MagnitudeUpTo("t", pinhole->cam_from_world.translation, kMaxCameraTranslation, "mm"),
         MagnitudeUpTo("the distortion", dist, kMaxDistortionCoefficient, "")});
  }
  const auto& ortho = std::get<OrthographicCamera>(camera);
  const std::string problem =
      FirstProblem({MagnitudeUpTo("A", ortho.A, kMaxCameraPixels, "px per unit"),
                    MagnitudeUpTo("b", ortho.b, kMaxCameraTranslation, "px")});
  if (!problem.empty()) return problem;
  if (!(std::abs(ortho.A.determinant()) > 0)) return "A is singular";
  return "";
}

}  // namespace ssme
