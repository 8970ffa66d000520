#pragma once

// `ssme_eval prepare` (protocol 5.20): a benchmark.json (protocol 5.3) for a Multiface download,
// read in place. The download is already a ground-truth tree (protocol 5.1):
//   ROOT/m--<date>--<n>--<id>--GHS/KRT
//   ROOT/m--.../frame_list.txt                          lines "<segment> <frame>"
//   ROOT/m--.../tracked_mesh/<segment>/<frame>.obj|.bin [+ <frame>_transform.txt]
//   ROOT/m--.../images/<segment>/<camera>/<frame>.png
// so only ROOT/benchmark.json is missing; no mesh is copied or linked. The plan below says which
// (subject, segment, camera) become sequences, with what frames and image size, and what could
// not be used and why; the program writes the file.

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "io/dataset_json.h"

namespace ssme {

struct MultifacePrepareOptions {
  std::string root;      // the download: a folder of subject folders
  std::string topology;  // a descriptor file (relative to the working folder or absolute), else a
                         // shipped name; written relative to the root when the file lies in it
  std::string name = "multiface";  // benchmark.json "name"
  // The farthest-point rule: per subject and segment, this many cameras (>= 1).
  int cameras_per_segment = 3;
  // Instead of the rule: a text file of lines "<subject> <segment> <camera>" (whitespace
  // separated; blank lines and lines starting with '#' skipped), one sequence each, in file order.
  std::string sequences_file;
};

// A camera's viewing direction: its optical axis in the KRT world frame, R^T (0, 0, 1) for
// KRT's world-to-camera R (the third row of R), unit length.
struct CameraAxis {
  std::string name;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
};

// Farthest-point sampling of viewing directions (protocol 5.20): the first camera is the one whose
// axis is closest in angle to `frontal` (the mean axis of the subject's whole KRT rig: a rig
// surrounds the face, so its mean axis looks at the face from the front); each next one is the
// camera whose smallest angle to the cameras already chosen is largest. Angles are compared as
// cosines; values within 1e-9 are ties, won by the name that sorts first (byte order), as is the
// first choice when |frontal| < 1e-9. Returns min(k, candidates.size()) indices into `candidates`,
// in the order chosen. Deterministic: the order of `candidates` does not matter.
std::vector<size_t> SelectDiverseCameras(const std::vector<CameraAxis>& candidates,
                                         const Eigen::Vector3d& frontal, size_t k);

// Something of the download that is not used, and why. `segment` and `camera` may be empty (the
// whole subject, or the whole segment).
struct PrepareSkip {
  std::string subject, segment, camera;
  std::string reason;
};

struct PrepareSegment {
  std::string name;
  size_t frames = 0;
  size_t cameras_with_images = 0;    // the rule's candidates (every frame has an image); 0: a list
  std::vector<std::string> cameras;  // chosen, in the order chosen (or the file's order)
};

struct PrepareSubject {
  std::string name;
  bool usable = false;  // KRT and frame_list.txt were read (else the reason is in `skipped`)
  size_t krt_cameras = 0;
  size_t listed_segments = 0, listed_frames = 0;  // frame_list.txt
  bool head_pose = false;  // the used segments have <frame>_transform.txt (protocol 5.5)
  std::vector<PrepareSegment> segments;  // the used ones
};

struct MultifacePreparePlan {
  std::string root;
  std::string benchmark_path;  // ROOT/benchmark.json
  std::string selection;       // "farthest-point, K cameras per segment" or the list file
  std::string image_source;    // the image the size was read from (one per camera was read)
  BenchmarkSpec definition;    // what benchmark.json will hold
  uint32_t topology_vertices = 0;
  std::vector<PrepareSubject> subjects;  // the subject folders found, sorted by name
  std::vector<PrepareSkip> skipped;
  std::vector<std::string> warnings;
};

// Scans the download and builds the plan. Throws InputError (exit 3) naming the path (and line)
// for: a root that is not a folder or has no m--*--GHS folder; a malformed KRT or frame_list.txt;
// a malformed selection file line, or one naming a subject, segment or KRT camera that does not
// exist or whose meshes or images are incomplete; a topology whose vertex count differs from the
// meshes; images of different sizes among the chosen cameras; nothing usable at all. Throws
// UsageError (exit 2) for cameras_per_segment < 1 and a --topology that is neither a file nor a
// shipped descriptor.
MultifacePreparePlan PlanMultifaceBenchmark(const MultifacePrepareOptions& options);

// benchmark.json's content (protocol 5.3): name, image_size, units, topology, sequences with
// explicit frames. Written with dump(1) and a final newline, the bytes depend only on the plan.
nlohmann::ordered_json BenchmarkJson(const BenchmarkSpec& definition);

// What was found and what not (stderr of `ssme_eval prepare`).
void PrintPreparePlan(const MultifacePreparePlan& plan, std::ostream& out);

}  // namespace ssme
