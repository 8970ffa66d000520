#include "adapters/prediction.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "adapters/adapter_common.h"
#include "adapters/temporal_filter.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "regions/shipped.h"

namespace ssme {

namespace fs = std::filesystem;
using adapter_internal::AdapterContext;
using adapter_internal::FrameConverter;

namespace {

const std::vector<std::string> kCommonOptions = {"temporal_sigma", "sanity_check",
                                                 "min_inside_fraction"};

std::vector<std::string> AdapterSpecificOptions(const std::string& adapter) {
  if (adapter == "screen") return {"y_flip", "depth"};
  if (adapter == "ortho_crop") return {"prescale"};
  if (adapter == "mpt") return {"units_to_mm"};
  return {};
}

std::string Join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + item;
  return joined;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

double PositiveOption(const nlohmann::ordered_json& options, const std::string& key,
                      const std::string& where) {
  const auto& value = options.at(key);
  if (!value.is_number() || !(value.get<double>() > 0) || !std::isfinite(value.get<double>())) {
    throw InputError(fmt::format("{}: options.{} must be a positive number, found {}", where, key,
                                 value.dump()));
  }
  return value.get<double>();
}

void CheckEnumOption(const nlohmann::ordered_json& options, const std::string& key,
                     const std::vector<std::string>& values, const std::string& where) {
  if (!options.contains(key)) {
    throw InputError(fmt::format("{}: the {} adapter needs options.{} (one of: {})", where,
                                 "screen", key, Join(values)));
  }
  const auto& value = options.at(key);
  if (!value.is_string() ||
      std::find(values.begin(), values.end(), value.get<std::string>()) == values.end()) {
    throw InputError(fmt::format("{}: options.{} is {}, expected one of: {}", where, key,
                                 value.dump(), Join(values)));
  }
}

void ValidateOptions(const MethodSpec& spec, const std::string& where) {
  if (!spec.options.is_object()) {
    throw InputError(fmt::format("{}: \"options\" must be an object", where));
  }
  const std::vector<std::string> valid = AdapterOptionNames(spec.adapter);
  for (const auto& [key, value] : spec.options.items()) {
    if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
      throw InputError(fmt::format("{}: options.{} is not an option of the {} adapter (valid: {})",
                                   where, key, spec.adapter, Join(valid)));
    }
  }
  const auto& o = spec.options;
  if (o.contains("temporal_sigma")) {
    const double sigma = PositiveOption(o, "temporal_sigma", where);
    if (sigma > 1e4)
      throw InputError(fmt::format("{}: options.temporal_sigma is too large", where));
  }
  if (o.contains("sanity_check")) {
    const auto& value = o.at("sanity_check");
    const bool ok = value.is_boolean() ||
                    (value.is_string() && (value == "warn" || value == "error" || value == "off"));
    if (!ok) {
      throw InputError(fmt::format(
          "{}: options.sanity_check must be \"warn\" (default), \"error\", \"off\", true "
          "(= \"error\") or false (= \"off\")",
          where));
    }
  }
  if (o.contains("min_inside_fraction")) {
    const auto& value = o.at("min_inside_fraction");
    if (!value.is_number() || !(value.get<double>() >= 0 && value.get<double>() <= 1)) {
      throw InputError(
          fmt::format("{}: options.min_inside_fraction must be a number in [0, 1]", where));
    }
  }
  if (spec.adapter == "screen") {
    CheckEnumOption(o, "y_flip", {"none", "H", "H-1"}, where);
    CheckEnumOption(o, "depth", {"larger-is-closer", "smaller-is-closer"}, where);
  }
  if (spec.adapter == "ortho_crop" && o.contains("prescale")) PositiveOption(o, "prescale", where);
  if (spec.adapter == "mpt" && o.contains("units_to_mm")) PositiveOption(o, "units_to_mm", where);
}

std::string ConventionHint(const std::string& adapter) {
  if (adapter == "perspective") {
    return "check that R, t map world to camera (OpenCV), that vertices and t share units, and "
           "cameras.json image_size";
  }
  if (adapter == "screen") {
    return "check options.y_flip (3DDFA-V2 writes H - y, PRNet H - 1 - y) and that x, y are "
           "original-image pixels";
  }
  if (adapter == "ortho_crop") {
    return "check that tform maps original to crop pixels (skimage tform.params, not its "
           "inverse), crop_size, and options.prescale (EMOCA: 0.25 if the image was downscaled)";
  }
  if (adapter == "mpt") {
    return "check tracker.json crop (x0, y0, size), image_size, and that K/R/t are the "
           "checkpoint's \"opencv\" entry";
  }
  return "check hrn_cams.json tform (original -> crop pixels), focal, center and camera_distance";
}

bool ProjectPoint(const Camera& camera, const Eigen::Vector3d& x, Eigen::Vector2d* pixel) {
  return ProjectView(camera, ToView(camera, x), pixel);
}

// The per-frame sanity check: enough vertices must land inside the GT image.
void CheckInside(const MeshFrame& frame, int width, int height, double min_fraction,
                 const std::string& adapter, const std::string& file, const std::string& name) {
  if (min_fraction <= 0 || frame.vertices.empty()) return;
  size_t inside = 0;
  for (const Eigen::Vector3f& v : frame.vertices) {
    Eigen::Vector2d p;
    if (ProjectPoint(frame.camera, v.cast<double>(), &p) && p.x() >= -0.5 && p.x() <= width - 0.5 &&
        p.y() >= -0.5 && p.y() <= height - 0.5) {
      ++inside;
    }
  }
  const double fraction = static_cast<double>(inside) / frame.vertices.size();
  if (fraction < min_fraction) {
    throw InputError(fmt::format(
        "{}: frame {}: only {:.1f}% of the vertices project inside the {}x{} GT image (at least "
        "{:.0f}% expected; options.min_inside_fraction): {}",
        file, name, 100 * fraction, width, height, 100 * min_fraction, ConventionHint(adapter)));
  }
}

class PredictionSource : public FrameSource {
 public:
  PredictionSource(std::vector<std::string> names, std::vector<std::string> files,
                   std::unique_ptr<const FrameConverter> converter, uint32_t num_vertices,
                   std::string topology_name, std::string adapter, int width, int height,
                   double min_inside)
      : names_(std::move(names)),
        files_(std::move(files)),
        converter_(std::move(converter)),
        num_vertices_(num_vertices),
        topology_name_(std::move(topology_name)),
        adapter_(std::move(adapter)),
        width_(width),
        height_(height),
        min_inside_(min_inside) {}

