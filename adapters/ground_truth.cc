#include "adapters/ground_truth.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "regions/shipped.h"

namespace ssme {

namespace fs = std::filesystem;

namespace {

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

std::vector<std::string> SplitWhitespace(const std::string& line) {
  std::vector<std::string> tokens;
  std::istringstream in(line);
  std::string token;
  while (in >> token) tokens.push_back(token);
  return tokens;
}

bool ParseDouble(const std::string& token, double* value) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  const auto result = std::from_chars(begin, end, *value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(*value);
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
    // Frame names become file names of outputs (error maps): one safe path component (issue 8).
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
  std::string transform_path;  // empty unless the head pose is applied
};

class GtFrameSource : public FrameSource {
 public:
  GtFrameSource(std::vector<std::string> names, std::vector<FrameFile> files,
                std::vector<Triangle> triangles, std::string triangles_source, PinholeCamera camera,
                uint32_t num_vertices)
      : names_(std::move(names)),
        files_(std::move(files)),
        triangles_(std::move(triangles)),
        triangles_source_(std::move(triangles_source)),
        camera_(camera),
        num_vertices_(num_vertices) {}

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
    if (!file.transform_path.empty()) {
      const Rigid3d world_from_head = ReadHeadPose(file.transform_path);
      for (Eigen::Vector3f& v : frame.vertices) {
        v = (world_from_head * v.cast<double>()).cast<float>();
      }
    }
    return frame;
  }

