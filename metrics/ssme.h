#pragma once

// Screen space motion error (FlowFace, Sec. 3.3, eqs. 15-17), exactly as protocol 2 defines it.
//
// For a sample pixel p and frame t, let (tau'(p), b'(p)) be the nearest hit of p's camera ray on
// the GT mesh G_t, and (tau(p), b(p)) that on the prediction P_t under its frame-t camera.
//   x'_{t+h}(p) = proj_C(sum_k b'_k G_{t+h}[tau'_k]),   f'_{t:t+h}(p) = x'_{t+h}(p) - x'_t(p)
//   x_{t+h}(p)  = proj_{C_{t+h}}(sum_k b_k P_{t+h}[tau_k]), f_{t:t+h}(p) = x_{t+h}(p) - x_t(p)
//   EPE_{t:t+h,r} = mean_{p in Omega_t ∩ r} |f - f'|_2, Omega_t = pixels hit by both meshes at t
//                   whose carried points both project at t+h.
//   SSME_{h,r}    = mean over t (t + h <= F-1, frames t and t+h present) of the defined EPEs.
//   SSME-bar_r    = mean over h = 1..N_H of the defined SSME_{h,r}.
//   coverage_r    = #(p, t) in r hit by both / #(p, t) in r hit by G (missing frame = uncovered).
// Pixel p is in region r if r contains the vertex of tau'(p) with the largest weight b'
// (ties: the first of the triangle's three vertices). All means are double precision and
// reduced in a fixed order, so results do not depend on the thread count.
//
// Only the prediction's terms (tau, b, x_{t+h}) depend on the prediction: the GT's hits
// (tau', b'), its carried points x'_{t+h}(p) and the regions of p are the same for every
// prediction of a sequence. ComputeSsmeShared evaluates M predictions against one GT in one pass:
// per block of sample rows the GT is cast and its x'_{t+h}(p) computed once, then each
// prediction is cast, carried and compared against them. Each prediction's sums get the same
// additions in the same order as in an evaluation of it alone (protocol 2.12), so every result
// is bit-identical to ComputeSsme of that prediction; ComputeSsme is the case M = 1.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/error_map.h"
#include "core/sequence.h"

namespace ssme {

struct SsmeOptions {
  int num_windows = 30;       // N_H
  int stride = 1;             // pixel stride s: samples at u = s*a + (s-1)/2 (protocol 1)
  double min_coverage = 0.5;  // regions below it get SSME null (protocol 2.8)
  int num_threads = 0;        // 0: OpenMP default
  // Frames t for which per-pixel error maps are produced (mean over h of |f - f'|).
  std::vector<int> error_map_frames;
  // If in 1..N_H: the error maps also carry the GT and predicted flows f'_{t:t+h}, f_{t:t+h} of
  // this window (for Middlebury .flo output).
  int flow_h = 0;
};

struct SsmeRegionInput {
  std::string name;
  bool declared_by_prediction = true;  // false: SSME null, reason "not modelled by the prediction"
};

struct SsmeRegionResult {
  std::string name;
  std::optional<double> ssme;                 // SSME-bar
  std::vector<std::optional<double>> ssme_h;  // N_H entries, h = 1..N_H
  std::vector<int> frames_per_h;              // number of frames t with a defined EPE, per h
  int windows_used = 0;                       // number of h with a defined SSME_h
  double coverage = 0;                        // always a number
  uint64_t gt_pixels = 0;                     // #(p, t) in the region hit by G
  uint64_t both_pixels = 0;                   // #(p, t) in the region hit by both
  std::string null_reason;                    // why ssme is null; empty if it is not
};

struct SsmeSequenceResult {
  std::vector<SsmeRegionResult> regions;  // in the order of the region inputs
  std::vector<size_t> missing_frames;     // predicted frames that are missing
  std::vector<ErrorMap> error_maps;       // in the order of options.error_map_frames (valid ones)
  uint64_t rays_cast = 0;                 // the GT's and this prediction's rays
  uint64_t gt_rays_cast = 0;   // the GT's part of rays_cast, cast once for all M of a shared pass
  uint64_t pixel_windows = 0;  // (p, t, h) triples carried and compared
  // Wall seconds per stage, for the benchmark program; of the whole pass (all M predictions of a
  // ComputeSsmeShared call). `build`: the Embree scenes' builds and refits (TrackedScene). Each
  // block of rows is cast and then evaluated by one thread, so `cast` and `evaluate` split the
  // wall time of that loop in the ratio of the two stages' thread times.
  struct Timing {
    double load = 0, build = 0, cast = 0, evaluate = 0;
  } timing;
};

struct SsmeInput {
  const FrameSource* gt = nullptr;    // every frame present; camera fixed over the sequence
  const FrameSource* pred = nullptr;  // NumFrames() must equal gt->NumFrames()
  int width = 0, height = 0;          // GT evaluation image
  // Per GT vertex, the bit mask of the regions it belongs to (bit r = regions[r]).
  std::vector<uint32_t> gt_vertex_regions;
  std::vector<SsmeRegionInput> regions;
};

// One prediction of a sequence for ComputeSsmeShared.
struct SsmePrediction {
  const FrameSource* source = nullptr;  // NumFrames() must equal the GT's
  // The GT's regions (one list for every prediction, names in the same order) with this
  // prediction's declared flags; bit r of the GT's vertex masks is regions[r].
  std::vector<SsmeRegionInput> regions;
};

// Evaluates M = predictions.size() predictions against the GT `gt` in one pass (see the top of
// this file); result m is prediction m's, equal in every field to that of ComputeSsme(gt,
// prediction m) (the timing, of the whole pass, excepted), whatever M, the other predictions and
// the thread count. Throws as ComputeSsme does, for the first invalid input in the order GT,
// predictions (messages name prediction m as "prediction m" when M > 1), and
// std::invalid_argument when the predictions list different regions. M = 0 returns no result.
// Memory: N_H + 1 frames of vertices per mesh (the GT and the M predictions), per prediction the
// partial sums of the blocks of one frame (regions x N_H per block of 8 sample rows), plus, per
// thread, the hits of one block of 8 sample rows for the GT and each prediction and the GT's
// carried points of 64 pixels.
std::vector<SsmeSequenceResult> ComputeSsmeShared(const FrameSource& gt,
                                                  const std::vector<SsmePrediction>& predictions,
                                                  int width, int height,
                                                  const std::vector<uint32_t>& gt_vertex_regions,
                                                  const SsmeOptions& options);

// Throws InputError on inconsistent input (frame counts, vertex counts, triangle indices,
// non-finite vertices or cameras, naming the frame); never returns numbers computed from invalid
// data. A GT frame whose mesh covers no sample pixel is not an error; a region with no GT pixel at
// all gets SSME null with the reason "no GT pixels in region" (coverage 0). Memory: N_H + 1 frames
// of vertices per mesh plus, per thread, the hits of one block of 8 sample rows. The case M = 1 of
// ComputeSsmeShared.
SsmeSequenceResult ComputeSsme(const SsmeInput& input, const SsmeOptions& options);

}  // namespace ssme
