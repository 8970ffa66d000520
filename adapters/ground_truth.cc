#include "adapters/ground_truth.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/file_io.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "regions/shipped.h"

namespace ssme {

namespace fs = std::filesystem;

namespace {

// Protocol 1.6: the range of the GT mesh's projected size in every frame.
constexpr double kMinGtProjectedPixels = 1;
constexpr double kMaxGtProjectedImages = 100;

using adapter_internal::IsFile;
using adapter_internal::SplitWhitespace;

bool AllDigits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Numeric order for digit names ("2" < "10"); equal values ("01" vs "1") fall back to the string.
void SortFrameNames(std::vector<std::string>* names) {
  const bool numeric = std::all_of(names->begin(), names->end(), AllDigits);
  if (!numeric) {
    std::sort(names->begin(), names->end());
    return;
  }
  std::sort(names->begin(), names->end(), [](const std::string& a, const std::string& b) {
    const size_t za = a.find_first_not_of('0'), zb = b.find_first_not_of('0');
    const std::string_view da = za == std::string::npos ? "" : std::string_view(a).substr(za);
    const std::string_view db = zb == std::string::npos ? "" : std::string_view(b).substr(zb);
    if (da.size() != db.size()) return da.size() < db.size();
    if (da != db) return da < db;
    return a < b;
  });
}

bool ParseDouble(const std::string& token, double* value) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  const auto result = std::from_chars(begin, end, *value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(*value);
}

std::string JoinNames(const std::vector<std::string>& names, size_t max_shown) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < max_shown; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > max_shown) out += fmt::format(", ... ({} more)", names.size() - max_shown);
  return out;
}

// Lines "<segment> <frame>" of frame_list.txt for one segment, in file order.
std::vector<std::string> ReadFrameList(const std::string& path, const std::string& segment) {
  const std::string text = ReadFileToString(path, size_t{64} << 20);
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> frames;
  std::set<std::string> seen;
  for (int line_number = 1; std::getline(in, line); ++line_number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    if (tokens.size() != 2) {
      throw InputError(fmt::format("{}:{}: expected \"<segment> <frame>\", found {} fields", path,
                                   line_number, tokens.size()));
    }
    if (tokens[0] != segment) continue;
    // Frame names become file names of outputs (error maps): one safe path component.
    if (const std::string reason = UnsafeFileNameReason(tokens[1]); !reason.empty()) {
      throw InputError(fmt::format("{}:{}: frame name cannot be used as a file name ({})", path,
                                   line_number, reason));
    }
    if (!seen.insert(tokens[1]).second) {
      throw InputError(fmt::format("{}:{}: frame {} of segment {} is listed twice", path,
                                   line_number, tokens[1], segment));
    }
    if (frames.size() == kMaxSequenceFrames) {
      throw InputError(fmt::format("{}:{}: segment {} has more than {} frames: refusing to read",
                                   path, line_number, segment, kMaxSequenceFrames));
    }
    frames.push_back(tokens[1]);
  }
  return frames;
}

struct FrameFile {
  std::string path;
  bool is_obj = false;
  std::optional<Rigid3d> world_from_head;  // set when the head pose is applied
};

class GtFrameSource : public FrameSource {
 public:
  GtFrameSource(std::vector<std::string> names, std::vector<FrameFile> files,
                std::vector<Triangle> triangles, std::string triangles_source, PinholeCamera camera,
                uint32_t num_vertices, int width, int height, std::string camera_where)
      : names_(std::move(names)),
        files_(std::move(files)),
        triangles_(std::move(triangles)),
        triangles_source_(std::move(triangles_source)),
        camera_(camera),
        num_vertices_(num_vertices),
        width_(width),
        height_(height),
        camera_where_(std::move(camera_where)) {}

