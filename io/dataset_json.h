#pragma once

// The JSON files of protocol 5 with schema checks: benchmark.json, method.json, cameras.json and
// topology descriptors. Errors name the file and the JSON path ("sequences[3].camera").

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.h"
#include "core/topology.h"
#include "io/file_io.h"

namespace ssme {

struct SequenceSpec {
  std::string id;
  std::string subject;
  std::string segment;
  std::string camera;               // KRT camera name
  std::vector<std::string> frames;  // empty: take frame_list.txt, else the mesh files (protocol 5)
};

struct BenchmarkSpec {
  std::string name;
  int width = 0, height = 0;  // image_size
  std::string units = "mm";
  std::string topology;  // path relative to the GT dir, or a name shipped in regions/
  std::vector<SequenceSpec> sequences;
  nlohmann::ordered_json options;  // optional "options" object, e.g. {"apply_head_pose": true}
};

struct MethodSpec {
  std::string name;
  std::string adapter;
  std::string topology;  // path relative to the method folder, or a shipped name
  std::string category;  // "single-image" | "sequence"
  nlohmann::ordered_json options = nlohmann::ordered_json::object();
};

// cameras.json of the perspective adapter: one camera for all frames, or one per frame.
struct CameraJson {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Distortion dist;
};
struct CamerasFile {
  int width = 0, height = 0;                 // image_size
  std::optional<CameraJson> camera;          // "camera"
  std::map<std::string, CameraJson> frames;  // "frames"
};

// Limit: a sequence of more frames (benchmark.json "frames", frame_list.txt lines of
// one segment, mesh files of one segment, cameras.json "frames") is refused before it is stored.
inline constexpr size_t kMaxSequenceFrames = 1'000'000;

// Size limits of the JSON files, per kind (protocol 6.5). Each is far above what the kind holds in
// practice (a 150-frame cameras.json is 40 kB, a 3DDFA-V2 topology 2 MB) and low enough that
// a file at its limit is read within the memory bound of ReadJsonFile.
inline constexpr size_t kMaxBenchmarkJsonBytes = size_t{4} << 20;
inline constexpr size_t kMaxMethodJsonBytes = size_t{1} << 20;
// cameras.json, cams.json and the trackers' per-sequence camera files (tracker.json,
// hrn_cams.json).
inline constexpr size_t kMaxCameraJsonBytes = size_t{16} << 20;
inline constexpr size_t kMaxTopologyJsonBytes = size_t{32} << 20;
// The project's own outputs read back: results, cache records, run manifests.
inline constexpr size_t kMaxOutputJsonBytes = size_t{64} << 20;

// Parses a JSON file of at most `max_bytes` (UTF-8, checked by nlohmann); a syntax error becomes
// InputError "<file>:<line>:<column>: invalid JSON: ...". Also refused: a key given twice
// in one object, nesting deeper than 64 levels, and a structure whose parsed form would need more
// than 3 x the file size + 64 MiB of memory (many tiny containers: `[[],[],...]` costs some
// 30 bytes of memory per byte of text), so that reading any accepted file peaks below
// 4 x its size + 100 MB (protocol 6.5). Objects are built in linear time (nlohmann's
// ordered_json parser is quadratic in the number of keys of an object).
nlohmann::ordered_json ReadJsonFile(const std::string& path, size_t max_bytes);

// Schema errors read "<file>: <json path>: <problem>", e.g. "gt/benchmark.json:
// sequences[2].camera: missing". Unknown keys are ignored (forward compatibility).
// benchmark.json: name, topology, sequences[].camera non-empty strings; image_size two integers in
// [1, 16384]; units optional, "mm" if given (the only unit); sequences non-empty, ids unique and
// safe file names (as are subject, segment and frames[]); frames optional but not empty, no
// duplicates; options optional object.
BenchmarkSpec ReadBenchmarkJson(const std::string& path);
// method.json: name (a safe file name), adapter, topology; category "single-image" | "sequence";
// options optional object.
MethodSpec ReadMethodJson(const std::string& path);
// cameras.json: image_size as above; exactly one of "camera" and "frames" (non-empty, at most
// kMaxSequenceFrames, keys safe file names). Each camera: K, R 3x3, t [3], dist optional with 4, 5
// or 8 numbers, all finite, and accepted by ToPinholeCamera.
CamerasFile ReadCamerasJson(const std::string& path);
// Topology descriptor: name, num_vertices in [1, 10 M], regions (an object, at most 32, file
// order kept) of vertex ids < num_vertices; keypoints7 optional, exactly 7 entries
// {"vertex": i} or {"triangle": [a, b, c], "bary": [w0, w1, w2]} (finite, sum 1 within 1e-6);
// triangles optional [[a, b, c], ...] with ids < num_vertices.
Topology ReadTopologyJson(const std::string& path);
Topology ParseTopologyJson(const nlohmann::ordered_json& json, const std::string& source_name);
void WriteTopologyJson(const std::string& path, const Topology& topology);
// The bytes WriteTopologyJson writes (for writers that go through WriteFileAtomic).
std::string TopologyJsonText(const Topology& topology);

// Converts a CameraJson into a pinhole camera (fx = K00, fy = K11, cx = K02, cy = K12,
// cam_from_world = (R, t)), rejecting non-finite values, non-zero skew K01 or K10,
// K[2] != (0, 0, 1), non-positive focal lengths and a non-rotation R (|R^T R - I|_F > 1e-4 or
// det R < 0). Errors read "<where>: <problem>".
PinholeCamera ToPinholeCamera(const CameraJson& camera, const std::string& where);

}  // namespace ssme
