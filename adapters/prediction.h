#pragma once

// Predictions (protocol 5): DIR/<method>/method.json + DIR/<method>/<sequence id>/..., read by the
// adapter named in method.json. Conventions of each adapter: docs/adapters.md.

#include <map>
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
// The identity of one evaluated entry (protocol 5.7): what results, the cache and the reports
// name. A method folder gives one entry, two with "temporal_sigma" (the filtered one is category
// "sequence").
struct MethodInfo {
  std::string name;      // method.json "name"
  std::string category;  // "single-image" | "sequence": the entry's category
  std::string adapter;
  std::string folder;         // method folder name
  std::string id;             // folder, or folder + "_smoothed"; names results/<id>.json
  double temporal_sigma = 0;  // > 0 for the filtered entry
};

// An entry ready to open: its identity, where it is, its method.json as read (`definition.category`
// is the folder's category, `method.category` the entry's), and the prediction topology.
struct MethodEntry {
  std::string dir;  // the method folder
  MethodInfo method;
  MethodSpec definition;
  Topology topology;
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
// Every problem of a method.json "options" object for `adapter` (unknown keys with the valid
// ones, bad values, required options missing), each a line starting with `where`; the first is
// what LoadMethod throws.
std::vector<std::string> MethodOptionProblems(const std::string& adapter,
                                              const nlohmann::ordered_json& options,
                                              const std::string& where);
// What an adapter reads in each sequence folder beside meshes/: its side file ("cameras.json",
// "cams.json", "tracker.json", "hrn_cams.json"; "" for screen) and the protocol section of the
// format. InputError for an unknown adapter.
struct AdapterLayout {
  std::string side_file;
  std::string protocol_section;
};
AdapterLayout LayoutOfAdapter(const std::string& adapter);

struct PredictionSequence {
  std::shared_ptr<const FrameSource> source;  // NumFrames() == GT frame count
  std::vector<size_t> missing_frames;         // GT frame indices without a predicted mesh
  std::vector<std::string> unmatched_files;   // predicted mesh files matching no GT frame
  std::vector<std::string> warnings;          // sanity-check violations in "warn" mode
  bool folder_present = false;                // <method>/<sequence id> exists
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
// that does not exist means every frame is missing; one that exists but is not a readable folder
// (a file, a symbolic-link loop, unreadable), and likewise its meshes/, is an InputError naming
// it. Checks the files the adapter needs up front
// (cameras/cams/crops entries for every present mesh, vertex counts against the topology on load).
// Throws InputError naming the file.
// Sanity-check mode: method.json "sanity_check": "warn" (default: violations go to `warnings`,
// checked on the first present frame), "error" or true (InputError, checked on every frame), "off"
// or false. strict_sanity (ssme_eval --strict) turns "warn" into "error".
PredictionSequence OpenPrediction(const MethodEntry& entry, const GtDataset& gt,
                                  size_t sequence_index, bool strict_sanity = false);

}  // namespace ssme

namespace ssme {

// Everything wrong with a method folder's method.json and topology, found without stopping at
// the first problem (`ssme_eval check`): each missing field with what it expects, each unknown
// field (with the closest known one), each bad value and option, a topology that does not
// resolve or load (with how to make a descriptor). `entries` is LoadMethod's result when there is
// no problem.
struct MethodFolderCheck {
  std::vector<std::string> problems;  // one line each, naming method.json
  std::vector<MethodEntry> entries;
};
MethodFolderCheck CheckMethodFolder(const std::string& method_dir);

// The files of one (method, GT sequence) as the adapter would take them, every file read and every
// problem collected instead of the first thrown: the meshes (parse errors with file and line,
// triangle lists unlike the first frame's), the side files and their entry for each present mesh,
// and the sanity checks. Meshes whose vertex count differs from the topology's are grouped by
// count (a wrong topology is one problem, not one per frame).
struct PredictionFileCheck {
  size_t num_frames = 0;
  bool folder_present = false;
  std::vector<std::string> missing_frames;  // GT frame names without a mesh
  std::vector<std::string> unmatched_files;
  std::vector<std::string> problems;  // what OpenPrediction or LoadFrame would refuse
  std::vector<std::string> warnings;  // sanity checks in "warn" mode
  std::map<uint32_t, std::vector<std::string>> wrong_vertex_counts;  // vertex count -> meshes
};
PredictionFileCheck CheckPredictionFiles(const MethodEntry& entry, const GtDataset& gt,
                                         size_t sequence_index, bool strict_sanity = false);

}  // namespace ssme
