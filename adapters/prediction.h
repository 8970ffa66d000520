#pragma once

// Predictions (SPEC 5): DIR/<method>/method.json + DIR/<method>/<sequence id>/..., read by the
// adapter named in method.json. Conventions of each adapter: docs/adapters.md.

#include <memory>
#include <string>
#include <vector>

#include "adapters/ground_truth.h"
#include "core/sequence.h"
#include "core/topology.h"
#include "io/dataset_json.h"

namespace ssme {

// One evaluated entry of a method folder. A method with option "temporal_sigma" yields two: the
// raw prediction and the temporally filtered one (category "sequence", paper Sec. 4).
struct MethodEntry {
  std::string dir;            // the method folder
  std::string folder;         // its name (used for results/<id>.json)
  std::string id;             // folder, or folder + "_smoothed" for the filtered entry
  MethodSpec spec;            // as read; spec.category is the entry's category
  Topology topology;          // the prediction topology
  double temporal_sigma = 0;  // > 0 for the filtered entry
};

// Reads method.json and the topology, checks the adapter name and its options. Throws InputError.
// Options of every adapter: "temporal_sigma" (frames, > 0), "sanity_check" ("warn" | "error" |
// "off", or a bool; default "warn"),
// "min_inside_fraction" (in [0, 1], default 0.5). Adapter options: screen: "y_flip" ("none" | "H" |
// "H-1", required), "depth" ("larger-is-closer" | "smaller-is-closer", required); ortho_crop:
// "prescale" (> 0, default 1); mpt: "units_to_mm" (> 0, default 1). An unknown option is an
// InputError listing the valid ones.
std::vector<MethodEntry> LoadMethod(const std::string& method_dir);

// The adapter names method.json may use, and the options each accepts (common ones included).
std::vector<std::string> AdapterNames();
std::vector<std::string> AdapterOptionNames(const std::string& adapter);

struct PredictionSequence {
  std::shared_ptr<const FrameSource> source;  // NumFrames() == GT frame count
  std::vector<size_t> missing_frames;         // GT frame indices without a predicted mesh
  std::vector<std::string> unmatched_files;   // predicted mesh files matching no GT frame
  std::vector<std::string> warnings;          // sanity-check violations in "warn" mode
};

// Opens the prediction of GT sequence `sequence_index` under the entry's adapter. Frames are
// matched by name to the GT frame list: <sequence id>/meshes/<frame>.obj | .ply (extension
// case-insensitive; both for one frame is an error).
// Sanity checks (option "sanity_check", docs/adapters.md): every loaded frame must have at least
// min_inside_fraction of its vertices projecting inside the GT image; on the first present frame,
// when both topologies have keypoints7, the predicted keypoints are compared with the GT's in the
// image: spread ratio within [0.5, 2], centroid within 2 spreads, eye-to-mouth direction not
// reversed, left/right not mirrored. A failed check is an InputError with a hint about the
// convention that is most likely wrong (y_flip, units, tform, crop, image_size). A sequence folder
// that does not exist means every frame is missing. Checks the files the adapter needs up front
// (cameras/cams/crops entries for every present mesh, vertex counts against the topology on load).
// Throws InputError naming the file.
// Sanity-check mode: method.json "sanity_check": "warn" (default: violations go to `warnings`,
// checked on the first present frame), "error" or true (InputError, checked on every frame), "off"
// or false. strict_sanity (ssme_eval --strict) turns "warn" into "error".
PredictionSequence OpenPrediction(const MethodEntry& entry, const GtDataset& gt,
                                  size_t sequence_index, bool strict_sanity = false);

}  // namespace ssme
