#pragma once

// Output of per-pixel SSME error maps (protocol 2.11, the paper's Fig. 5): for frame t, the mean
// over the windows h of |f_{t:t+h}(p) - f'_{t:t+h}(p)|_2 (pixels), NaN outside Omega_t.
//   <prefix>.tiff   32-bit float, one channel, the values themselves (NaN kept);
//   <prefix>.png    colour-mapped (OpenCV COLORMAP_TURBO) with the value range [0, vmax]:
//                   8-bit level = round(255 * clamp(value / vmax, 0, 1)); NaN pixels are black;
//   <prefix>.json   sidecar stating the range, colour map and files (nothing is burned into the
//   PNG); <prefix>_gt.flo, <prefix>_pred.flo   optional Middlebury flows of window (t, t + flow_h)
//                   (cv::writeOpticalFlow); pixels outside the window are 1e10, Middlebury's
//                   "unknown flow" convention (|value| > 1e9).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/error_map.h"
#include "core/mesh.h"

namespace ssme {

struct ErrorMapWriteOptions {
  // Upper end of the colour scale in pixels; <= 0: the largest finite value of the map (1 if the
  // map has none), so the PNG uses the full scale.
  double vmax = 0;
  bool write_flows = true;  // only if the map carries flows (SsmeOptions::flow_h)
  bool write_tiff = true, write_png = true;
};

struct ErrorMapFiles {
  std::string tiff, png, json, gt_flo, pred_flo;  // empty when not written
  double vmin = 0, vmax = 0;                      // the PNG's value range, pixels
};

// The colour-mapped image for the range [0, vmax] (vmax > 0), row-major interleaved B, G, R
// bytes (OpenCV order); NaN -> black.
std::vector<uint8_t> ColorizeErrorMap(const ErrorMap& map, double vmax);

// The same image as an encoded PNG file (width x height, 3 channels), e.g. for embedding.
std::vector<uint8_t> EncodeErrorMapPng(const ErrorMap& map, double vmax);

// The GT render of an error-map frame (metrics/gt_render.h) as an 8-bit grey PNG (width x
// height): level = round(255 clamp(shade, 0, 1)), white where the shade is NaN (no GT there), so
// the face stands out as on a printed page. std::invalid_argument on a size mismatch.
std::vector<uint8_t> EncodeShadingPng(const std::vector<float>& shade, int width, int height);

// The GT render as the cache and the report's figures/gt/ files keep it: EncodeShadingPng's image
// with the face box (protocol 2.11), when there is one, as the PNG text "ssme:face_box" =
// "x0 y0 x1 y1" (io/png_io.h), which GtRenderFaceBox reads back (std::nullopt: none, or not a
// valid box).
std::string EncodeGtRenderPng(const std::vector<float>& shade, int width, int height,
                              const std::optional<PixelBox>& face_box);
std::optional<PixelBox> GtRenderFaceBox(const std::string& png);

// A figure tile of a PNG (an error map or a GT render): the image cropped to `box` clipped to the
// image and, when its longer side is above `max_side` (> 0), shrunk to that by area averaging,
// encoded as PNG again. std::nullopt when `png` does not decode or the clipped box is empty.
std::optional<std::string> CropPngTile(const std::string& png, const PixelBox& box, int max_side);

// What a figure needs to know of a PNG: its size and the box of its pixels that are not pure black
// (an error map's defined pixels, protocol 2.11; none: no box). std::nullopt when it does not
// decode.
struct PngContent {
  int width = 0, height = 0;
  std::optional<PixelBox> non_black;
};
std::optional<PngContent> InspectPng(const std::string& png);

// The top of a map's own colour scale: its largest finite value, 1 if it has none above 0.
double OwnErrorMapScale(const ErrorMap& map);

// The bytes of the files above, for writers that go through WriteFileAtomic (io/file_io.h): each
// empty when not asked for (flows: also when the map carries none). The sidecar names the files
// as <basename>.tiff, <basename>.png, <basename>_gt.flo, <basename>_pred.flo (those written) and
// states the scale: {"frame", "width", "height", "quantity", "units": "px", ["tiff"], ["png"],
// "colormap": "turbo", "vmin": 0, "vmax", "invalid_color": "black", ["flow_h", "gt_flo",
// "pred_flo", "flo_unknown"]} (schemas/error_map.schema.json).
struct ErrorMapEncoding {
  std::string tiff, png, json, gt_flo, pred_flo;
  double vmax = 0;  // the PNG's scale [0, vmax], pixels
};
ErrorMapEncoding EncodeErrorMap(const ErrorMap& map, const std::string& basename,
                                const ErrorMapWriteOptions& options = {});

// Writes the files above; throws std::runtime_error when a file cannot be written.
ErrorMapFiles WriteErrorMap(const ErrorMap& map, const std::string& path_prefix,
                            const ErrorMapWriteOptions& options = {});

// Writes a binary little-endian PLY of the mesh with per-vertex float property "error" and
// uchar red/green/blue from OpenCV's TURBO colour map of error / color_max clamped to [0, 1]
// (color_max <= 0: the largest error). NaN errors are grey. InputError if the file cannot be
// written or the sizes differ.
void WriteErrorPly(const std::string& path, const std::vector<Eigen::Vector3f>& vertices,
                   const std::vector<Triangle>& triangles, const std::vector<float>& errors,
                   double color_max = 0);
// The bytes WriteErrorPly writes; InputError naming `where` when the sizes differ.
std::string ErrorPlyBytes(const std::vector<Eigen::Vector3f>& vertices,
                          const std::vector<Triangle>& triangles, const std::vector<float>& errors,
                          double color_max, const std::string& where);

}  // namespace ssme
