#pragma once

// Temporal Gaussian filter of predicted vertices in screen space (FlowFace paper Sec. 4: the
// "with temporal information" entries of single-image methods; protocol 5 option "temporal_sigma").
//
// For frame t and vertex i let s_k = (u, v, d) of vertex i at frame k under frame k's own camera:
//   pinhole:       (u, v) = the projected (distorted) pixel, d = z_c (camera-frame depth);
//   orthographic:  (u, v, d) = A X + b (screen coordinates and depth).
// With w_j = exp(-j^2 / (2 sigma^2)) for |j| <= r = ceil(3 sigma) (0 outside), the filtered value
// is
//   s'_t = sum_{k in K_t} w_{k-t} s_k / sum_{k in K_t} w_{k-t},
// K_t = the frames k in [t - r, t + r] ∩ [0, F-1] that are present and where vertex i projects
// (pinhole z_c > 0). The weights are renormalised over K_t, i.e. at the sequence ends and around
// missing frames; missing frames stay missing. s'_t goes back through frame t's own camera:
//   pinhole:       x_c = d' (undistort((u' - cx)/fx, (v' - cy)/fy), 1), X = cam_from_world^-1 x_c;
//   orthographic:  X = A^-1 (s' - b).
// The frame keeps its camera. A vertex with no projection at frame t, or whose filtered pixel
// does not undistort, keeps its unfiltered position.
//
// Consequences (tested): a track linear in (u, v, d) is unchanged wherever the window is complete
// (the kernel is symmetric); at an end it is shifted by velocity * sum w_j j / sum w_j over the
// available j. I.i.d. noise of std sigma_n becomes sigma_n sqrt(sum w_j^2) / sum w_j.

#include <memory>
#include <vector>

#include "core/sequence.h"

namespace ssme {

// The range of sigma (protocol 5.7). Below 0.01 frames every weight but w_0 is under exp(-5000),
// so the filter is the identity, and below 1e-162 2 sigma^2 underflows to 0 and w_0 = 0 / 0.
inline constexpr double kMinTemporalSigma = 0.01;
inline constexpr double kMaxTemporalSigma = 1e4;

// r = ceil(3 sigma); sigma must be in [kMinTemporalSigma, kMaxTemporalSigma].
int TemporalKernelRadius(double sigma);
// Unnormalised weights w_j for j = -r..r (2r + 1 values).
std::vector<double> TemporalKernel(double sigma);

// A FrameSource whose frame t is the filtered frame t of `base`. Streaming: LoadFrame(t) loads only
// base frames t - r..t + r, through a small thread-safe cache of their screen-space values (frames
// overlap between neighbouring t). Safe to call concurrently. InputError when the camera models of
// two frames differ (pinhole vs orthographic) or their vertex counts differ, naming the frames.
std::shared_ptr<const FrameSource> MakeTemporalFilter(std::shared_ptr<const FrameSource> base,
                                                      double sigma);

}  // namespace ssme
