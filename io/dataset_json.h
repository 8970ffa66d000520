#pragma once

// The JSON files of SPEC 5 with schema checks: benchmark.json, method.json, cameras.json and
// topology descriptors. Errors name the file and the JSON path ("sequences[3].camera").

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/topology.h"

namespace ssme {

struct SequenceSpec {
  std::string id;
  std::string subject;
  std::string segment;
  std::string camera;               // KRT camera name
  std::vector<std::string> frames;  // empty: take frame_list.txt, else the mesh files (SPEC 5)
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
  int width = 0, height = 0;  // image_size
  std::optional<CameraJson> camera;           // "camera"
  std::map<std::string, CameraJson> frames;  // "frames"
};

// Parses a JSON file (size-limited, UTF-8); InputError with the file and line on a syntax error.
nlohmann::ordered_json ReadJsonFile(const std::string& path);

BenchmarkSpec ReadBenchmarkJson(const std::string& path);
MethodSpec ReadMethodJson(const std::string& path);
CamerasFile ReadCamerasJson(const std::string& path);
// Topology descriptor; regions keep the file's order; keypoints7 must have 7 entries if present;
// every index < num_vertices; barycentric weights finite and summing to 1 within 1e-6.
Topology ReadTopologyJson(const std::string& path);
Topology ParseTopologyJson(const nlohmann::ordered_json& json, const std::string& source_name);
void WriteTopologyJson(const std::string& path, const Topology& topology);

// Converts a CameraJson into a pinhole camera, rejecting non-zero skew, K[2] != (0,0,1),
// non-positive focal lengths, a non-rotation R, and more than 8 distortion coefficients.
PinholeCamera ToPinholeCamera(const CameraJson& camera, const std::string& where);

}  // namespace ssme