  size_t NumFrames() const override { return names_.size(); }
  bool HasFrame(size_t t) const override { return t < files_.size() && !files_[t].empty(); }
  const std::vector<Triangle>& Triangles() const override { return triangles_; }
  std::string FrameName(size_t t) const override {
    return t < names_.size() ? names_[t] : fmt::format("#{}", t);
  }

  // Reads frame t's mesh with the count check; the first present frame fixes the triangles.
  TriangleMesh ReadChecked(size_t t) const {
    TriangleMesh mesh = ReadMesh(files_[t]);
    if (mesh.NumVertices() != num_vertices_) {
      throw InputError(fmt::format(
          "{}: frame {}: {} vertices, but the prediction topology \"{}\" has {} (wrong topology in "
          "method.json, or a mesh cut / merged by the export?)",
          files_[t], names_[t], mesh.NumVertices(), topology_name_, num_vertices_));
    }
    return mesh;
  }

  void SetSanityErrors(bool errors) { sanity_errors_ = errors; }
  MeshFrame LoadUnchecked(size_t t) const {
    const bool saved = sanity_errors_;
    sanity_errors_ = false;
    MeshFrame frame = LoadFrame(t);
    sanity_errors_ = saved;
    return frame;
  }
  int width() const { return width_; }
  int height() const { return height_; }
  double min_inside() const { return min_inside_; }
  const std::string& adapter() const { return adapter_; }

  void SetFirst(size_t t, std::vector<Triangle> triangles) {
    first_ = t;
    triangles_ = std::move(triangles);
  }

