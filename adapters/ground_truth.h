#pragma once

// Ground truth in the Multiface layout (SPEC 5, issue 5.1):
//   DIR/benchmark.json, DIR/<subject>/KRT, DIR/<subject>/frame_list.txt (optional),
//   DIR/<subject>/tracked_mesh/<segment>/<frame>.obj | <frame>.bin [, <frame>_transform.txt]

#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/sequence.h"
#include "core/topology.h"
#include "io/dataset_json.h"

namespace ssme {

struct GtOptions {
  // Apply DIR/<subject>/tracked_mesh/<segment>/<frame>_transform.txt (3x4 [R|t], head pose) to each
  // frame's vertices, for trees whose meshes are stored head-relative. Also enabled by
  // benchmark.json "options": {"apply_head_pose": true}.
  bool apply_head_pose = false;
};

struct GtSequence {
  SequenceSpec spec;                     // frames filled in (never empty after loading)
  PinholeCamera camera;                  // the KRT camera named by spec.camera
  std::vector<std::string> mesh_paths;   // per frame
  std::shared_ptr<const FrameSource> source;  // every frame present; camera fixed
};

struct GtDataset {
  std::string dir;
  BenchmarkSpec spec;
  Topology topology;               // regions and keypoints7 of the GT topology
  std::vector<GtSequence> sequences;
};

// Loads and checks the whole tree up front (every file exists, KRT camera names resolve, frame
// lists are consistent); mesh contents are read lazily by the FrameSources, which check vertex
// counts against the topology. Throws InputError naming the file and the problem.
GtDataset LoadGroundTruth(const std::string& dir, const GtOptions& options = {});

}  // namespace ssme