  size_t NumFrames() const override { return names_.size(); }
  bool HasFrame(size_t t) const override { return t < names_.size(); }
  const std::vector<Triangle>& Triangles() const override { return triangles_; }
  std::string FrameName(size_t t) const override {
    return t < names_.size() ? names_[t] : fmt::format("#{}", t);
  }

  MeshFrame LoadFrame(size_t t) const override {
    if (t >= names_.size()) {
      throw InputError(fmt::format("GT frame index {} out of range ({} frames)", t, names_.size()));
    }
    const FrameFile& file = files_[t];
    MeshFrame frame;
    frame.camera = camera_;
    if (file.is_obj) {
      TriangleMesh mesh = ReadMesh(file.path);
      if (mesh.NumVertices() != num_vertices_) {
        throw InputError(fmt::format("{}: {} vertices, but the GT topology has {}", file.path,
                                     mesh.NumVertices(), num_vertices_));
      }
      if (mesh.triangles != triangles_) {
        throw InputError(fmt::format(
            "{}: triangles differ from those of {} (every frame must share one triangle list)",
            file.path, triangles_source_));
      }
      frame.vertices = std::move(mesh.vertices);
    } else {
      frame.vertices = ReadMultifaceBin(file.path, num_vertices_);
      for (size_t i = 0; i < frame.vertices.size(); ++i) {
        if (!frame.vertices[i].allFinite()) {
          throw InputError(fmt::format("{}: byte {}: non-finite vertex {}", file.path, 12 * i, i));
        }
      }
    }
    if (file.world_from_head) {
      for (Eigen::Vector3f& v : frame.vertices) {
        v = (*file.world_from_head * v.cast<double>()).cast<float>();
      }
    }
    CheckProjectedSize(frame, t);
    return frame;
  }

 private:
  // Protocol 1.6: the GT camera must show the GT mesh at a measurable size, neither sub-pixel nor
  // beyond 100 times the image (a focal length off by powers of ten, a mesh in the wrong units):
  // else every prediction would be scored against a meaningless GT flow. Vertices behind the
  // camera are left out; a frame with none in front is left to the coverage rule of 2.8.
  void CheckProjectedSize(const MeshFrame& frame, size_t t) const {
    Eigen::AlignedBox2d box;
    for (const Eigen::Vector3f& v : frame.vertices) {
      Eigen::Vector2d pixel;
      if (camera_.Project(v.cast<double>(), &pixel)) box.extend(pixel);
    }
    if (box.isEmpty()) return;
    const double size = box.sizes().maxCoeff();
    const double image = std::max(width_, height_);
    if (!(size >= kMinGtProjectedPixels && size <= kMaxGtProjectedImages * image)) {
      throw InputError(fmt::format(
          "{}: frame {} ({}): the camera shows the GT mesh {:.4g} px across in a {}x{} image; "
          "it must be between {} px and {} times the image's larger side (protocol 1.6): check "
          "the KRT intrinsics, benchmark.json image_size and the mesh units",
          camera_where_, names_[t], files_[t].path, size, width_, height_, kMinGtProjectedPixels,
          kMaxGtProjectedImages));
    }
  }

  std::vector<std::string> names_;
  std::vector<FrameFile> files_;
  std::vector<Triangle> triangles_;
  std::string triangles_source_;
  PinholeCamera camera_;
  uint32_t num_vertices_;
  int width_, height_;
  std::string camera_where_;  // the sequence and its KRT camera, for messages
};

// The KRT camera named by the sequence (DIR/<subject>/KRT, each file read once per run).
PinholeCamera FindCamera(const fs::path& subject_dir, const SequenceSpec& definition,
                         const std::string& where,
                         std::map<std::string, std::vector<KrtCamera>>* krt_cache) {
  const std::string krt_path = (subject_dir / "KRT").string();
  auto cached = krt_cache->find(krt_path);
  if (cached == krt_cache->end()) {
    if (!IsFile(krt_path)) throw InputError(fmt::format("{}: {} does not exist", where, krt_path));
    cached = krt_cache->emplace(krt_path, ReadKrt(krt_path)).first;
  }
  std::string names;
  for (const KrtCamera& camera : cached->second) {
    if (camera.name == definition.camera) return camera.camera;
    names += (names.empty() ? "" : ", ") + camera.name;
  }
  throw InputError(fmt::format("{}: camera \"{}\" is not in {} (cameras: {})", where,
                               definition.camera, krt_path, names));
}

