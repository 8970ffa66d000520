#pragma once

// The synthetic Multiface-style subset (synthetic/README.md documents every model):
//   OUT/gt/benchmark.json, OUT/gt/<subject>/{KRT, frame_list.txt,
//   tracked_mesh/<segment>/{<frame>.bin, <frame>_transform.txt}} (head-relative meshes and the
//   head pose, as Multiface stores them), OUT/pred/<tracker>/method.json,
//   OUT/pred/<tracker>/<sequence id>/... in the tracker's native adapter conventions
//   (docs/adapters.md).
// Everything is a function of the config and the seed: the same inputs give byte-identical files.

#include <cstdint>
#include <string>
#include <vector>

namespace ssme::synthetic {

struct SynthConfig {
  std::string size = "demo";  // name, recorded in benchmark.json
  int num_sequences = 3;
  int num_frames = 60;  // per sequence, 30 fps
  int num_subjects = 2;
  double scale = 0.25;  // image resolution relative to 1334 x 2048 (K scaled accordingly)
  uint64_t seed = 1;
};

// "demo": 3 sequences x 60 frames, 2 subjects, 1/4 resolution (334 x 512).
// "full": the paper's scale, 86 sequences x 90 frames, 6 subjects, 1334 x 2048.
// "tiny": 2 sequences x 12 frames at 1/8 resolution (tests).
// Throws UsageError for another name.
SynthConfig ConfigForSize(const std::string& size);

// The simulated trackers' folder names, in the order they are written.
std::vector<std::string> TrackerFolders();

// Writes OUT/gt and OUT/pred (creating folders; existing files are overwritten). Throws
// InputError when a file cannot be written.
void GenerateDataset(const SynthConfig& config, const std::string& out_dir);

// Writes synthetic_gt.json, synthetic_bfm_like.json, synthetic_flame_like.json (the descriptors
// committed in regions/) into `dir`.
void WriteTopologyDescriptors(const std::string& dir);

}  // namespace ssme::synthetic
