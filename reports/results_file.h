#pragma once

// Results files (protocol 5, "ssme-results/1"), one per method entry:
//   {"schema": "ssme-results/1", "benchmark": name,
//    "method": {"name", "category", "adapter", "folder", "id", "temporal_sigma"},
//    "config": {"windows" (N_H), "stride", "min_coverage", "cd_alignment", "cd_every", "strict",
//               "heatmap_frames", "heatmap_max" (px, or null: each map its own scale), "tool",
//               "tool_version"},
//    "regions": [names],
//    "summary": {<region>: {"ssme", ["ssme_reason"], "ssme_h", "windows_used", "sequences_per_h",
//                           "coverage", "sequences_used", "cd": {"mean", "median", "std",
//                           "sequences"} | null, ["cd_reason"], "ssme_spread", "ssme_ci",
//                           "cd_spread", "cd_ci" (protocol 8, each null with a reason)}},
//    "statistics": {the fixed choices of protocol 8}, "breakdowns": {"yaw", "pitch", "segment",
//                   ...} (protocol 8.4),
//    "sequences": [{"id", "frames" (count), "missing_frames" (names), "unmatched_files",
//                   "warnings", "head_pose_applied", "frame_step" (int | null),
//                   "frame_gaps": [{"from", "to", "step"}],
//                   "regions": {<region>: {"ssme", ..., "frames_per_h", "coverage",
//                                          "cd": {"mean", "median", "std", "count"} | null}},
//                   "cd_frames": [{"frame", "scale", "rotation", "translation", "iterations",
//                                  "converged", "final_msd"}],
//                   "error_maps": [{"frame", "frame_index", "vmax", "valid_pixels" (pixels with a
//                                   window; 0: all black), "file"}],
//                   "segment", "view": {"yaw", "pitch"} | null (protocol 8.4)}]}
// "frames_per_h" counts the frames with a defined EPE per h, also in a region whose SSME is nulled
// (coverage, not modelled): it tells how much data the null hides.
// A null always has a "<field>_reason" string beside it; numbers are finite (see
// benchmark/result_codec.h for the number formatting).

#include <string>

#include "benchmark/result_codec.h"
#include "benchmark/results.h"

namespace ssme {

inline constexpr const char* kResultsSchema = "ssme-results/1";

ordered_json ResultsJson(const EntryResult& result);
// Throws InputError naming `source` and the JSON path.
EntryResult ParseResultsJson(const ordered_json& json, const std::string& source);
// Reads a results file and the error-map PNGs it references (paths relative to the output folder,
// the parent of the file's results/ folder; a PNG that cannot be read is left empty), with each
// map's GT render and face box from that folder's figures/gt/ when the report left one there.
// InputError when the file lies in an output folder whose current output set does not hold it
// (CheckCurrentOutput, protocol 6.6).
EntryResult ReadResultsFile(const std::string& path);

}  // namespace ssme
