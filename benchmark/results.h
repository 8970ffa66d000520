#pragma once

// The benchmark's result types: per (entry, sequence) and per entry (the aggregate of protocol 4).
// They are what the runner computes, the cache stores and the reports render; reports/ turns them
// into the files of protocol 5 (ssme-results/1, ssme-leaderboard/1).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "adapters/prediction.h"
#include "core/error_map.h"
#include "core/sequence.h"
#include "metrics/chamfer.h"

namespace ssme {

struct RegionResult {
  std::string name;
  // SSME-bar_r (protocol 2.7). Null (with ssme_reason) below min_coverage, for a region the
  // prediction does not model, or when no window has a defined value.
  std::optional<double> ssme;
  std::string ssme_reason;
  std::vector<std::optional<double>> ssme_h;  // h = 1..N_H; N_H nulls for a nulled region
  int windows_used = 0;                       // number of h with a defined SSME_h
  // Per sequence: frames t with a defined EPE per h. Summary: sequences with a defined SSME_h.
  std::vector<int> counts_per_h;
  double coverage = 0;     // always a number (protocol 5)
  int sequences_used = 0;  // summary only: sequences with a defined SSME-bar
  // CD statistics (protocol 3.4): pooled over the vertices of all evaluated frames of a sequence
  // (count: the pooled distances); in a summary, the means over the sequences with CD of those
  // per-sequence statistics (protocol 4.1; count: the sequences averaged).
  std::optional<CdStats> cd;
  std::string cd_reason;
};

// A rendered error map (mean over h of |f - f'| per pixel) of frame t, as PNG bytes.
struct ErrorMapImage {
  int frame_index = 0;  // t
  std::string frame;    // GT frame name
  std::string png;      // encoded PNG; empty when not loaded
  double vmax = 0;      // colour scale [0, vmax] pixels (TURBO)
  // Pixels with at least one window; 0: an all-black map (e.g. the last frame, or a missing
  // predicted frame), whose vmax is only a placeholder. -1: not recorded (older results).
  long long valid_pixels = -1;
  std::string
      file;  // path relative to the output folder, e.g. error_maps/<entry>/<seq>_<frame>.png
  // The GT of frame t on the map's sample grid, for the report's figures (protocol 2.11,
  // metrics/gt_render.h): its shaded render as a grey PNG with the face box as PNG text
  // (io/error_export.h, EncodeGtRenderPng) and that box [x0, x1) x [y0, y1) of its face pixels.
  // Kept in the cache and beside the report (figures/gt/), not in results files: "" and no box
  // for a results file read without them.
  std::string gt_png;
  std::optional<PixelBox> face_box;
};

// The view direction of the sequence's camera relative to the head at the first frame, degrees
// (protocol 8.4; benchmark/statistics.h).
struct SequenceView {
  double yaw = 0, pitch = 0;
};

struct SequenceResult {
  std::string id;
  int num_frames = 0;
  std::vector<std::string> missing_frames;   // GT frame names without a predicted mesh
  std::vector<std::string> unmatched_files;  // predicted mesh files matching no GT frame
  // Frame gap warnings of the GT (protocol 5.6), then the adapter sanity-check warnings
  // (docs/adapters.md).
  std::vector<std::string> warnings;
  bool head_pose_applied = false;     // protocol 5.5
  std::optional<int64_t> frame_step;  // protocol 5.6: the usual step of the frame numbers
  std::vector<FrameGap> frame_gaps;   // protocol 5.6
  std::vector<RegionResult> regions;  // in the order of EntryResult::region_names
  // ICP outcome per evaluated CD frame (protocol 3.3); frame_name is the GT frame name, frame its
  // index t (-1 when read back from a file, which stores the name only); no distances.
  std::vector<CdFrameResult> cd_frames;
  std::vector<ErrorMapImage> error_maps;
  // benchmark.json "segment" ("" in results written without it) and the camera's view (protocol
  // 8.4; null with view_reason), for the breakdowns.
  std::string segment;
  std::optional<SequenceView> view;
  std::string view_reason;
};

// Every option that changes a number. The thread count is not one (results do not depend on it).
struct EvalConfig {
  int num_windows = 30;  // N_H
  int stride = 1;
  double min_coverage = 0.5;
  std::string cd_alignment = "similarity";  // similarity | rigid | none
  int cd_every = 1;                         // CD on every k-th frame; 0 disables CD
  bool strict = false;
  std::vector<int> heatmap_frames;
  // Top of every error map's colour scale, pixels (--heatmap-max); 0: each map's own largest
  // value. Changes the PNGs, not a number, but it is part of the run like --heatmaps.
  double heatmap_max = 0;
  // --sequences: the glob patterns that chose the sequences (empty: all of benchmark.json). The
  // summary averages only those, so results of other selections do not rank together.
  std::vector<std::string> sequence_filter;
  std::string tool_version;
};

struct EntryResult {
  std::string benchmark;  // benchmark.json "name"
  MethodInfo method;
  EvalConfig config;
  std::vector<std::string> region_names;  // GT topology regions, in its order
  std::vector<RegionResult> summary;      // aggregate over sequences (protocol 4)
  std::vector<SequenceResult> sequences;  // in benchmark.json order
  std::string source;  // the results file it was read from ("" in a run); for messages
};

// Tool version written into results (the CMake project version).
std::string ToolVersion();

}  // namespace ssme