// Mesh files of a segment folder: stem -> (has .obj, has .bin), sorted by stem.
using MeshFiles = std::map<std::string, std::pair<bool, bool>>;

MeshFiles ListMeshFiles(const fs::path& mesh_dir, const std::string& where) {
  std::error_code ec;
  if (!fs::is_directory(mesh_dir, ec)) {
    throw InputError(fmt::format("{}: mesh folder {} does not exist", where, mesh_dir.string()));
  }
  MeshFiles mesh_files;
  for (const auto& entry : fs::directory_iterator(mesh_dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string ext = entry.path().extension().string();
    const std::string stem = entry.path().stem().string();
    if (ext != ".obj" && ext != ".bin") continue;
    if (mesh_files.size() == kMaxSequenceFrames && !mesh_files.count(stem)) {
      throw InputError(fmt::format("{}: {} has more than {} meshes: refusing to read", where,
                                   mesh_dir.string(), kMaxSequenceFrames));
    }
    if (ext == ".obj") mesh_files[stem].first = true;
    if (ext == ".bin") mesh_files[stem].second = true;
  }
  if (ec) {
    throw InputError(fmt::format("{}: cannot list {}: {}", where, mesh_dir.string(), ec.message()));
  }
  return mesh_files;
}

// The frame list of protocol 5.4; `source` receives the file or folder it came from.
std::vector<std::string> ListFrames(const SequenceSpec& definition, const fs::path& subject_dir,
                                    const fs::path& mesh_dir, const MeshFiles& mesh_files,
                                    const std::string& benchmark_frames, const std::string& where,
                                    std::string* source) {
  std::vector<std::string> frames = definition.frames;
  if (!frames.empty()) {
    std::set<std::string> seen;
    for (const std::string& frame : frames) {
      if (!seen.insert(frame).second) {
        throw InputError(fmt::format("{}: frame \"{}\" is listed twice", where, frame));
      }
    }
    *source = benchmark_frames;
    return frames;
  }
  const fs::path frame_list = subject_dir / "frame_list.txt";
  if (IsFile(frame_list)) {
    frames = ReadFrameList(frame_list.string(), definition.segment);
    *source = frame_list.string();
  }
  if (frames.empty()) {
    for (const auto& [stem, kinds] : mesh_files) frames.push_back(stem);
    SortFrameNames(&frames);
    *source = mesh_dir.string();
  }
  if (frames.empty()) {
    throw InputError(
        fmt::format("{}: no frames: {} has no .obj or .bin meshes", where, mesh_dir.string()));
  }
  return frames;
}

// The mesh file of every frame (the .obj when a frame has both).
std::vector<FrameFile> FrameMeshFiles(const std::vector<std::string>& frames,
                                      const fs::path& mesh_dir, const MeshFiles& mesh_files,
                                      const std::string& where) {
  std::vector<FrameFile> files(frames.size());
  for (size_t t = 0; t < frames.size(); ++t) {
    const auto it = mesh_files.find(frames[t]);
    if (it == mesh_files.end()) {
      throw InputError(fmt::format("{}: frame {}: neither {}.obj nor {}.bin exists in {}", where,
                                   frames[t], frames[t], frames[t], mesh_dir.string()));
    }
    files[t].is_obj = it->second.first;
    files[t].path = (mesh_dir / (frames[t] + (files[t].is_obj ? ".obj" : ".bin"))).string();
  }
  return files;
}

// The head pose rule of protocol 5.5: reads the transforms into `files` when they are applied.
void AttachHeadPoses(const std::vector<std::string>& frames, const fs::path& mesh_dir,
                     std::optional<bool> apply_head_pose, const std::string& where,
                     std::vector<FrameFile>* files, GtSequence* sequence) {
  std::vector<std::string> paths(frames.size());
  std::vector<std::string> without;
  for (size_t t = 0; t < frames.size(); ++t) {
    paths[t] = (mesh_dir / (frames[t] + "_transform.txt")).string();
    if (!IsFile(paths[t])) without.push_back(frames[t]);
  }
  sequence->head_pose_files = frames.size() - without.size();
  if (apply_head_pose == false) return;
  if (apply_head_pose == true && !without.empty()) {
    const size_t t = std::find(frames.begin(), frames.end(), without[0]) - frames.begin();
    throw InputError(fmt::format(
        "{}: frame {}: head pose {} does not exist (apply_head_pose is true; {} of {} frames have "
        "no transform file)",
        where, frames[t], paths[t], without.size(), frames.size()));
  }
  if (without.size() == frames.size()) return;
  if (!without.empty()) {
    throw InputError(fmt::format(
        "{}: {} of {} frames have no head pose <frame>_transform.txt in {} while the others have "
        "one: {}; give every frame a transform file or none, or set \"options\": "
        "{{\"apply_head_pose\": false}} in benchmark.json (protocol 5.5)",
        where, without.size(), frames.size(), mesh_dir.string(), JoinNames(without, 5)));
  }
  for (size_t t = 0; t < frames.size(); ++t) (*files)[t].world_from_head = ReadHeadPose(paths[t]);
  sequence->head_pose_applied = true;
  sequence->head_pose_paths = std::move(paths);
}

// The shared triangle list (protocol 5.1: .bin meshes take the topology's, else the first .obj's).
std::vector<Triangle> SharedTriangles(const std::vector<FrameFile>& files, const fs::path& mesh_dir,
                                      const MeshFiles& mesh_files, const Topology& topology,
                                      const std::string& where, std::string* triangles_source) {
  const bool all_obj =
      std::all_of(files.begin(), files.end(), [](const FrameFile& f) { return f.is_obj; });
  std::vector<Triangle> triangles;
  std::string first_obj;
  if (all_obj) {
    first_obj = files[0].path;
  } else if (topology.triangles) {
    triangles = *topology.triangles;
    *triangles_source = "the GT topology's \"triangles\"";
  } else {
    for (const auto& [stem, kinds] : mesh_files) {
      if (kinds.first) {
        first_obj = (mesh_dir / (stem + ".obj")).string();
        break;
      }
    }
    if (first_obj.empty()) {
      throw InputError(fmt::format(
          "{}: the .bin meshes of {} carry no triangles, and neither the GT topology has a "
          "\"triangles\" key nor the segment an .obj",
          where, mesh_dir.string()));
    }
  }
  if (!first_obj.empty()) {
    TriangleMesh mesh = ReadMesh(first_obj);
    if (mesh.NumVertices() != topology.num_vertices) {
      throw InputError(fmt::format("{}: {} vertices, but the GT topology has {}", first_obj,
                                   mesh.NumVertices(), topology.num_vertices));
    }
    triangles = std::move(mesh.triangles);
    *triangles_source = first_obj;
  }
  if (triangles.empty()) {
    throw InputError(fmt::format("{}: no triangles ({})", where, *triangles_source));
  }
  return triangles;
}

GtSequence LoadSequence(const std::string& dir, const std::string& benchmark_path,
                        const SequenceSpec& definition, size_t index, const Topology& topology,
                        int width, int height, std::optional<bool> apply_head_pose,
                        std::map<std::string, std::vector<KrtCamera>>* krt_cache) {
  const std::string where =
      fmt::format("{}: sequences[{}] (\"{}\")", benchmark_path, index, definition.id);
  const fs::path subject_dir = fs::path(dir) / definition.subject;
  std::error_code ec;
  if (!fs::is_directory(subject_dir, ec)) {
    throw InputError(
        fmt::format("{}: subject folder {} does not exist", where, subject_dir.string()));
  }
  GtSequence sequence;
  sequence.definition = definition;
  sequence.camera = FindCamera(subject_dir, definition, where, krt_cache);

  const fs::path mesh_dir = subject_dir / "tracked_mesh" / definition.segment;
  const MeshFiles mesh_files = ListMeshFiles(mesh_dir, where);
  const std::vector<std::string> frames =
      ListFrames(definition, subject_dir, mesh_dir, mesh_files,
                 fmt::format("{}: sequences[{}].frames", benchmark_path, index), where,
                 &sequence.frames_source);
  std::vector<FrameFile> files = FrameMeshFiles(frames, mesh_dir, mesh_files, where);
  for (const FrameFile& file : files) sequence.mesh_paths.push_back(file.path);
  AttachHeadPoses(frames, mesh_dir, apply_head_pose, where, &files, &sequence);
  std::string triangles_source;
  std::vector<Triangle> triangles =
      SharedTriangles(files, mesh_dir, mesh_files, topology, where, &triangles_source);

  sequence.definition.frames = frames;
  sequence.spacing = ComputeFrameSpacing(frames);
  sequence.source = std::make_shared<GtFrameSource>(
      frames, std::move(files), std::move(triangles), triangles_source, sequence.camera,
      topology.num_vertices, width, height,
      fmt::format("{}: camera \"{}\" of {}", where, definition.camera,
                  (subject_dir / "KRT").string()));
  return sequence;
}

// benchmark.json "options" (protocol 5.3): only apply_head_pose, a boolean.
std::optional<bool> HeadPoseOption(const BenchmarkSpec& definition,
                                   const std::string& benchmark_path) {
  std::optional<bool> apply_head_pose;
  if (definition.options.is_object()) {
    for (const auto& [key, value] : definition.options.items()) {
      if (key != "apply_head_pose") {
        throw InputError(
            fmt::format("{}: options.{} is unknown (valid: apply_head_pose)", benchmark_path, key));
      }
      if (!value.is_boolean()) {
        throw InputError(
            fmt::format("{}: options.apply_head_pose must be true or false", benchmark_path));
      }
      apply_head_pose = value.get<bool>();
    }
  } else if (!definition.options.is_null()) {
    throw InputError(fmt::format("{}: \"options\" must be an object", benchmark_path));
  }
  return apply_head_pose;
}

// The value of a digit name with at most 18 significant digits (so that differences fit).
std::optional<int64_t> FrameNumber(const std::string& name) {
  if (!AllDigits(name)) return std::nullopt;
  const size_t first = name.find_first_not_of('0');
  if (first != std::string::npos && name.size() - first > 18) return std::nullopt;
  int64_t value = 0;
  for (char c : name) value = 10 * value + (c - '0');
  return value;
}

}  // namespace