  MeshFrame LoadFrame(size_t t) const override {
    if (!HasFrame(t)) {
      throw InputError(fmt::format("frame {} is missing from the prediction", FrameName(t)));
    }
    TriangleMesh mesh = ReadChecked(t);
    if (mesh.triangles != triangles_) {
      throw InputError(fmt::format(
          "{}: frame {}: its triangles differ from those of frame {} ({}); every frame of a "
          "sequence must share one triangle list",
          files_[t], names_[t], names_[first_], files_[first_]));
    }
    MeshFrame frame = converter_->Convert(std::move(mesh.vertices), names_[t], files_[t]);
    // In "warn" mode only the first present frame is checked, by OpenPrediction.
    if (sanity_errors_) {
      CheckInside(frame, width_, height_, min_inside_, adapter_, files_[t], names_[t]);
    }
    return frame;
  }

 private:
  std::vector<std::string> names_;
  std::vector<std::string> files_;  // empty: missing frame
  std::unique_ptr<const FrameConverter> converter_;
  uint32_t num_vertices_;
  std::string topology_name_, adapter_;
  int width_, height_;
  double min_inside_;
  mutable bool sanity_errors_ = true;  // only toggled before the source is shared
  size_t first_ = 0;
  std::vector<Triangle> triangles_;
};

struct KeypointSummary {
  Eigen::Vector2d centroid, eye_to_mouth, eye_axis;
  double spread = 0;
};

bool SummarizeKeypoints(const Topology& topology, const MeshFrame& frame, KeypointSummary* out) {
  if (topology.keypoints7.size() != kNumKeypoints) return false;
  std::vector<Eigen::Vector2d> p(kNumKeypoints);
  for (int k = 0; k < kNumKeypoints; ++k) {
    for (uint32_t v : topology.keypoints7[k].vertices) {
      if (v >= frame.vertices.size()) return false;
    }
    if (!ProjectPoint(frame.camera, topology.keypoints7[k].Evaluate(frame.vertices), &p[k])) {
      return false;
    }
  }
  out->centroid = Eigen::Vector2d::Zero();
  for (const auto& q : p) out->centroid += q / kNumKeypoints;
  double sum = 0;
  for (const auto& q : p) sum += (q - out->centroid).squaredNorm();
  out->spread = std::sqrt(sum / kNumKeypoints);
  const Eigen::Vector2d eyes = (p[0] + p[1] + p[2] + p[3]) / 4;
  out->eye_to_mouth = (p[5] + p[6]) / 2 - eyes;
  out->eye_axis = p[3] - p[0];  // right-eye outer -> left-eye outer
  return true;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Keypoint checks of the first present frame against the GT frame (docs/adapters.md).
void CheckKeypoints(const MethodEntry& entry, const Topology& gt_topology, const MeshFrame& gt,
                    const MeshFrame& pred, const std::string& file, const std::string& name) {
  KeypointSummary g, p;
  if (!SummarizeKeypoints(gt_topology, gt, &g) || !SummarizeKeypoints(entry.topology, pred, &p)) {
    return;
  }
  if (!(g.spread > 1)) return;  // degenerate GT view: nothing to compare with
  const std::string hint = ConventionHint(entry.spec.adapter);
  const double ratio = p.spread / g.spread;
  if (!(ratio >= 0.5 && ratio <= 2)) {
    throw InputError(fmt::format(
        "{}: frame {}: the predicted keypoints span {:.3g} px in the GT image, the GT's {:.3g} px "
        "(ratio {:.3g}, outside [0.5, 2]): wrong units or image scale? {}",
        file, name, p.spread, g.spread, ratio, hint));
  }
  const double offset = (p.centroid - g.centroid).norm();
  if (offset > 2 * g.spread) {
    throw InputError(fmt::format(
        "{}: frame {}: the predicted keypoints are centred at ({:.1f}, {:.1f}), {:.1f} px from the "
        "GT's ({:.1f}, {:.1f}) (more than 2 keypoint spreads): {}",
        file, name, p.centroid.x(), p.centroid.y(), offset, g.centroid.x(), g.centroid.y(), hint));
  }
  if (p.eye_to_mouth.dot(g.eye_to_mouth) < 0) {
    throw InputError(fmt::format(
        "{}: frame {}: the predicted face is upside down relative to the GT (eyes below the "
        "mouth): {}",
        file, name, hint));
  }
  const double cg = Cross(g.eye_axis, g.eye_to_mouth), cp = Cross(p.eye_axis, p.eye_to_mouth);
  const double sg = cg / (g.eye_axis.norm() * g.eye_to_mouth.norm() + 1e-300);
  const double sp = cp / (p.eye_axis.norm() * p.eye_to_mouth.norm() + 1e-300);
  if (std::abs(sg) > 0.25 && std::abs(sp) > 0.25 && (sg > 0) != (sp > 0)) {
    throw InputError(fmt::format(
        "{}: frame {}: the predicted face is mirrored relative to the GT (left and right eye "
        "swapped in the image): {}; or the prediction topology's keypoints7 are not in NoW order",
        file, name, hint));
  }
}

}  // namespace

std::vector<std::string> AdapterNames() {
  return {"perspective", "screen", "ortho_crop", "mpt", "hrn"};
}

std::vector<std::string> AdapterOptionNames(const std::string& adapter) {
  std::vector<std::string> names = AdapterSpecificOptions(adapter);
  names.insert(names.end(), kCommonOptions.begin(), kCommonOptions.end());
  return names;
}

std::vector<MethodEntry> LoadMethod(const std::string& method_dir) {
  const std::string path = (fs::path(method_dir) / "method.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(
        fmt::format("{}: method.json does not exist (a method folder holds "
                    "method.json, SPEC 5)",
                    path));
  }
  MethodEntry entry;
  entry.dir = method_dir;
  fs::path normal = fs::path(method_dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  entry.folder = normal.filename().string();
  if (entry.folder.empty() || entry.folder == "." || entry.folder == "..") {
    entry.folder = fs::absolute(normal, ec).lexically_normal().filename().string();
  }
  // The folder names results/<folder>.json and the cache (issue 8: outputs stay inside --out).
  if (const std::string reason = UnsafeFileNameReason(entry.folder); !reason.empty()) {
    throw InputError(fmt::format("{}: the method folder name cannot be used as a file name ({})",
                                 method_dir, reason));
  }
  entry.id = entry.folder;
  entry.spec = ReadMethodJson(path);
  const std::vector<std::string> adapters = AdapterNames();
  if (std::find(adapters.begin(), adapters.end(), entry.spec.adapter) == adapters.end()) {
    throw InputError(fmt::format("{}: adapter \"{}\" is unknown (valid: {})", path,
                                 entry.spec.adapter, Join(adapters)));
  }
  if (entry.spec.category != "single-image" && entry.spec.category != "sequence") {
    throw InputError(fmt::format("{}: category \"{}\" must be \"single-image\" or \"sequence\"",
                                 path, entry.spec.category));
  }
  ValidateOptions(entry.spec, path);
  entry.topology = LoadTopology(entry.spec.topology, method_dir, path);
  std::vector<MethodEntry> entries = {entry};
  if (entry.spec.options.contains("temporal_sigma")) {
    MethodEntry smoothed = entry;
    smoothed.id = entry.folder + "_smoothed";
    smoothed.spec.category = "sequence";
    smoothed.temporal_sigma = entry.spec.options.at("temporal_sigma").get<double>();
    entries.push_back(std::move(smoothed));
  }
  return entries;
}

PredictionSequence OpenPrediction(const MethodEntry& entry, const GtDataset& gt,
                                  size_t sequence_index, bool strict_sanity) {
  if (sequence_index >= gt.sequences.size()) {
    throw InputError(fmt::format("sequence index {} out of range ({} GT sequences)", sequence_index,
                                 gt.sequences.size()));
  }
  const GtSequence& gt_sequence = gt.sequences[sequence_index];
  const std::vector<std::string>& names = gt_sequence.spec.frames;
  const fs::path seq_dir = fs::path(entry.dir) / gt_sequence.spec.id;
  const fs::path mesh_dir = seq_dir / "meshes";

  PredictionSequence result;
  std::map<std::string, std::string> by_name;  // frame -> mesh file
  std::error_code ec;
  if (fs::is_directory(mesh_dir, ec)) {
    std::vector<fs::path> entries;
    for (const auto& file : fs::directory_iterator(mesh_dir, ec)) {
      std::error_code file_ec;
      if (file.is_regular_file(file_ec)) {
        entries.push_back(file.path());
        continue;
      }
      // A mesh name that is not a readable file (a symlink loop, a dangling link, a folder) would
      // otherwise pass for a missing frame.
      const std::string ext = Lower(file.path().extension().string());
      if (ext == ".obj" || ext == ".ply") {
        throw InputError(fmt::format("{}: not a regular file{}", file.path().string(),
                                     file_ec ? " (" + file_ec.message() + ")" : ""));
      }
    }
    if (ec) throw InputError(fmt::format("{}: cannot list: {}", mesh_dir.string(), ec.message()));
    std::sort(entries.begin(), entries.end());
    for (const fs::path& file : entries) {
      const std::string ext = Lower(file.extension().string());
      if (ext != ".obj" && ext != ".ply") continue;
      const std::string stem = file.stem().string();
      const auto [it, inserted] = by_name.emplace(stem, file.string());
      if (!inserted) {
        throw InputError(fmt::format("{}: frame {} has two meshes ({} and {}); keep one",
                                     mesh_dir.string(), stem, it->second, file.string()));
      }
    }
  }
  const std::set<std::string> gt_names(names.begin(), names.end());
  for (const auto& [stem, file] : by_name) {
    if (!gt_names.count(stem)) result.unmatched_files.push_back(file);
  }
  AdapterContext context;
  context.seq_dir = seq_dir.string();
  context.gt_width = gt.spec.width;
  context.gt_height = gt.spec.height;
  context.options = &entry.spec.options;
  std::vector<std::string> files(names.size());
  for (size_t t = 0; t < names.size(); ++t) {
    const auto it = by_name.find(names[t]);
    if (it == by_name.end()) {
      result.missing_frames.push_back(t);
    } else {
      files[t] = it->second;
      context.present.emplace_back(names[t], it->second);
    }
  }

  std::unique_ptr<const FrameConverter> converter;
  if (!context.present.empty()) {
    const std::string& adapter = entry.spec.adapter;
    if (adapter == "perspective") {
      converter = adapter_internal::MakePerspectiveConverter(context);
    } else if (adapter == "screen") {
      converter = adapter_internal::MakeScreenConverter(context);
    } else if (adapter == "ortho_crop") {
      converter = adapter_internal::MakeOrthoCropConverter(context);
    } else if (adapter == "mpt") {
      converter = adapter_internal::MakeMptConverter(context);
    } else if (adapter == "hrn") {
      converter = adapter_internal::MakeHrnConverter(context);
    } else {
      throw InputError(fmt::format("{}: adapter \"{}\" is unknown (valid: {})", entry.dir, adapter,
                                   Join(AdapterNames())));
    }
  }
  const auto& options = entry.spec.options;
  // Sanity checks (docs/adapters.md): "warn" (default) reports violations in result.warnings and
  // goes on, since a poor but valid prediction must still get its numbers; "error" (or --strict)
  // makes them InputErrors; "off" skips them.
  std::string mode = "warn";
  if (options.contains("sanity_check")) {
    const auto& value = options.at("sanity_check");
    mode = value.is_boolean() ? (value.get<bool>() ? "error" : "off") : value.get<std::string>();
  }
  if (strict_sanity && mode == "warn") mode = "error";
  const bool sanity = mode != "off";
  const double min_inside = !sanity ? 0.0
                                    : (options.contains("min_inside_fraction")
                                           ? options.at("min_inside_fraction").get<double>()
                                           : 0.5);
  auto source = std::make_shared<PredictionSource>(
      names, files, std::move(converter), entry.topology.num_vertices, entry.topology.name,
      entry.spec.adapter, gt.spec.width, gt.spec.height, min_inside);
  source->SetSanityErrors(mode == "error");
  if (!context.present.empty()) {
    size_t first = 0;
    while (files[first].empty()) ++first;
    source->SetFirst(first, source->ReadChecked(first).triangles);
    const MeshFrame frame = source->LoadUnchecked(first);
    try {
      if (sanity) {
        CheckInside(frame, gt.spec.width, gt.spec.height, min_inside, entry.spec.adapter,
                    files[first], names[first]);
        if (gt_sequence.source) {
          CheckKeypoints(entry, gt.topology, gt_sequence.source->LoadFrame(first), frame,
                         files[first], names[first]);
        }
      }
    } catch (const InputError& e) {
      if (mode == "error") throw;
      result.warnings.push_back(e.what());
    }
  }
  result.source = source;
  if (entry.temporal_sigma > 0) result.source = MakeTemporalFilter(source, entry.temporal_sigma);
  return result;
}

}  // namespace ssme