 private:
  std::vector<std::string> names_;
  std::vector<FrameFile> files_;
  std::vector<Triangle> triangles_;
  std::string triangles_source_;
  PinholeCamera camera_;
  uint32_t num_vertices_;
};

bool IsFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

GtSequence LoadSequence(const std::string& dir, const std::string& benchmark_path,
                        const SequenceSpec& spec, size_t index, const Topology& topology,
                        bool apply_head_pose,
                        std::map<std::string, std::vector<KrtCamera>>* krt_cache) {
  const std::string where =
      fmt::format("{}: sequences[{}] (\"{}\")", benchmark_path, index, spec.id);
  const fs::path subject_dir = fs::path(dir) / spec.subject;
  std::error_code ec;
  if (!fs::is_directory(subject_dir, ec)) {
    throw InputError(
        fmt::format("{}: subject folder {} does not exist", where, subject_dir.string()));
  }
  const std::string krt_path = (subject_dir / "KRT").string();
  auto cached = krt_cache->find(krt_path);
  if (cached == krt_cache->end()) {
    if (!IsFile(krt_path)) throw InputError(fmt::format("{}: {} does not exist", where, krt_path));
    cached = krt_cache->emplace(krt_path, ReadKrt(krt_path)).first;
  }
  GtSequence sequence;
  sequence.spec = spec;
  bool found = false;
  std::string names;
  for (const KrtCamera& camera : cached->second) {
    if (camera.name == spec.camera) {
      sequence.camera = camera.camera;
      found = true;
    }
    names += (names.empty() ? "" : ", ") + camera.name;
  }
  if (!found) {
    throw InputError(fmt::format("{}: camera \"{}\" is not in {} (cameras: {})", where, spec.camera,
                                 krt_path, names));
  }

  const fs::path mesh_dir = subject_dir / "tracked_mesh" / spec.segment;
  if (!fs::is_directory(mesh_dir, ec)) {
    throw InputError(fmt::format("{}: mesh folder {} does not exist", where, mesh_dir.string()));
  }
  // Mesh files of the segment: stem -> has .obj / has .bin.
  std::map<std::string, std::pair<bool, bool>> mesh_files;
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
  if (ec)
    throw InputError(fmt::format("{}: cannot list {}: {}", where, mesh_dir.string(), ec.message()));

  std::vector<std::string> frames = spec.frames;
  if (frames.empty()) {
    const fs::path frame_list = subject_dir / "frame_list.txt";
    if (IsFile(frame_list)) frames = ReadFrameList(frame_list.string(), spec.segment);
  } else {
    std::set<std::string> seen;
    for (const std::string& frame : frames) {
      if (!seen.insert(frame).second) {
        throw InputError(fmt::format("{}: frame \"{}\" is listed twice", where, frame));
      }
    }
  }
  if (frames.empty()) {
    for (const auto& [stem, kinds] : mesh_files) frames.push_back(stem);
    SortFrameNames(&frames);
  }
  if (frames.empty()) {
    throw InputError(
        fmt::format("{}: no frames: {} has no .obj or .bin meshes", where, mesh_dir.string()));
  }

  std::vector<FrameFile> files(frames.size());
  bool all_obj = true;
  for (size_t t = 0; t < frames.size(); ++t) {
    const auto it = mesh_files.find(frames[t]);
    if (it == mesh_files.end()) {
      throw InputError(fmt::format("{}: frame {}: neither {}.obj nor {}.bin exists in {}", where,
                                   frames[t], frames[t], frames[t], mesh_dir.string()));
    }
    files[t].is_obj = it->second.first;
    files[t].path = (mesh_dir / (frames[t] + (files[t].is_obj ? ".obj" : ".bin"))).string();
    all_obj = all_obj && files[t].is_obj;
    if (apply_head_pose) {
      files[t].transform_path = (mesh_dir / (frames[t] + "_transform.txt")).string();
      if (!IsFile(files[t].transform_path)) {
        throw InputError(
            fmt::format("{}: frame {}: head pose {} does not exist (apply_head_pose "
                        "is on)",
                        where, frames[t], files[t].transform_path));
      }
    }
    sequence.mesh_paths.push_back(files[t].path);
  }

  // The shared triangle list (SPEC 5: .bin meshes take the topology's, else the first .obj's).
  std::vector<Triangle> triangles;
  std::string triangles_source;
  std::string first_obj;
  if (all_obj) {
    first_obj = files[0].path;
  } else if (topology.triangles) {
    triangles = *topology.triangles;
    triangles_source = "the GT topology's \"triangles\"";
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
    triangles_source = first_obj;
  }
  if (triangles.empty())
    throw InputError(fmt::format("{}: no triangles ({})", where, triangles_source));
  sequence.spec.frames = frames;
  sequence.source =
      std::make_shared<GtFrameSource>(frames, std::move(files), std::move(triangles),
                                      triangles_source, sequence.camera, topology.num_vertices);
  return sequence;
}

}  // namespace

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
                    "benchmark.json, SPEC 5)",
                    benchmark_path));
  }
  dataset.spec = ReadBenchmarkJson(benchmark_path);
  if (dataset.spec.width <= 0 || dataset.spec.height <= 0) {
    throw InputError(fmt::format("{}: image_size must be two positive integers", benchmark_path));
  }
  bool apply_head_pose = options.apply_head_pose;
  if (dataset.spec.options.is_object()) {
    for (const auto& [key, value] : dataset.spec.options.items()) {
      if (key != "apply_head_pose") {
        throw InputError(
            fmt::format("{}: options.{} is unknown (valid: apply_head_pose)", benchmark_path, key));
      }
      if (!value.is_boolean()) {
        throw InputError(
            fmt::format("{}: options.apply_head_pose must be true or false", benchmark_path));
      }
      apply_head_pose = apply_head_pose || value.get<bool>();
    }
  } else if (!dataset.spec.options.is_null()) {
    throw InputError(fmt::format("{}: \"options\" must be an object", benchmark_path));
  }
  dataset.topology = LoadTopology(dataset.spec.topology, dir, benchmark_path);
  if (dataset.spec.sequences.empty()) {
    throw InputError(fmt::format("{}: \"sequences\" is empty", benchmark_path));
  }
  std::set<std::string> ids;
  std::map<std::string, std::vector<KrtCamera>> krt_cache;
  for (size_t i = 0; i < dataset.spec.sequences.size(); ++i) {
    const SequenceSpec& spec = dataset.spec.sequences[i];
    if (!ids.insert(spec.id).second) {
      throw InputError(
          fmt::format("{}: sequences[{}]: id \"{}\" is used twice", benchmark_path, i, spec.id));
    }
    dataset.sequences.push_back(
        LoadSequence(dir, benchmark_path, spec, i, dataset.topology, apply_head_pose, &krt_cache));
  }
  return dataset;
}

}  // namespace ssme
