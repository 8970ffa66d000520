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
  uint64_t rays_cast = 0;                 // for the benchmark program
  uint64_t pixel_windows = 0;             // (p, t, h) triples carried and compared
  // Wall seconds per stage, for the benchmark program. `build`: the Embree scenes' builds and
  // refits (TrackedScene). Each block of rows is cast and then
  // evaluated by one thread, so `cast` and `evaluate` split the wall time of that loop in the
  // ratio of the two stages' thread times.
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

// Throws InputError on inconsistent input (frame counts, vertex counts, triangle indices,
// non-finite vertices or cameras, naming the frame); never returns numbers computed from invalid
// data. A GT frame whose mesh covers no sample pixel is not an error; a region with no GT pixel at
// all gets SSME null with the reason "no GT pixels in region" (coverage 0). Memory: N_H + 1 frames
// of vertices per mesh plus, per thread, the hits of one block of 8 sample rows.
SsmeSequenceResult ComputeSsme(const SsmeInput& input, const SsmeOptions& options);

}  // namespace ssme
