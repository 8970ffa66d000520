#pragma once

// A per-pixel SSME error map of one frame t (the paper's Fig. 5; protocol 2.11), as the metric
// produces it: plain numbers on the sample grid. Rendering it (PNG, TIFF, .flo) is io/'s.

#include <vector>

namespace ssme {

// A half-open box [x0, x1) x [y0, y1) of image pixels (of a map: samples).
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int Width() const { return x1 - x0; }
  int Height() const { return y1 - y0; }
  bool Empty() const { return x0 >= x1 || y0 >= y1; }
  bool operator==(const PixelBox&) const = default;
};

struct ErrorMap {
  int frame = 0;              // t
  int width = 0, height = 0;  // sample grid size
  // Row-major, NaN where the pixel is not in Omega_t or has no window; pixels (a, b) of the sample
  // grid (protocol 1 stride).
  std::vector<float> mean_epe;
  std::vector<int> windows;  // number of windows averaged per pixel
  // Only with SsmeOptions::flow_h: row-major interleaved (du, dv) per sample, NaN where the pixel
  // drops out of window (t, t + flow_h). Flows are in full-resolution pixels.
  int flow_h = 0;
  std::vector<float> gt_flow, pred_flow;
};

}  // namespace ssme
