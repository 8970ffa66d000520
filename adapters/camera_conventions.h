#pragma once

// The camera conventions of the prediction adapters as functions of the numbers their side files
// hold, for callers that have those numbers in memory instead of files (the Python package,
// docs/python.md). The adapters build their cameras with these same functions, so a camera made
// here means what the adapter's file means.

#include <Eigen/Core>
#include <string>

#include "core/camera.h"

namespace ssme {

// The screen adapter's view of a vertex written in original-image pixels (protocol 5.9):
// (x, y_offset + y_scale y, depth_sign z), computed in double and rounded to float. The frame's
// camera is then the identity orthographic camera.
struct ScreenConvention {
  double y_scale = 1, y_offset = 0, depth_sign = 1;
  Eigen::Vector3f Apply(const Eigen::Vector3f& vertex) const;
};

// y_flip "none" (y), "H" (H - y), "H-1" (H - 1 - y) with H = gt_height; depth "larger-is-closer"
// (d = -z) or "smaller-is-closer" (d = z). InputError "<where>: ..." for another value.
ScreenConvention MakeScreenConvention(const std::string& y_flip, const std::string& depth,
                                      int gt_height, const std::string& where);

// The ortho_crop camera (protocol 5.10) of cam [s, tx, ty], tform (original -> crop pixels),
// crop_size and prescale: (u, v, depth) = A X + b with
//   (u, v) = (p' + 0.5) / prescale - 0.5, p' = M c + m, [M m] = inv(tform),
//   c = (crop_size / 2) (s (X + tx) + 1, 1 - s (Y + ty)), depth = -s Z;
// the pixel-centre form of a resize by prescale (skimage, OpenCV), p' itself for prescale 1.
OrthographicCamera OrthoCropCamera(double s, double tx, double ty, const Eigen::Matrix3d& tform,
                                   double crop_size, double prescale);
// OrthoCropCamera after the ortho_crop adapter's checks of its numbers: all finite, s > 0, tform
// affine with an invertible 2x2 block, crop_size > 0, prescale > 0. InputError
// "<where>.cam: ...", "<where>.tform: ...", "<where>: ..." otherwise.
OrthographicCamera CheckedOrthoCropCamera(double s, double tx, double ty,
                                          const Eigen::Matrix3d& tform, double crop_size,
                                          double prescale, const std::string& where);

// The perspective adapter's camera for a prediction image of width x height pixels, expressed in
// pixels of the gt_width x gt_height GT image (protocol 5.8): GT pixel u is prediction pixel
// u_p = (u + 0.5) width / gt_width - 0.5, folded into K (likewise v). The camera itself when the
// sizes agree.
PinholeCamera PinholeInGtPixels(const PinholeCamera& camera, int width, int height, int gt_width,
                                int gt_height);

}  // namespace ssme
