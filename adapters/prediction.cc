#include "adapters/prediction.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "adapters/adapter_common.h"
#include "adapters/temporal_filter.h"
#include "core/closest_name.h"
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

// Each check appends its problem (one line naming `where`) instead of stopping at the first, so
// that `ssme_eval check` can list them all; LoadMethod throws the first.
void CheckEnumOption(const nlohmann::ordered_json& options, const std::string& key,
                     const std::vector<std::string>& values, const std::string& where,
                     std::vector<std::string>* problems) {
  if (!options.contains(key)) {
    problems->push_back(fmt::format("{}: the {} adapter needs options.{} (one of: {})", where,
                                    "screen", key, Join(values)));
    return;
  }
  const auto& value = options.at(key);
  if (!value.is_string() ||
      std::find(values.begin(), values.end(), value.get<std::string>()) == values.end()) {
    problems->push_back(fmt::format("{}: options.{} is {}, expected one of: {}", where, key,
                                    value.dump(), Join(values)));
  }
}

void CheckPositiveOption(const nlohmann::ordered_json& options, const std::string& key,
                         const std::string& where, std::vector<std::string>* problems) {
  try {
    PositiveOption(options, key, where);
  } catch (const InputError& e) {
    problems->push_back(e.what());
  }
}

std::vector<std::string> OptionProblems(const std::string& adapter, const nlohmann::ordered_json& o,
                                        const std::string& where) {
  std::vector<std::string> problems;
  if (!o.is_object()) return {fmt::format("{}: \"options\" must be an object", where)};
  const std::vector<std::string> valid = AdapterOptionNames(adapter);
  for (const auto& [key, value] : o.items()) {
    if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
      problems.push_back(
          fmt::format("{}: options.{} is not an option of the {} adapter (valid: {})", where, key,
                      adapter, Join(valid)));
    }
  }
  if (o.contains("temporal_sigma")) {
    const size_t before = problems.size();
    CheckPositiveOption(o, "temporal_sigma", where, &problems);
    if (problems.size() == before) {
      const double sigma = o.at("temporal_sigma").get<double>();
      if (sigma < kMinTemporalSigma || sigma > kMaxTemporalSigma) {
        problems.push_back(fmt::format("{}: options.temporal_sigma = {} is outside [{}, {}] frames",
                                       where, sigma, kMinTemporalSigma, kMaxTemporalSigma));
      }
    }
  }
  if (o.contains("sanity_check")) {
    const auto& value = o.at("sanity_check");
    const bool ok = value.is_boolean() ||
                    (value.is_string() && (value == "warn" || value == "error" || value == "off"));
    if (!ok) {
      problems.push_back(fmt::format(
          "{}: options.sanity_check must be \"warn\" (default), \"error\", \"off\", true "
          "(= \"error\") or false (= \"off\")",
          where));
    }
  }
  if (o.contains("min_inside_fraction")) {
    const auto& value = o.at("min_inside_fraction");
    if (!value.is_number() || !(value.get<double>() >= 0 && value.get<double>() <= 1)) {
      problems.push_back(
          fmt::format("{}: options.min_inside_fraction must be a number in [0, 1]", where));
    }
  }
  if (adapter == "screen") {
    CheckEnumOption(o, "y_flip", {"none", "H", "H-1"}, where, &problems);
    CheckEnumOption(o, "depth", {"larger-is-closer", "smaller-is-closer"}, where, &problems);
  }
  if (adapter == "ortho_crop" && o.contains("prescale")) {
    CheckPositiveOption(o, "prescale", where, &problems);
  }
  if (adapter == "mpt" && o.contains("units_to_mm")) {
    CheckPositiveOption(o, "units_to_mm", where, &problems);
  }
  return problems;
}

