#pragma once

// The benchmark's result types: per (entry, sequence) and per entry (the aggregate of SPEC 4).
// They are what the runner computes, the cache stores and the reports render; reports/ turns them
// into the files of SPEC 5 (ssme-results/1, ssme-leaderboard/1).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace ssme {

// CD statistics of one region (SPEC 3.4): pooled over the vertices of all evaluated frames of a
// sequence; in a summary, the means over sequences of those per-sequence statistics (SPEC 4).
struct CdValues {
  double mean = 0, median = 0, std = 0;
  uint64_t count = 0;  // pooled vertex distances; in a summary the number of sequences averaged
};

struct RegionResult {
  std::string name;
  // SSME-bar_r (SPEC 2.7). Null (with ssme_reason) below min_coverage, for a region the prediction
  // does not model, or when no window has a defined value.
  std::optional<double> ssme;
  std::string ssme_reason;
  std::vector<std::optional<double>> ssme_h;  // h = 1..N_H; N_H nulls for a nulled region
  int windows_used = 0;                       // number of h with a defined SSME_h
  // Per sequence: frames t with a defined EPE per h. Summary: sequences with a defined SSME_h.
  std::vector<int> counts_per_h;
  double coverage = 0;     // always a number (SPEC 5)
  int sequences_used = 0;  // summary only: sequences with a defined SSME-bar
  std::optional<CdValues> cd;
  std::string cd_reason;
};

// ICP outcome of one CD frame (SPEC 3.3): gt_from_pred = scale * rotation * x + translation.
struct CdFrameRecord {
  std::string frame;  // GT frame name
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  int iterations = 0;
  bool converged = false;
  double final_msd = 0;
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
};

struct SequenceResult {
  std::string id;
  int num_frames = 0;
  std::vector<std::string> missing_frames;   // GT frame names without a predicted mesh
  std::vector<std::string> unmatched_files;  // predicted mesh files matching no GT frame
  std::vector<std::string> warnings;         // adapter sanity-check warnings (docs/adapters.md)
  std::vector<RegionResult> regions;         // in the order of EntryResult::region_names
  std::vector<CdFrameRecord> cd_frames;
  std::vector<ErrorMapImage> error_maps;
};

struct MethodInfo {
  std::string name;      // method.json "name"
  std::string category;  // "single-image" | "sequence"
  std::string adapter;
  std::string folder;  // method folder name
  std::string id;      // folder, or folder + "_smoothed"; names results/<id>.json
  double temporal_sigma = 0;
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
  std::string tool_version;
};

struct EntryResult {
  std::string benchmark;  // benchmark.json "name"
  MethodInfo method;
  EvalConfig config;
  std::vector<std::string> region_names;  // GT topology regions, in its order
  std::vector<RegionResult> summary;      // aggregate over sequences (SPEC 4)
  std::vector<SequenceResult> sequences;  // in benchmark.json order
};

// Tool version written into results (the CMake project version).
std::string ToolVersion();

}  // namespace ssme
