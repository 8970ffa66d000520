#pragma once

// Output of per-pixel SSME error maps (issue 3.5, the paper's Fig. 5): for frame t, the mean over
// the windows h of |f_{t:t+h}(p) - f'_{t:t+h}(p)|_2 (pixels), NaN outside Omega_t.
//   <prefix>.tiff   32-bit float, one channel, the values themselves (NaN kept);
//   <prefix>.png    colour-mapped (OpenCV COLORMAP_TURBO) with the value range [0, vmax]:
//                   8-bit level = round(255 * clamp(value / vmax, 0, 1)); NaN pixels are black;
//   <prefix>.json   sidecar stating the range, colour map and files (nothing is burned into the
//   PNG); <prefix>_gt.flo, <prefix>_pred.flo   optional Middlebury flows of window (t, t + flow_h)
//                   (cv::writeOpticalFlow); pixels outside the window are 1e10, Middlebury's
//                   "unknown flow" convention (|value| > 1e9).

#include <cstdint>
#include <string>
#include <vector>

#include "metrics/ssme.h"

namespace ssme {

struct ErrorMapWriteOptions {
  // Upper end of the colour scale in pixels; <= 0: the largest finite value of the map (1 if the
  // map has none), so the PNG uses the full scale.
  double vmax = 0;
  bool write_flows = true;  // only if the map carries flows (SsmeOptions::flow_h)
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

// The top of a map's own colour scale: its largest finite value, 1 if it has none above 0.
double OwnErrorMapScale(const ErrorMap& map);

// Writes the files above; throws std::runtime_error when a file cannot be written.
ErrorMapFiles WriteErrorMap(const ErrorMap& map, const std::string& path_prefix,
                            const ErrorMapWriteOptions& options = {});

}  // namespace ssme
