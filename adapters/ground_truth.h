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
  // benchmark.json "options": {"apply_head_pose": true}. Direction: X_world = R X_head + t (the
  // file maps the head frame to the KRT world frame, as Multiface's own loader composes it with the
  // KRT extrinsics: cam_from_head = [R_C R | R_C t + t_C]).
  bool apply_head_pose = false;
};

struct GtSequence {
  SequenceSpec spec;                          // frames filled in (never empty after loading)
  PinholeCamera camera;                       // the KRT camera named by spec.camera
  std::vector<std::string> mesh_paths;        // per frame
  std::shared_ptr<const FrameSource> source;  // every frame present; camera fixed
};

struct GtDataset {
  std::string dir;
  BenchmarkSpec spec;
  Topology topology;  // regions and keypoints7 of the GT topology
  std::vector<GtSequence> sequences;
};

// Frames of a sequence (SPEC 5): benchmark.json "frames"; else the lines "<segment> <frame>" of
// DIR/<subject>/frame_list.txt for that segment (file order); else, also when frame_list.txt has
// no line for the segment, the stems of the segment's .obj/.bin files, sorted numerically when all
// are digits, else lexicographically. A frame with both <frame>.obj and <frame>.bin reads the
// .obj. Triangles: the first frame's .obj when every frame is an .obj; else the topology's
// "triangles"; else the first .obj file of the segment (sorted by name). Every .obj frame must have
// exactly these triangles.
//
// Loads and checks the whole tree up front (every file exists, KRT camera names resolve, frame
// lists are consistent); mesh contents are read lazily by the FrameSources, which check vertex
// counts against the topology. Throws InputError naming the file and the problem.
GtDataset LoadGroundTruth(const std::string& dir, const GtOptions& options = {});

// Reads a <frame>_transform.txt: 3 lines of 4 numbers [R|t] (a 4th line "0 0 0 1" is accepted);
// R must be a rotation (|R^T R - I| <= 1e-4, det > 0). The result maps head to world.
Rigid3d ReadHeadPose(const std::string& path);

}  // namespace ssme
