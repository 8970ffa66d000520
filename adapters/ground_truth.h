#pragma once

// Ground truth in the Multiface layout (protocol 5):
//   DIR/benchmark.json, DIR/<subject>/KRT, DIR/<subject>/frame_list.txt (optional),
//   DIR/<subject>/tracked_mesh/<segment>/<frame>.obj | <frame>.bin [, <frame>_transform.txt]

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/sequence.h"
#include "core/topology.h"
#include "io/dataset_json.h"

namespace ssme {

struct GtOptions {
  // The head pose rule (protocol 5.5) for every sequence; when set it overrides benchmark.json
  // "options": {"apply_head_pose": ...}. Unset and absent there: each sequence applies its
  // <frame>_transform.txt files when every frame has one, none when no frame has one, and is an
  // InputError when only some have one. true: every frame needs one; false: they are ignored.
  // Direction: X_world = R X_head + t (the file maps the head frame to the KRT world frame, as
  // Multiface's own loader composes it with the KRT extrinsics: cam_from_head =
  // [R_C R | R_C t + t_C]).
  std::optional<bool> apply_head_pose;
};

struct GtSequence {
  SequenceSpec definition;              // frames filled in (never empty after loading)
  std::string frames_source;            // where the frame list came from, for messages
  PinholeCamera camera;                 // the KRT camera named by definition.camera
  std::vector<std::string> mesh_paths;  // per frame
  // Head pose (protocol 5.5): whether the transforms are applied, the files applied (one per frame
  // when applied, else empty) and how many frames have a transform file (applied or ignored).
  bool head_pose_applied = false;
  std::vector<std::string> head_pose_paths;
  size_t head_pose_files = 0;
  // Frame spacing (protocol 5.6): the usual step of the frame numbers and the steps unlike it.
  FrameSpacing spacing;
  std::shared_ptr<const FrameSource> source;  // every frame present; camera fixed
};

struct GtDataset {
  std::string dir;
  BenchmarkSpec definition;
  Topology topology;  // regions and keypoints7 of the GT topology
  std::vector<GtSequence> sequences;
};

// Frames of a sequence (protocol 5.4): benchmark.json "frames"; else the lines "<segment> <frame>"
// of DIR/<subject>/frame_list.txt for that segment (file order); else, also when frame_list.txt
// has no line for the segment, the stems of the segment's .obj/.bin files, sorted numerically when
// all are digits, else lexicographically. A frame with both <frame>.obj and <frame>.bin reads the
// .obj. Triangles: the first frame's .obj when every frame is an .obj; else the topology's
// "triangles"; else the first .obj file of the segment (sorted by name). Every .obj frame must have
// exactly these triangles. Head pose files are read here (protocol 5.5, GtOptions).
//
// Loads and checks the whole tree up front (every file exists, KRT camera names resolve, frame
// lists are consistent, head poses are rotations); mesh contents are read lazily by the
// FrameSources, which check vertex counts against the topology. Throws InputError naming the file
// and the problem.
GtDataset LoadGroundTruth(const std::string& dir, const GtOptions& options = {});

// Reads a <frame>_transform.txt: 3 lines of 4 numbers [R|t] (a 4th line "0 0 0 1" is accepted);
// R must be a rotation (|R^T R - I| <= 1e-4, det > 0). The result maps head to world.
Rigid3d ReadHeadPose(const std::string& path);

// The usual step and the gaps of a frame list (protocol 5.6): when every name is digits (at most
// 18 significant ones) and there are at least 2 frames, the step is the median of the differences
// of consecutive frame numbers (the lower middle value for an even count) and every difference
// unlike it is a gap; otherwise no step and no gaps.
FrameSpacing ComputeFrameSpacing(const std::vector<std::string>& frames);

// The warning of a gap (plan and results): "frame gap: 000105 -> 000111 is a step of 6, the usual
// step is 3".
std::string FrameGapWarning(const FrameGap& gap, int64_t usual_step);

}  // namespace ssme
