#pragma once

// Camera models of protocol 1 and 5.
//
// Every camera maps a point of its mesh's frame (world, FLAME space, screen space, ...) to
//   view space: cam_from_world for the pinhole model, screen_from_world for the orthographic one,
// and view space to pixels of the *GT evaluation image* (adapters fold any image rescaling into
// the camera, so the metrics never see a second pixel grid):
//   pinhole:       x_c = R X + t; (x', y') = (x_c/z_c, y_c/z_c); (x'', y'') = distort(x', y');
//                  u = fx x'' + cx, v = fy y'' + cy. No projection when z_c <= 0.
//   orthographic:  (u, v, d) = A X + b; pixel (u, v); d is the depth, smaller is closer.
// The ray of a pixel is the set of view-space points that project onto it:
//   pinhole:       origin 0, direction (x', y', 1) with (x', y') = undistort((u - cx)/fx, (v -
//   cy)/fy); orthographic:  origin (u, v, d) for any d, direction (0, 0, 1).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <variant>

namespace ssme {

// Rigid transform y = R x + t, named by what it maps (COLMAP's cam_from_world).
struct Rigid3d {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Rigid3d Inverse() const;
};

// OpenCV distortion coefficients (k1, k2, p1, p2, k3, k4, k5, k6); unused ones are zero.
// Matches cv::projectPoints' rational model without thin-prism or tilt terms.
struct Distortion {
  std::array<double, 8> coeffs{};

  bool IsZero() const;
  // (x', y') -> (x'', y'') on the normalized image plane.
  Eigen::Vector2d Apply(const Eigen::Vector2d& undistorted) const;
  // Inverse of Apply by Newton's method started at the distorted point (as OpenCV starts its
  // fixed-point iteration there). Returns false when it does not converge to |Apply(x) - d| <=
  // 1e-12 within 50 iterations, or leaves |x| <= 1e6: protocol 2.6 counts such a ray as a miss.
  bool Invert(const Eigen::Vector2d& distorted, Eigen::Vector2d* undistorted) const;
};

struct PinholeCamera {
  double fx = 1, fy = 1, cx = 0, cy = 0;
  Distortion distortion;
  Rigid3d cam_from_world;

  // View space (camera frame) to pixel; false when z <= 0 (protocol 1: no projection).
  bool ProjectView(const Eigen::Vector3d& x_cam, Eigen::Vector2d* pixel) const;
  // World to pixel, through cam_from_world.
  bool Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* pixel) const;
  // Ray direction (x', y', 1) in the camera frame; false when undistortion does not converge.
  bool ViewRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* direction) const;
  Eigen::Matrix3d K() const;
};

struct OrthographicCamera {
  // screen_from_world: (u, v, depth) = A X + b. A must be invertible.
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();

  Eigen::Vector3d ToView(const Eigen::Vector3d& x_world) const { return A * x_world + b; }
  // Always true: an orthographic camera projects every point.
  bool Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* pixel) const;
};

using Camera = std::variant<PinholeCamera, OrthographicCamera>;

// Maps a point of the mesh's frame to view space (camera frame, or screen space for orthographic).
Eigen::Vector3d ToView(const Camera& camera, const Eigen::Vector3d& x_world);
// Projects a view-space point; false when it has no projection (pinhole, z <= 0).
bool ProjectView(const Camera& camera, const Eigen::Vector3d& x_view, Eigen::Vector2d* pixel);
bool IsOrthographic(const Camera& camera);

// Numeric range of a camera (protocol 1.6), in GT pixels and millimetres, after an adapter has
// composed it. Far beyond any real camera (a 16384 px image at a focal length of 1e7 px is a
// 0.1 degree field of view), and small enough that the flows of finite meshes stay far from
// overflow: a 1e200 focal length would turn every EPE into inf.
inline constexpr double kMaxCameraPixels = 1e7;      // fx, fy, |cx|, |cy|, |A_ij| of orthographic
inline constexpr double kMaxCameraTranslation = 1e9;  // |t_i| (mm), |b_i| (pixels / depth units)
inline constexpr double kMaxDistortionCoefficient = 1e6;
// "" when `camera` is finite and within the range above (and an orthographic A is invertible),
// else what is wrong, e.g. "fx = 1e+200 is outside (0, 1e+07] px".
std::string CameraRangeProblem(const Camera& camera);

}  // namespace ssme
