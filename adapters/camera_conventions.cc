#include "adapters/camera_conventions.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>

#include "adapters/adapter_common.h"
#include "core/error.h"

namespace ssme {

Eigen::Vector3f ScreenConvention::Apply(const Eigen::Vector3f& vertex) const {
  return Eigen::Vector3d(vertex.x(), y_offset + y_scale * vertex.y(), depth_sign * vertex.z())
      .cast<float>();
}

ScreenConvention MakeScreenConvention(const std::string& y_flip, const std::string& depth,
                                      int gt_height, const std::string& where) {
  ScreenConvention convention;
  const double h = gt_height;
  if (y_flip == "H") {
    convention.y_scale = -1;
    convention.y_offset = h;
  } else if (y_flip == "H-1") {
    convention.y_scale = -1;
    convention.y_offset = h - 1;
  } else if (y_flip != "none") {
    throw InputError(
        fmt::format("{}: y_flip must be \"none\", \"H\" (3DDFA-V2) or \"H-1\" (PRNet), not \"{}\"",
                    where, y_flip));
  }
  if (depth == "larger-is-closer") {
    convention.depth_sign = -1;
  } else if (depth != "smaller-is-closer") {
    throw InputError(
        fmt::format("{}: depth must be \"larger-is-closer\" or \"smaller-is-closer\", not \"{}\"",
                    where, depth));
  }
  return convention;
}

OrthographicCamera OrthoCropCamera(double s, double tx, double ty, const Eigen::Matrix3d& tform,
                                   double crop_size, double prescale) {
  // x_ndc = s (X + tx), y_ndc = -s (Y + ty), depth = -s Z; c = (ndc + 1) crop_size / 2;
  // pre-scaled pixel p' = M c + m with [M m] = inv(tform); pixel = (p' + 0.5) / prescale - 0.5,
  // the pixel-centre form of a resize by prescale (protocol 5.10).
  const Eigen::Matrix3d original_from_crop = tform.inverse();
  const Eigen::Matrix2d m = original_from_crop.topLeftCorner<2, 2>();
  const Eigen::Vector2d offset = original_from_crop.topRightCorner<2, 1>();
  const double k = crop_size / 2;
  OrthographicCamera camera;
  camera.A.setZero();
  camera.A.topLeftCorner<2, 2>() = (k * s / prescale) * m * Eigen::Vector2d(1, -1).asDiagonal();
  camera.A(2, 2) = -s;
  const Eigen::Vector2d prescaled = m * (k * Eigen::Vector2d(s * tx + 1, 1 - s * ty)) + offset;
  // (p' + 0.5) / prescale - 0.5, written so that prescale 1 gives p' to the bit.
  camera.b.head<2>() = prescaled / prescale + Eigen::Vector2d::Constant(0.5 / prescale - 0.5);
  camera.b.z() = 0;
  return camera;
}

OrthographicCamera CheckedOrthoCropCamera(double s, double tx, double ty,
                                          const Eigen::Matrix3d& tform, double crop_size,
                                          double prescale, const std::string& where) {
  if (!std::isfinite(s) || !std::isfinite(tx) || !std::isfinite(ty)) {
    throw InputError(fmt::format("{}.cam: non-finite number", where));
  }
  if (!(s > 0)) throw InputError(fmt::format("{}.cam: scale s = {} must be positive", where, s));
  if (!tform.allFinite()) throw InputError(fmt::format("{}.tform: non-finite number", where));
  adapter_internal::CheckAffine(tform, where + ".tform");
  if (!(crop_size > 0) || !std::isfinite(crop_size)) {
    throw InputError(fmt::format("{}: crop_size must be positive", where));
  }
  if (!(prescale > 0) || !std::isfinite(prescale)) {
    throw InputError(fmt::format("{}: prescale must be positive", where));
  }
  return OrthoCropCamera(s, tx, ty, tform, crop_size, prescale);
}

PinholeCamera PinholeInGtPixels(const PinholeCamera& camera, int width, int height, int gt_width,
                                int gt_height) {
  // u = (u_p + 0.5) W / W_p - 0.5: scale W / W_p, offset 0.5 W / W_p - 0.5 (protocol 5.8).
  const double sx = static_cast<double>(gt_width) / width;
  const double sy = static_cast<double>(gt_height) / height;
  return adapter_internal::FoldPixelAffine(camera, sx, sy, 0.5 * sx - 0.5, 0.5 * sy - 0.5);
}

}  // namespace ssme
