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
  std::string dir;         // the method folder
  std::string folder;      // its name (used for results/<id>.json)
  std::string id;          // folder, or folder + "_smoothed" for the filtered entry
  MethodSpec spec;         // as read; spec.category is the entry's category
  Topology topology;       // the prediction topology
  double temporal_sigma = 0;  // > 0 for the filtered entry
};

// Reads method.json and the topology, checks the adapter name and its options. Throws InputError.
std::vector<MethodEntry> LoadMethod(const std::string& method_dir);

struct PredictionSequence {
  std::shared_ptr<const FrameSource> source;  // NumFrames() == GT frame count
  std::vector<size_t> missing_frames;         // GT frame indices without a predicted mesh
  std::vector<std::string> unmatched_files;   // predicted mesh files matching no GT frame
};

// Opens the prediction of GT sequence `sequence_index` under the entry's adapter. Frames are
// matched by name to the GT frame list. A sequence folder that does not exist means every frame is
// missing. Checks the files the adapter needs up front (cameras/cams/crops entries for every
// present mesh, vertex counts against the topology on load). Throws InputError naming the file.
PredictionSequence OpenPrediction(const MethodEntry& entry, const GtDataset& gt,
                                  size_t sequence_index);

}  // namespace ssme