FrameSpacing ComputeFrameSpacing(const std::vector<std::string>& frames) {
  FrameSpacing spacing;
  if (frames.size() < 2) return spacing;
  std::vector<int64_t> numbers;
  for (const std::string& frame : frames) {
    const std::optional<int64_t> number = FrameNumber(frame);
    if (!number) return spacing;
    numbers.push_back(*number);
  }
  std::vector<int64_t> steps(numbers.size() - 1);
  for (size_t k = 0; k + 1 < numbers.size(); ++k) steps[k] = numbers[k + 1] - numbers[k];
  std::vector<int64_t> sorted = steps;
  const size_t middle = (sorted.size() - 1) / 2;  // the lower middle value for an even count
  std::nth_element(sorted.begin(), sorted.begin() + middle, sorted.end());
  spacing.step = sorted[middle];
  for (size_t k = 0; k < steps.size(); ++k) {
    if (steps[k] != *spacing.step) spacing.gaps.push_back({frames[k], frames[k + 1], steps[k]});
  }
  return spacing;
}

std::string FrameGapWarning(const FrameGap& gap, int64_t usual_step) {
  return fmt::format("frame gap: {} -> {} is a step of {}, the usual step is {}", gap.from, gap.to,
                     gap.step, usual_step);
}

Rigid3d ReadHeadPose(const std::string& path) {
  const std::string text = ReadFileToString(path, size_t{1} << 20);
  std::istringstream in(text);
  std::string line;
  std::vector<std::vector<double>> rows;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::vector<std::string> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    if (tokens.size() != 4) {
      throw InputError(fmt::format("{}:{}: expected 4 numbers, found {} fields", path, line_number,
                                   tokens.size()));
    }
    std::vector<double> row(4);
    for (int k = 0; k < 4; ++k) {
      if (!ParseDouble(tokens[k], &row[k])) {
        throw InputError(
            fmt::format("{}:{}: \"{}\" is not a finite number", path, line_number, tokens[k]));
      }
    }
    if (rows.size() == 3) {
      if (row != std::vector<double>{0, 0, 0, 1}) {
        throw InputError(fmt::format("{}:{}: a 4th row must be \"0 0 0 1\"", path, line_number));
      }
    } else if (rows.size() > 3) {
      throw InputError(fmt::format("{}:{}: more than 4 rows", path, line_number));
    }
    rows.push_back(row);
  }
  if (rows.size() < 3) {
    throw InputError(fmt::format("{}: expected a 3x4 [R|t], found {} rows", path, rows.size()));
  }
  Rigid3d pose;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.rotation(r, c) = rows[r][c];
    pose.translation[r] = rows[r][3];
  }
  const double orthogonality =
      (pose.rotation.transpose() * pose.rotation - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-4 || pose.rotation.determinant() <= 0) {
    throw InputError(fmt::format("{}: R is not a rotation (|R^T R - I| = {:.3g}, det = {:.6g})",
                                 path, orthogonality, pose.rotation.determinant()));
  }
  return pose;
}