void ValidateOptions(const MethodSpec& definition, const std::string& where) {
  const std::vector<std::string> problems =
      OptionProblems(definition.adapter, definition.options, where);
  if (!problems.empty()) throw InputError(problems.front());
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

// A warning kept in the results names its files relative to --pred ("<method>/<sequence>/..."),
// so that results do not depend on how the folders were typed (protocol 5.15): runs and shards
// given relative and absolute spellings of one tree give the same bytes.
std::string RelativeToPredictionRoot(std::string message, const std::string& method_dir) {
  // The folder as typed first: its normal form can be a part of it ("p/" in "p/./../p/m").
  const std::string typed = fs::path(method_dir).parent_path().string() + "/";
  const std::string normal = fs::path(method_dir).lexically_normal().parent_path().string() + "/";
  for (const std::string& prefix : {typed, normal}) {
    if (prefix == "/") continue;
    for (size_t at = message.find(prefix); at != std::string::npos; at = message.find(prefix, at)) {
      message.erase(at, prefix.size());
    }
  }
  return message;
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
    if (const std::string problem = CameraRangeProblem(frame.camera); !problem.empty()) {
      throw InputError(
          fmt::format("{}: frame {}: the {} adapter's camera is out of range: {} "
                      "(protocol 1.6); {}",
                      files_[t], names_[t], adapter_, problem, ConventionHint(adapter_)));
    }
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
  const std::string hint = ConventionHint(entry.definition.adapter);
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

std::vector<std::string> MethodOptionProblems(const std::string& adapter,
                                              const nlohmann::ordered_json& options,
                                              const std::string& where) {
  return OptionProblems(adapter, options, where);
}

AdapterLayout LayoutOfAdapter(const std::string& adapter) {
  static const std::map<std::string, AdapterLayout> layouts = {
      {"perspective", {"cameras.json", "5.8"}},
      {"screen", {"", "5.9"}},
      {"ortho_crop", {"cams.json", "5.10"}},
      {"mpt", {"tracker.json", "5.11"}},
      {"hrn", {"hrn_cams.json", "5.12"}}};
  const auto it = layouts.find(adapter);
  if (it == layouts.end()) {
    throw InputError(
        fmt::format("adapter \"{}\" is unknown (valid: {})", adapter, Join(AdapterNames())));
  }
  return it->second;
}

std::vector<MethodEntry> LoadMethod(const std::string& method_dir) {
  const std::string path = (fs::path(method_dir) / "method.json").string();
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::is_regular_file(status)) {
    if (ec && ec.value() != ENOENT) {
      throw InputError(fmt::format("{}: cannot be read ({})", path, ec.message()));
    }
    throw InputError(
        fmt::format("{}: method.json does not exist (a method folder holds "
                    "method.json, protocol 5)",
                    path));
  }
  MethodEntry entry;
  entry.dir = method_dir;
  fs::path normal = fs::path(method_dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  std::string& folder = entry.method.folder;
  folder = normal.filename().string();
  if (folder.empty() || folder == "." || folder == "..") {
    folder = fs::absolute(normal, ec).lexically_normal().filename().string();
  }
  // The folder names results/<folder>.json and the cache (outputs stay inside --out).
  if (const std::string reason = UnsafeFileNameReason(folder); !reason.empty()) {
    throw InputError(fmt::format("{}: the method folder name cannot be used as a file name ({})",
                                 method_dir, reason));
  }
  entry.method.id = folder;
  entry.definition = ReadMethodJson(path);
  const std::vector<std::string> adapters = AdapterNames();
  if (std::find(adapters.begin(), adapters.end(), entry.definition.adapter) == adapters.end()) {
    throw InputError(fmt::format("{}: adapter \"{}\" is unknown (valid: {})", path,
                                 entry.definition.adapter, Join(adapters)));
  }
  if (entry.definition.category != "single-image" && entry.definition.category != "sequence") {
    throw InputError(fmt::format("{}: category \"{}\" must be \"single-image\" or \"sequence\"",
                                 path, entry.definition.category));
  }
  ValidateOptions(entry.definition, path);
  entry.topology = LoadTopology(entry.definition.topology, method_dir, path);
  entry.method.name = entry.definition.name;
  entry.method.category = entry.definition.category;
  entry.method.adapter = entry.definition.adapter;
  std::vector<MethodEntry> entries = {entry};
  if (entry.definition.options.contains("temporal_sigma")) {
    MethodEntry smoothed = entry;
    smoothed.method.id = folder + "_smoothed";
    smoothed.method.category = "sequence";
    smoothed.method.temporal_sigma = entry.definition.options.at("temporal_sigma").get<double>();
    entries.push_back(std::move(smoothed));
  }
  return entries;
}

namespace {

// InputError "<path>: <problem> (expected <what>)" unless `path` is a listable folder or absent
// (then false).
bool FolderPresent(const fs::path& path, const std::string& what) {
  const FolderProbe probe = ProbeFolder(path.string());
  if (probe.kind == FolderProbe::Kind::kProblem) {
    throw InputError(fmt::format("{}: {} (expected {})", path.string(), probe.problem, what));
  }
  return probe.kind == FolderProbe::Kind::kFolder;
}

// The mesh files of <sequence>/meshes/ by frame name (file stem); none if the folder is absent.
// A meshes/ that is there but not a readable folder is an InputError: it would otherwise pass
// for missing frames.
std::map<std::string, std::string> MeshFilesByFrame(const fs::path& mesh_dir) {
  std::map<std::string, std::string> by_name;
  std::error_code ec;
  if (!FolderPresent(mesh_dir, "the meshes/ folder of a sequence")) return by_name;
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
  return by_name;
}

std::unique_ptr<const FrameConverter> MakeConverter(const std::string& adapter,
                                                    const AdapterContext& context,
                                                    const std::string& method_dir) {
  if (adapter == "perspective") return adapter_internal::MakePerspectiveConverter(context);
  if (adapter == "screen") return adapter_internal::MakeScreenConverter(context);
  if (adapter == "ortho_crop") return adapter_internal::MakeOrthoCropConverter(context);
  if (adapter == "mpt") return adapter_internal::MakeMptConverter(context);
  if (adapter == "hrn") return adapter_internal::MakeHrnConverter(context);
  throw InputError(fmt::format("{}: adapter \"{}\" is unknown (valid: {})", method_dir, adapter,
                               Join(AdapterNames())));
}

// Sanity checks (docs/adapters.md): "warn" (default) reports violations in the warnings and goes
// on, since a poor but valid prediction must still get its numbers; "error" (or --strict) makes
// them InputErrors; "off" skips them.
struct SanityPolicy {
  std::string mode = "warn";
  double min_inside = 0.5;  // of the first frame's vertices inside the image
};

SanityPolicy SanityPolicyOf(const nlohmann::ordered_json& options, bool strict_sanity) {
  SanityPolicy policy;
  if (options.contains("sanity_check")) {
    const auto& value = options.at("sanity_check");
    policy.mode =
        value.is_boolean() ? (value.get<bool>() ? "error" : "off") : value.get<std::string>();
  }
  if (strict_sanity && policy.mode == "warn") policy.mode = "error";
  if (policy.mode == "off") {
    policy.min_inside = 0.0;
  } else if (options.contains("min_inside_fraction")) {
    policy.min_inside = options.at("min_inside_fraction").get<double>();
  }
  return policy;
}

}  // namespace

namespace {

// The GT frames of a sequence matched by name to <sequence id>/meshes/ (protocol 5.7).
struct FrameMatch {
  std::vector<std::string> files;  // per GT frame; "" for a missing one
  std::vector<size_t> missing_frames;
  std::vector<std::string> unmatched_files;
  bool folder_present = false;  // <method>/<sequence id> exists
  AdapterContext context;       // present frames, for the adapter's converter
};

FrameMatch MatchFrames(const MethodEntry& entry, const GtDataset& gt, size_t sequence_index) {
  if (sequence_index >= gt.sequences.size()) {
    throw InputError(fmt::format("sequence index {} out of range ({} GT sequences)", sequence_index,
                                 gt.sequences.size()));
  }
  const GtSequence& gt_sequence = gt.sequences[sequence_index];
  const std::vector<std::string>& names = gt_sequence.definition.frames;
  const fs::path seq_dir = fs::path(entry.dir) / gt_sequence.definition.id;
  FrameMatch match;
  // An unreadable, looping or non-folder sequence folder is refused, not taken for an absent one.
  match.folder_present = FolderPresent(seq_dir, "a sequence folder");
  std::map<std::string, std::string> by_name;
  if (match.folder_present) by_name = MeshFilesByFrame(seq_dir / "meshes");
  const std::set<std::string> gt_names(names.begin(), names.end());
  for (const auto& [stem, file] : by_name) {
    if (!gt_names.count(stem)) {
      match.unmatched_files.push_back(RelativeToPredictionRoot(file, entry.dir));
    }
  }
  match.context.seq_dir = seq_dir.string();
  match.context.gt_width = gt.definition.width;
  match.context.gt_height = gt.definition.height;
  match.context.options = &entry.definition.options;
  match.files.resize(names.size());
  for (size_t t = 0; t < names.size(); ++t) {
    const auto it = by_name.find(names[t]);
    if (it == by_name.end()) {
      match.missing_frames.push_back(t);
    } else {
      match.files[t] = it->second;
      match.context.present.emplace_back(names[t], it->second);
    }
  }
  return match;
}

}  // namespace

PredictionSequence OpenPrediction(const MethodEntry& entry, const GtDataset& gt,
                                  size_t sequence_index, bool strict_sanity) {
  FrameMatch match = MatchFrames(entry, gt, sequence_index);
  const GtSequence& gt_sequence = gt.sequences[sequence_index];
  const std::vector<std::string>& names = gt_sequence.definition.frames;
  PredictionSequence result;
  result.missing_frames = std::move(match.missing_frames);
  result.unmatched_files = std::move(match.unmatched_files);
  result.folder_present = match.folder_present;
  const AdapterContext& context = match.context;
  const std::vector<std::string>& files = match.files;

  std::unique_ptr<const FrameConverter> converter;
  if (!context.present.empty())
    converter = MakeConverter(entry.definition.adapter, context, entry.dir);
  const SanityPolicy sanity = SanityPolicyOf(entry.definition.options, strict_sanity);
  auto source = std::make_shared<PredictionSource>(
      names, files, std::move(converter), entry.topology.num_vertices, entry.topology.name,
      entry.definition.adapter, gt.definition.width, gt.definition.height, sanity.min_inside);
  source->SetSanityErrors(sanity.mode == "error");
  if (!context.present.empty()) {
    // The first present frame: its triangles are the sequence's, and it is sanity-checked.
    size_t first = 0;
    while (files[first].empty()) ++first;
    source->SetFirst(first, source->ReadChecked(first).triangles);
    const MeshFrame frame = source->LoadUnchecked(first);
    try {
      if (sanity.mode != "off") {
        CheckInside(frame, gt.definition.width, gt.definition.height, sanity.min_inside,
                    entry.definition.adapter, files[first], names[first]);
        if (gt_sequence.source) {
          CheckKeypoints(entry, gt.topology, gt_sequence.source->LoadFrame(first), frame,
                         files[first], names[first]);
        }
      }
    } catch (const InputError& e) {
      if (sanity.mode == "error") throw;
      result.warnings.push_back(RelativeToPredictionRoot(e.what(), entry.dir));
    }
  }
  result.source = source;
  if (entry.method.temporal_sigma > 0) {
    result.source = MakeTemporalFilter(source, entry.method.temporal_sigma);
  }
  return result;
}

namespace {

const std::vector<std::string> kMethodJsonFields = {"name", "adapter", "topology", "category",
                                                    "options"};

// The fields of method.json as `check` expects them (protocol 5.7), each problem with the values
// the field takes.
std::vector<std::string> MethodFieldProblems(const nlohmann::ordered_json& root,
                                             const std::string& path, const std::string& folder) {
  std::vector<std::string> problems;
  for (const auto& [key, value] : root.items()) {
    if (std::find(kMethodJsonFields.begin(), kMethodJsonFields.end(), key) !=
        kMethodJsonFields.end()) {
      continue;
    }
    problems.push_back(
        fmt::format("{}: unknown field \"{}\" (did you mean \"{}\"? the fields are {})", path, key,
                    ClosestName(key, kMethodJsonFields), Join(kMethodJsonFields)));
  }
  auto string_field = [&](const std::string& key,
                          const std::string& expected) -> const nlohmann::ordered_json* {
    if (!root.contains(key)) {
      problems.push_back(fmt::format("{}: missing \"{}\": {}", path, key, expected));
      return nullptr;
    }
    const nlohmann::ordered_json& value = root.at(key);
    if (!value.is_string()) {
      problems.push_back(
          fmt::format("{}: \"{}\" is {}, expected {}", path, key, value.dump(), expected));
      return nullptr;
    }
    return &value;
  };
  if (const auto* name = string_field(
          "name", fmt::format("the method's name in the leaderboard and tables, a string (e.g. "
                              "\"{}\")",
                              folder))) {
    if (const std::string reason = UnsafeDisplayNameReason(name->get<std::string>());
        !reason.empty()) {
      problems.push_back(fmt::format("{}: name: method name cannot be used ({})", path, reason));
    }
  }
  const std::vector<std::string> adapters = AdapterNames();
  std::string adapter;
  if (const auto* value = string_field(
          "adapter",
          fmt::format("one of {} (docs/adapters.md says which fits a method)", Join(adapters)))) {
    adapter = value->get<std::string>();
    if (std::find(adapters.begin(), adapters.end(), adapter) == adapters.end()) {
      problems.push_back(
          fmt::format("{}: adapter \"{}\" is unknown (did you mean \"{}\"? valid: {})", path,
                      adapter, ClosestName(adapter, adapters), Join(adapters)));
      adapter.clear();
    }
  }
  const std::vector<std::string> shipped = ShippedTopologyNames();
  string_field("topology",
               fmt::format("a topology descriptor (protocol 5.14): a file relative to the method "
                           "folder, or a shipped name ({})",
                           Join(shipped)));
  if (const auto* value = string_field("category",
                                       "\"single-image\" (each frame on its own) or \"sequence\" "
                                       "(the tracker uses other frames)")) {
    const std::string category = value->get<std::string>();
    if (category != "single-image" && category != "sequence") {
      problems.push_back(fmt::format("{}: category \"{}\" must be \"single-image\" or \"sequence\"",
                                     path, category));
    }
  }
  if (!adapter.empty()) {
    const nlohmann::ordered_json no_options = nlohmann::ordered_json::object();
    const nlohmann::ordered_json& options =
        root.contains("options") ? root.at("options") : no_options;
    for (std::string& problem : OptionProblems(adapter, options, path)) {
      problems.push_back(std::move(problem));
    }
  }
  return problems;
}

// How to get a descriptor for a topology without one (protocol 5.14).
std::string DescriptorHint(const std::string& method_dir) {
  return fmt::format(
      "a descriptor for the method's mesh topology comes from one neutral mesh of it: "
      "ssme_topology transfer --mesh NEUTRAL.obj --name NAME --out {}/NAME.json, then "
      "\"topology\": \"NAME.json\" (docs/protocol.md 5.14, regions/README.md)",
      method_dir);
}

}  // namespace

MethodFolderCheck CheckMethodFolder(const std::string& method_dir) {
  MethodFolderCheck check;
  const std::string path = (fs::path(method_dir) / "method.json").string();
  nlohmann::ordered_json root;
  try {
    root = ReadJsonFile(path, kMaxMethodJsonBytes);
  } catch (const InputError& e) {
    check.problems.push_back(e.what());
    return check;
  }
  if (!root.is_object()) {
    check.problems.push_back(
        fmt::format("{}: expected a JSON object {{\"name\", \"adapter\", "
                    "\"topology\", \"category\", \"options\"}}",
                    path));
    return check;
  }
  fs::path normal = fs::path(method_dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  check.problems = MethodFieldProblems(root, path, normal.filename().string());
  if (root.contains("topology") && root.at("topology").is_string()) {
    try {
      LoadTopology(root.at("topology").get<std::string>(), method_dir, path);
    } catch (const InputError& e) {
      check.problems.push_back(fmt::format("{}; {}", e.what(), DescriptorHint(method_dir)));
    }
  }
  if (!check.problems.empty()) return check;
  try {
    check.entries = LoadMethod(method_dir);
  } catch (const InputError& e) {
    check.problems.push_back(e.what());
  }
  return check;
}

PredictionFileCheck CheckPredictionFiles(const MethodEntry& entry, const GtDataset& gt,
                                         size_t sequence_index, bool strict_sanity) {
  PredictionFileCheck check;
  FrameMatch match;
  try {
    match = MatchFrames(entry, gt, sequence_index);
  } catch (const InputError& e) {
    check.problems.push_back(e.what());
    return check;
  }
  const GtSequence& gt_sequence = gt.sequences[sequence_index];
  const std::vector<std::string>& names = gt_sequence.definition.frames;
  check.num_frames = names.size();
  check.folder_present = match.folder_present;
  for (size_t t : match.missing_frames) check.missing_frames.push_back(names[t]);
  check.unmatched_files = match.unmatched_files;
  if (match.context.present.empty()) return check;

  // Every mesh, as PredictionSource::ReadChecked and LoadFrame read it.
  std::vector<std::optional<TriangleMesh>> meshes(names.size());
  std::optional<size_t> first;
  for (size_t t = 0; t < names.size(); ++t) {
    if (match.files[t].empty()) continue;
    try {
      TriangleMesh mesh = ReadMesh(match.files[t]);
      if (mesh.NumVertices() != entry.topology.num_vertices) {
        check.wrong_vertex_counts[mesh.NumVertices()].push_back(match.files[t]);
        continue;
      }
      if (!first) {
        first = t;
      } else if (mesh.triangles != meshes[*first]->triangles) {
        check.problems.push_back(fmt::format(
            "{}: frame {}: its triangles differ from those of frame {} ({}); every frame of a "
            "sequence must share one triangle list",
            match.files[t], names[t], names[*first], match.files[*first]));
        continue;
      }
      meshes[t] = std::move(mesh);
    } catch (const InputError& e) {
      check.problems.push_back(e.what());
    }
  }

  // The side files: one converter for every present frame; on failure one per frame, to name
  // each frame they refuse (a side file refused for every frame is one problem).
  std::unique_ptr<const FrameConverter> converter;
  try {
    converter = MakeConverter(entry.definition.adapter, match.context, entry.dir);
  } catch (const InputError& whole) {
    std::vector<std::string> per_frame;
    for (const auto& present : match.context.present) {
      AdapterContext one = match.context;
      one.present = {present};
      try {
        MakeConverter(entry.definition.adapter, one, entry.dir);
      } catch (const InputError& e) {
        per_frame.push_back(e.what());
      }
    }
    if (per_frame.size() == match.context.present.size()) {
      check.problems.push_back(whole.what());
    } else {
      check.problems.insert(check.problems.end(), per_frame.begin(), per_frame.end());
    }
    return check;
  }

  const SanityPolicy sanity = SanityPolicyOf(entry.definition.options, strict_sanity);
  bool first_checked = false;
  for (size_t t = 0; t < names.size(); ++t) {
    if (!meshes[t]) continue;
    MeshFrame frame;
    try {
      frame = converter->Convert(std::move(meshes[t]->vertices), names[t], match.files[t]);
    } catch (const InputError& e) {
      check.problems.push_back(e.what());
      continue;
    }
    if (sanity.mode == "off") continue;
    // "warn": the first usable frame, as OpenPrediction; "error": check 1 on every frame too.
    try {
      if (!first_checked || sanity.mode == "error") {
        CheckInside(frame, gt.definition.width, gt.definition.height, sanity.min_inside,
                    entry.definition.adapter, match.files[t], names[t]);
      }
      if (!first_checked && gt_sequence.source) {
        first_checked = true;
        CheckKeypoints(entry, gt.topology, gt_sequence.source->LoadFrame(t), frame, match.files[t],
                       names[t]);
      }
    } catch (const InputError& e) {
      (sanity.mode == "error" ? check.problems : check.warnings).push_back(e.what());
    }
    first_checked = true;
  }
  return check;
}

}  // namespace ssme
