#pragma once

// The synthetic subjects laid out as a Multiface download (synthetic/README.md, "Multiface
// layout"), the input of `ssme_eval prepare` (protocol 5.20):
//   OUT/m--20240101--<nnnn>--<id>--GHS/KRT                    the 5-camera rig (rig.h)
//   OUT/m--.../frame_list.txt                                  "<segment> <frame>" lines
//   OUT/m--.../tracked_mesh/<segment>/<frame>.obj, <frame>.bin head-relative vertices
//   OUT/m--.../tracked_mesh/<segment>/<frame>_transform.txt    the head pose [R|t]
//   OUT/m--.../images/<segment>/<camera>/<frame>.png           uniform grey, the camera's size
// No benchmark.json and no predictions: `ssme_eval prepare OUT --topology synthetic_gt` writes the
// former. The meshes are the synthetic_gt topology, identity + expression in the canonical frame,
// and the transforms the head motion of motion.h (never the identity), so that
// X_world = R X_head + t (protocol 5.5) is the posed face the rig sees.
// The same config and seed give byte-identical files.

#include <cstdint>
#include <string>
#include <vector>

namespace ssme::synthetic {

struct MultifaceTreeConfig {
  std::string size = "tiny";
  int num_subjects = 1;
  int segments_per_subject = 2;
  int num_frames = 12;   // per segment; frame numbers step by 3, as Multiface lists them
  double scale = 0.125;  // image resolution relative to 1334 x 2048 (K scaled accordingly)
  uint64_t seed = 1;
};

// "tiny": 1 subject x 2 segments x 12 frames at 1/8 resolution (167 x 256), for tests;
// "demo": 2 subjects x 2 segments x 30 frames at 1/4; "full": 6 subjects x 5 segments x 90 frames
// at 1334 x 2048. Throws UsageError for another name.
MultifaceTreeConfig MultifaceTreeConfigForSize(const std::string& size);

// The subject folder name of subject `index` (0-based): m--20240101--<index, 4 digits>--<9000001 +
// index>--GHS.
std::string MultifaceSubjectName(int index);

// The segment names of one subject, in frame_list.txt order: E001_jaw_open, E002_smile,
// E003_cheek_puff, E004_jaw_open, ...
std::vector<std::string> MultifaceSegmentNames(int segments_per_subject);

// Writes the tree into `out_dir` (created; existing files are overwritten). Returns the subject
// folder names. Throws InputError when a file cannot be written.
std::vector<std::string> GenerateMultifaceTree(const MultifaceTreeConfig& config,
                                               const std::string& out_dir);

}  // namespace ssme::synthetic