GtDataset LoadGroundTruth(const std::string& dir, const GtOptions& options) {
  GtDataset dataset;
  dataset.dir = dir;
  const std::string benchmark_path = (fs::path(dir) / "benchmark.json").string();
  if (!IsFile(benchmark_path)) {
    throw InputError(
        fmt::format("{}: benchmark.json does not exist (the GT folder must hold "
                    "benchmark.json, protocol 5)",
                    benchmark_path));
  }
  dataset.definition = ReadBenchmarkJson(benchmark_path);
  if (dataset.definition.width <= 0 || dataset.definition.height <= 0) {
    throw InputError(fmt::format("{}: image_size must be two positive integers", benchmark_path));
  }
  std::optional<bool> apply_head_pose = HeadPoseOption(dataset.definition, benchmark_path);
  if (options.apply_head_pose) apply_head_pose = options.apply_head_pose;
  dataset.topology = LoadTopology(dataset.definition.topology, dir, benchmark_path);
  if (dataset.definition.sequences.empty()) {
    throw InputError(fmt::format("{}: \"sequences\" is empty", benchmark_path));
  }
  std::set<std::string> ids;
  std::map<std::string, std::vector<KrtCamera>> krt_cache;
  for (size_t i = 0; i < dataset.definition.sequences.size(); ++i) {
    const SequenceSpec& definition = dataset.definition.sequences[i];
    if (!ids.insert(definition.id).second) {
      throw InputError(fmt::format("{}: sequences[{}]: id \"{}\" is used twice", benchmark_path, i,
                                   definition.id));
    }
    dataset.sequences.push_back(LoadSequence(dir, benchmark_path, definition, i, dataset.topology,
                                             dataset.definition.width, dataset.definition.height,
                                             apply_head_pose, &krt_cache));
  }
  return dataset;
}

}  // namespace ssme
