#include "adapters/multiface_prepare.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/file_io.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "io/png_io.h"
#include "regions/shipped.h"

namespace ssme {

namespace fs = std::filesystem;

namespace {

using adapter_internal::IsFile;
using adapter_internal::SplitWhitespace;

constexpr double kTie = 1e-9;
constexpr size_t kMaxTextFileBytes = size_t{64} << 20;  // frame_list.txt, the selection file
constexpr int kMaxImageSide = 16384;                    // benchmark.json image_size

bool IsSubjectFolderName(const std::string& name) {
  return name.size() > 8 && name.rfind("m--", 0) == 0 &&
         name.compare(name.size() - 5, 5, "--GHS") == 0;
}

// Lines of a text file without the line terminator (CRLF tolerated), numbered from 1.
std::vector<std::string> ReadLines(const std::string& path) {
  const std::string text = ReadFileToString(path, kMaxTextFileBytes);
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool IsDirectory(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

// Names of the entries of `dir` (files and folders, symlinks followed); empty if it cannot be
// listed.
std::set<std::string> ListFolder(const fs::path& dir, bool folders) {
  std::set<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    const bool is_folder = it->is_directory(type_ec);
    const bool is_file = it->is_regular_file(type_ec);
    if (folders ? is_folder : is_file) names.insert(it->path().filename().string());
  }
  return names;
}

std::string JoinFolderNames(const std::vector<std::string>& names, size_t max_names = 8) {
  std::string text;
  for (size_t i = 0; i < names.size() && i < max_names; ++i) {
    text += (i ? ", " : "") + names[i];
  }
  if (names.size() > max_names) text += fmt::format(", ... ({} in all)", names.size());
  return text;
}

struct ListedSegment {
  std::string name;
  std::vector<std::string> frames;
};

// frame_list.txt (protocol 5.4): lines "<segment> <frame>", blank lines skipped. Segments keep the
// order of their first line, frames the file order.
std::vector<ListedSegment> ReadSegments(const std::string& path) {
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<ListedSegment> segments;
  std::map<std::string, size_t> index;
  std::map<std::string, std::set<std::string>> seen;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string> tokens = SplitWhitespace(lines[i]);
    if (tokens.empty()) continue;
    const size_t line = i + 1;
    if (tokens.size() != 2) {
      throw InputError(fmt::format("{}:{}: expected \"<segment> <frame>\", found {} fields", path,
                                   line, tokens.size()));
    }
    for (const std::string& name : tokens) {
      if (const std::string why = UnsafeFileNameReason(name); !why.empty()) {
        throw InputError(fmt::format("{}:{}: \"{}\" cannot be a folder or file name ({})", path,
                                     line, name, why));
      }
    }
    auto [it, added] = index.emplace(tokens[0], segments.size());
    if (added) segments.push_back({tokens[0], {}});
    ListedSegment& segment = segments[it->second];
    if (!seen[tokens[0]].insert(tokens[1]).second) {
      throw InputError(fmt::format("{}:{}: frame {} of segment {} is listed twice", path, line,
                                   tokens[1], tokens[0]));
    }
    if (segment.frames.size() == kMaxSequenceFrames) {
      throw InputError(fmt::format("{}:{}: segment {} has more than {} frames", path, line,
                                   tokens[0], kMaxSequenceFrames));
    }
    segment.frames.push_back(tokens[1]);
  }
  return segments;
}

struct Subject {
  std::string name;
  fs::path dir;
  std::string krt_path, frame_list_path;
  std::vector<KrtCamera> cameras;
  std::vector<ListedSegment> segments;
  Eigen::Vector3d frontal = Eigen::Vector3d::Zero();  // mean optical axis of the rig

  const KrtCamera* Camera(const std::string& camera) const {
    for (const KrtCamera& c : cameras) {
      if (c.name == camera) return &c;
    }
    return nullptr;
  }
  const ListedSegment* Segment(const std::string& segment) const {
    for (const ListedSegment& s : segments) {
      if (s.name == segment) return &s;
    }
    return nullptr;
  }
  std::string CameraNames() const {
    std::vector<std::string> names;
    for (const KrtCamera& c : cameras) names.push_back(c.name);
    return JoinFolderNames(names, 12);
  }
};

Eigen::Vector3d OpticalAxis(const PinholeCamera& camera) {
  return camera.cam_from_world.rotation.row(2).transpose().normalized();
}

// Reads KRT and frame_list.txt; "" and a filled subject, or why the subject cannot be used (a file
// is missing). Malformed files throw.
std::string LoadSubject(const fs::path& root, const std::string& name, Subject* subject) {
  subject->name = name;
  subject->dir = root / name;
  subject->krt_path = (subject->dir / "KRT").string();
  subject->frame_list_path = (subject->dir / "frame_list.txt").string();
  if (!IsFile(subject->krt_path)) return fmt::format("{} does not exist", subject->krt_path);
  if (!IsFile(subject->frame_list_path)) {
    return fmt::format("{} does not exist", subject->frame_list_path);
  }
  subject->cameras = ReadKrt(subject->krt_path);
  subject->segments = ReadSegments(subject->frame_list_path);
  for (const KrtCamera& camera : subject->cameras) {
    subject->frontal += OpticalAxis(camera.camera);
  }
  subject->frontal /= static_cast<double>(subject->cameras.size());
  if (subject->segments.empty()) {
    return fmt::format("{} lists no frames", subject->frame_list_path);
  }
  return "";
}

// Meshes of one segment: every listed frame has <frame>.obj or <frame>.bin; transform files for
// all frames or none (protocol 5.5); .bin-only segments need the topology's triangles (5.1).
struct SegmentCheck {
  std::string reason;  // "" when usable
  bool head_pose = false;
  bool has_obj = false;
  std::set<std::string> image_cameras;  // folders of images/<segment>/
};

SegmentCheck CheckSegment(const Subject& subject, const ListedSegment& segment,
                          bool topology_has_triangles) {
  SegmentCheck check;
  const fs::path mesh_dir = subject.dir / "tracked_mesh" / segment.name;
  const fs::path image_dir = subject.dir / "images" / segment.name;
  if (!IsDirectory(mesh_dir)) {
    check.reason = fmt::format("no folder {}", mesh_dir.string());
    return check;
  }
  const std::set<std::string> files = ListFolder(mesh_dir, false);
  std::vector<std::string> no_mesh;
  size_t with_transform = 0;
  std::string first_without_transform;
  for (const std::string& frame : segment.frames) {
    const bool obj = files.count(frame + ".obj") > 0, bin = files.count(frame + ".bin") > 0;
    if (!obj && !bin) no_mesh.push_back(frame);
    check.has_obj = check.has_obj || obj;
    if (files.count(frame + "_transform.txt")) {
      ++with_transform;
    } else if (first_without_transform.empty()) {
      first_without_transform = frame;
    }
  }
  if (!no_mesh.empty()) {
    check.reason = fmt::format(
        "{} of {} listed frames have neither <frame>.obj nor <frame>.bin in {} "
        "(first: {})",
        no_mesh.size(), segment.frames.size(), mesh_dir.string(), no_mesh[0]);
    return check;
  }
  if (with_transform != 0 && with_transform != segment.frames.size()) {
    check.reason = fmt::format(
        "{} of {} frames have a <frame>_transform.txt in {}, the others not (first without: {}); "
        "the head pose must be given for every frame or none (protocol 5.5)",
        with_transform, segment.frames.size(), mesh_dir.string(), first_without_transform);
    return check;
  }
  check.head_pose = with_transform != 0;
  if (!check.has_obj) {
    // The loader takes the first .obj of the folder when the listed frames are all .bin.
    for (const std::string& file : files) {
      if (file.size() > 4 && file.compare(file.size() - 4, 4, ".obj") == 0) check.has_obj = true;
    }
  }
  if (!check.has_obj && !topology_has_triangles) {
    check.reason = fmt::format(
        "the .bin meshes of {} carry no triangles, and neither the topology has \"triangles\" "
        "nor the folder an .obj (protocol 5.1)",
        mesh_dir.string());
    return check;
  }
  if (!IsDirectory(image_dir)) {
    check.reason = fmt::format("no folder {}", image_dir.string());
    return check;
  }
  check.image_cameras = ListFolder(image_dir, true);
  return check;
}

// "" when images/<segment>/<camera>/<frame>.png exists for every frame, else why not.
std::string CheckImages(const Subject& subject, const ListedSegment& segment,
                        const std::string& camera) {
  const fs::path dir = subject.dir / "images" / segment.name / camera;
  if (!IsDirectory(dir)) return fmt::format("no folder {}", dir.string());
  const std::set<std::string> files = ListFolder(dir, false);
  std::vector<std::string> missing;
  for (const std::string& frame : segment.frames) {
    if (!files.count(frame + ".png")) missing.push_back(frame);
  }
  if (missing.empty()) return "";
  return fmt::format("{} of {} frames have no image in {} (first: {}.png)", missing.size(),
                     segment.frames.size(), dir.string(), missing[0]);
}

std::string SequenceId(const std::string& subject, const std::string& segment,
                       const std::string& camera) {
  return fmt::format("{}--{}--{}", subject, segment, camera);
}

// The topology reference written into benchmark.json, and the file it resolves to.
std::string TopologyReference(const std::string& value, const fs::path& root,
                              std::string* resolved) {
  if (value.empty()) throw UsageError("--topology NAME|PATH is required (protocol 5.20)");
  if (IsFile(value)) {
    std::error_code ec;
    const fs::path file = fs::weakly_canonical(fs::absolute(value), ec);
    const fs::path base = fs::weakly_canonical(fs::absolute(root), ec);
    *resolved = file.string();
    const fs::path relative = file.lexically_relative(base);
    if (!relative.empty() && *relative.begin() != "..") return relative.generic_string();
    return file.string();
  }
  try {
    *resolved = ResolveTopologyPath(value, root.string(), "--topology");
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
  return value;
}

struct Selection {
  std::string subject, segment, camera;
  std::string where;  // "<file>:<line>" for the list, else empty
};

std::vector<Selection> ReadSelectionFile(const std::string& path) {
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<Selection> selection;
  std::map<std::string, size_t> seen;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string> tokens = SplitWhitespace(lines[i]);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string where = fmt::format("{}:{}", path, i + 1);
    if (tokens.size() != 3) {
      throw InputError(fmt::format("{}: expected \"<subject> <segment> <camera>\", found {} fields",
                                   where, tokens.size()));
    }
    const std::string key = tokens[0] + '\n' + tokens[1] + '\n' + tokens[2];
    if (auto [it, added] = seen.emplace(key, i + 1); !added) {
      throw InputError(fmt::format("{}: the same sequence as line {}", where, it->second));
    }
    selection.push_back({tokens[0], tokens[1], tokens[2], where});
  }
  if (selection.empty()) throw InputError(fmt::format("{}: lists no sequence", path));
  return selection;
}

// One sequence: (subject, segment, camera).
struct Chosen {
  const Subject* subject;
  const ListedSegment* segment;
  std::string camera;
};

// The scan of one download into a plan (protocol 5.20).
class Planner {
 public:
  Planner(const MultifacePrepareOptions& options, MultifacePreparePlan* plan)
      : options_(options), root_(options.root), plan_(*plan) {}

  void Run();

 private:
  // The subject's KRT and frame list, read once; nullptr when the subject cannot be used (the
  // reason is in problems_).
  const Subject* SubjectOf(const std::string& name);
  const SegmentCheck& CheckOf(const Subject& subject, const ListedSegment& segment);
  void ChooseFromList();
  void ChooseByRule(const std::vector<std::string>& subject_names);
  void ChooseCameras(const Subject& subject, const ListedSegment& segment);
  void ReadImageSize();
  void CheckVertexCount(const Topology& topology) const;
  void Summarise(const std::vector<std::string>& subject_names);
  void Skip(const std::string& subject, const std::string& segment, const std::string& camera,
            const std::string& reason) {
    plan_.skipped.push_back({subject, segment, camera, reason});
  }

  const MultifacePrepareOptions& options_;
  const fs::path root_;
  MultifacePreparePlan& plan_;
  bool has_triangles_ = false;
  std::string topology_file_;
  std::map<std::string, Subject> subjects_;
  std::map<std::string, std::string> problems_;     // subject -> why it cannot be used
  std::map<std::string, SegmentCheck> checks_;      // "<subject>\n<segment>"
  std::map<std::string, size_t> candidate_counts_;  // "<subject>\n<segment>" (the rule)
  std::vector<Chosen> chosen_;                      // in benchmark order
  std::set<std::string> ids_;
};

const Subject* Planner::SubjectOf(const std::string& name) {
  if (const auto it = subjects_.find(name); it != subjects_.end()) return &it->second;
  if (problems_.count(name)) return nullptr;
  Subject subject;
  const std::string problem = LoadSubject(root_, name, &subject);
  if (!problem.empty()) {
    problems_[name] = problem;
    return nullptr;
  }
  return &(subjects_[name] = std::move(subject));
}

const SegmentCheck& Planner::CheckOf(const Subject& subject, const ListedSegment& segment) {
  const std::string key = subject.name + '\n' + segment.name;
  auto it = checks_.find(key);
  if (it == checks_.end()) {
    it = checks_.emplace(key, CheckSegment(subject, segment, has_triangles_)).first;
  }
  return it->second;
}

void Planner::ChooseFromList() {
  plan_.selection = fmt::format("the list {}", options_.sequences_file);
  for (const Selection& s : ReadSelectionFile(options_.sequences_file)) {
    if (const std::string why = UnsafeFileNameReason(s.subject); !why.empty()) {
      throw InputError(
          fmt::format("{}: subject \"{}\" is not a folder name ({})", s.where, s.subject, why));
    }
    if (!IsDirectory(root_ / s.subject)) {
      throw InputError(fmt::format("{}: subject folder {} does not exist", s.where,
                                   (root_ / s.subject).string()));
    }
    const Subject* subject = SubjectOf(s.subject);
    if (subject == nullptr) throw InputError(fmt::format("{}: {}", s.where, problems_[s.subject]));
    const ListedSegment* segment = subject->Segment(s.segment);
    if (segment == nullptr) {
      throw InputError(fmt::format("{}: segment {} is not listed in {}", s.where, s.segment,
                                   subject->frame_list_path));
    }
    if (subject->Camera(s.camera) == nullptr) {
      throw InputError(fmt::format("{}: camera \"{}\" is not in {} (cameras: {})", s.where,
                                   s.camera, subject->krt_path, subject->CameraNames()));
    }
    const SegmentCheck& check = CheckOf(*subject, *segment);
    if (!check.reason.empty()) throw InputError(fmt::format("{}: {}", s.where, check.reason));
    if (const std::string why = CheckImages(*subject, *segment, s.camera); !why.empty()) {
      throw InputError(fmt::format("{}: {}", s.where, why));
    }
    const std::string id = SequenceId(s.subject, s.segment, s.camera);
    if (const std::string why = UnsafeFileNameReason(id); !why.empty()) {
      throw InputError(
          fmt::format("{}: the sequence id {} cannot be a file name ({})", s.where, id, why));
    }
    if (!ids_.insert(id).second) {
      throw InputError(fmt::format("{}: the sequence id {} is used twice", s.where, id));
    }
    chosen_.push_back({subject, segment, s.camera});
  }
}

void Planner::ChooseCameras(const Subject& subject, const ListedSegment& segment) {
  const SegmentCheck& check = CheckOf(subject, segment);
  if (!check.reason.empty()) {
    Skip(subject.name, segment.name, "", check.reason);
    return;
  }
  const fs::path image_dir = subject.dir / "images" / segment.name;
  std::vector<CameraAxis> candidates;
  std::vector<std::string> no_folder;
  for (const KrtCamera& camera : subject.cameras) {
    if (!check.image_cameras.count(camera.name)) {
      no_folder.push_back(camera.name);
    } else if (const std::string why = CheckImages(subject, segment, camera.name); !why.empty()) {
      Skip(subject.name, segment.name, camera.name, why);
    } else {
      candidates.push_back({camera.name, OpticalAxis(camera.camera)});
    }
  }
  if (!no_folder.empty()) {
    Skip(subject.name, segment.name, "",
         fmt::format("{} of {} KRT cameras have no folder in {}: {}", no_folder.size(),
                     subject.cameras.size(), image_dir.string(), JoinFolderNames(no_folder)));
  }
  for (const std::string& folder : check.image_cameras) {
    if (subject.Camera(folder) == nullptr) {
      Skip(
          subject.name, segment.name, folder,
          fmt::format("{} is not a camera of {}", (image_dir / folder).string(), subject.krt_path));
    }
  }
  candidate_counts_[subject.name + '\n' + segment.name] = candidates.size();
  if (candidates.empty()) {
    Skip(subject.name, segment.name, "", "no camera has every frame's image");
    return;
  }
  const size_t k = static_cast<size_t>(options_.cameras_per_segment);
  for (size_t index : SelectDiverseCameras(candidates, subject.frontal, k)) {
    const std::string& camera = candidates[index].name;
    const std::string id = SequenceId(subject.name, segment.name, camera);
    if (const std::string why = UnsafeFileNameReason(id); !why.empty()) {
      Skip(subject.name, segment.name, camera,
           fmt::format("the sequence id {} cannot be a file name ({})", id, why));
    } else if (!ids_.insert(id).second) {
      Skip(subject.name, segment.name, camera, fmt::format("the sequence id {} is used twice", id));
    } else {
      chosen_.push_back({&subject, &segment, camera});
    }
  }
}

void Planner::ChooseByRule(const std::vector<std::string>& subject_names) {
  plan_.selection =
      fmt::format("farthest-point, {} camera{} per segment", options_.cameras_per_segment,
                  options_.cameras_per_segment == 1 ? "" : "s");
  for (const std::string& name : subject_names) {
    const Subject* subject = SubjectOf(name);
    if (subject == nullptr) {
      Skip(name, "", "", problems_[name]);
      continue;
    }
    std::vector<std::string> not_downloaded;
    for (const ListedSegment& segment : subject->segments) {
      if (!IsDirectory(subject->dir / "tracked_mesh" / segment.name) &&
          !IsDirectory(subject->dir / "images" / segment.name)) {
        not_downloaded.push_back(segment.name);
      } else {
        ChooseCameras(*subject, segment);
      }
    }
    if (!not_downloaded.empty()) {
      Skip(name, "", "",
           fmt::format("{} segment{} of {} have neither tracked_mesh/ nor images/ folders (not "
                       "downloaded): {}",
                       not_downloaded.size(), not_downloaded.size() == 1 ? "" : "s",
                       subject->frame_list_path, JoinFolderNames(not_downloaded)));
    }
    std::vector<std::string> unlisted;
    for (const std::string& folder : ListFolder(subject->dir / "tracked_mesh", true)) {
      if (subject->Segment(folder) == nullptr) unlisted.push_back(folder);
    }
    if (!unlisted.empty()) {
      Skip(name, "", "",
           fmt::format("{} folder{} of {} {} not listed in {}: {}", unlisted.size(),
                       unlisted.size() == 1 ? "" : "s", (subject->dir / "tracked_mesh").string(),
                       unlisted.size() == 1 ? "is" : "are", subject->frame_list_path,
                       JoinFolderNames(unlisted)));
    }
  }
}

// One image per subject camera: the first frame of its first sequence (protocol 5.20).
void Planner::ReadImageSize() {
  std::optional<PngSize> size;
  std::set<std::string> read;
  for (const Chosen& c : chosen_) {
    if (!read.insert(c.subject->name + '\n' + c.camera).second) continue;
    const std::string image =
        (c.subject->dir / "images" / c.segment->name / c.camera / (c.segment->frames[0] + ".png"))
            .string();
    const PngSize here = ReadPngSize(image);
    if (here.width > kMaxImageSide || here.height > kMaxImageSide) {
      throw InputError(fmt::format("{}: {} x {} px: image_size allows at most {} per side", image,
                                   here.width, here.height, kMaxImageSide));
    }
    if (!size) {
      size = here;
      plan_.image_source = image;
    } else if (here.width != size->width || here.height != size->height) {
      throw InputError(fmt::format(
          "{} is {} x {} px but {} is {} x {}: benchmark.json has one image_size; prepare "
          "cameras of different sizes separately (--sequences)",
          image, here.width, here.height, plan_.image_source, size->width, size->height));
    }
    const PinholeCamera& camera = c.subject->Camera(c.camera)->camera;
    if (camera.cx < 0 || camera.cy < 0 || camera.cx > here.width || camera.cy > here.height) {
      plan_.warnings.push_back(fmt::format(
          "camera {} of {}: principal point ({}, {}) lies outside its {} x {} image {} (images "
          "rescaled?)",
          c.camera, c.subject->krt_path, camera.cx, camera.cy, here.width, here.height, image));
    }
  }
  plan_.definition.width = size->width;
  plan_.definition.height = size->height;
}

// The topology against one mesh per subject: the first frame of its first sequence.
void Planner::CheckVertexCount(const Topology& topology) const {
  std::set<std::string> checked;
  for (const Chosen& c : chosen_) {
    if (!checked.insert(c.subject->name).second) continue;
    const fs::path base = c.subject->dir / "tracked_mesh" / c.segment->name / c.segment->frames[0];
    const std::string obj = base.string() + ".obj", bin = base.string() + ".bin";
    uint64_t vertices = 0;
    std::string mesh = obj;
    if (IsFile(obj)) {
      vertices = ReadMesh(obj).NumVertices();
    } else {
      mesh = bin;
      std::error_code ec;
      const uintmax_t bytes = fs::file_size(bin, ec);
      if (ec || bytes % 12 != 0) {
        throw InputError(fmt::format("{}: {} bytes is not a whole number of float32 x 3 vertices",
                                     bin, ec ? 0 : bytes));
      }
      vertices = bytes / 12;
    }
    if (vertices != topology.num_vertices) {
      throw InputError(fmt::format("{}: {} vertices, but the topology {} ({}) has {}", mesh,
                                   vertices, plan_.definition.topology, topology_file_,
                                   topology.num_vertices));
    }
  }
}

// Summaries per subject (every subject folder under the rule, the listed ones otherwise), and the
// sequences.
void Planner::Summarise(const std::vector<std::string>& subject_names) {
  std::map<std::string, size_t> index;
  auto summary_of = [&](const std::string& name) -> PrepareSubject& {
    auto [it, added] = index.emplace(name, plan_.subjects.size());
    if (added) {
      PrepareSubject summary;
      summary.name = name;
      if (const auto loaded = subjects_.find(name); loaded != subjects_.end()) {
        summary.usable = true;
        summary.krt_cameras = loaded->second.cameras.size();
        summary.listed_segments = loaded->second.segments.size();
        for (const ListedSegment& s : loaded->second.segments) {
          summary.listed_frames += s.frames.size();
        }
      }
      plan_.subjects.push_back(summary);
    }
    return plan_.subjects[it->second];
  };
  if (options_.sequences_file.empty()) {
    for (const std::string& name : subject_names) summary_of(name);
  }
  for (const Chosen& c : chosen_) {
    PrepareSubject& summary = summary_of(c.subject->name);
    summary.head_pose = summary.head_pose || CheckOf(*c.subject, *c.segment).head_pose;
    auto segment = std::find_if(summary.segments.begin(), summary.segments.end(),
                                [&](const PrepareSegment& s) { return s.name == c.segment->name; });
    if (segment == summary.segments.end()) {
      PrepareSegment added;
      added.name = c.segment->name;
      added.frames = c.segment->frames.size();
      const auto count = candidate_counts_.find(c.subject->name + '\n' + c.segment->name);
      if (count != candidate_counts_.end()) added.cameras_with_images = count->second;
      summary.segments.push_back(added);
      segment = summary.segments.end() - 1;
    }
    segment->cameras.push_back(c.camera);
    SequenceSpec sequence;
    sequence.id = SequenceId(c.subject->name, c.segment->name, c.camera);
    sequence.subject = c.subject->name;
    sequence.segment = c.segment->name;
    sequence.camera = c.camera;
    sequence.frames = c.segment->frames;
    plan_.definition.sequences.push_back(std::move(sequence));
  }
}

void Planner::Run() {
  plan_.root = options_.root;
  plan_.benchmark_path = (root_ / "benchmark.json").string();
  const bool rule = options_.sequences_file.empty();
  if (rule && options_.cameras_per_segment < 1) {
    throw UsageError(fmt::format("--cameras-per-segment must be at least 1, not {}",
                                 options_.cameras_per_segment));
  }
  std::error_code ec;
  if (!fs::exists(root_, ec)) {
    throw InputError(
        fmt::format("{}: no such folder (expected a Multiface download)", options_.root));
  }
  if (!fs::is_directory(root_, ec)) {
    throw InputError(
        fmt::format("{}: not a folder (expected a Multiface download)", options_.root));
  }
  plan_.definition.name = options_.name;
  plan_.definition.units = "mm";
  plan_.definition.topology = TopologyReference(options_.topology, root_, &topology_file_);
  const Topology topology = ReadTopologyJson(topology_file_);
  plan_.topology_vertices = topology.num_vertices;
  has_triangles_ = topology.triangles.has_value();

  std::vector<std::string> subject_names;
  for (const std::string& name : ListFolder(root_, true)) {
    if (IsSubjectFolderName(name)) subject_names.push_back(name);
  }
  if (rule && subject_names.empty()) {
    const std::string hint =
        IsFile(root_ / "KRT")
            ? fmt::format(" ({} has a KRT: it looks like one subject folder; pass its parent)",
                          options_.root)
            : "";
    throw InputError(
        fmt::format("{}: no Multiface subject folder (m--<date>--<n>--<id>--GHS, each with KRT, "
                    "frame_list.txt, tracked_mesh/ and images/){}",
                    options_.root, hint));
  }
  if (rule) {
    ChooseByRule(subject_names);
  } else {
    ChooseFromList();
  }
  if (chosen_.empty()) {
    std::string reasons;
    for (size_t i = 0; i < plan_.skipped.size() && i < 3; ++i) {
      const PrepareSkip& s = plan_.skipped[i];
      reasons += fmt::format("; {}{}{}: {}", s.subject, s.segment.empty() ? "" : "/" + s.segment,
                             s.camera.empty() ? "" : "/" + s.camera, s.reason);
    }
    throw InputError(fmt::format(
        "{}: no usable sequence (no segment with meshes and a camera with every frame's image){}",
        options_.root, reasons));
  }
  ReadImageSize();
  CheckVertexCount(topology);
  Summarise(subject_names);
}

}  // namespace

std::vector<size_t> SelectDiverseCameras(const std::vector<CameraAxis>& candidates,
                                         const Eigen::Vector3d& frontal, size_t k) {
  const size_t n = candidates.size();
  std::vector<bool> taken(n, false);
  // The untaken candidate of largest score; scores within kTie of the largest tie, won by the
  // name that sorts first (two passes, so that the candidates' order cannot matter).
  auto best_of = [&](const std::vector<double>& score) {
    double top = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      if (!taken[i]) top = std::max(top, score[i]);
    }
    size_t best = n;
    for (size_t i = 0; i < n; ++i) {
      if (taken[i] || score[i] < top - kTie) continue;
      if (best == n || candidates[i].name < candidates[best].name) best = i;
    }
    return best;
  };
  std::vector<Eigen::Vector3d> axes;
  for (const CameraAxis& c : candidates) axes.push_back(c.axis.normalized());
  std::vector<size_t> chosen;
  if (n == 0 || k == 0) return chosen;
  const double frontal_norm = frontal.norm();
  std::vector<double> score(n, 0.0);
  if (frontal_norm >= kTie) {
    for (size_t i = 0; i < n; ++i) score[i] = axes[i].dot(frontal / frontal_norm);
  }
  // Then: per candidate, minus its largest cosine to a chosen camera (farther scores higher).
  std::vector<double> farthest(n, std::numeric_limits<double>::infinity());
  for (size_t pick = best_of(score);; pick = best_of(farthest)) {
    chosen.push_back(pick);
    taken[pick] = true;
    if (chosen.size() == std::min(k, n)) break;
    for (size_t i = 0; i < n; ++i) farthest[i] = std::min(farthest[i], -axes[i].dot(axes[pick]));
  }
  return chosen;
}

MultifacePreparePlan PlanMultifaceBenchmark(const MultifacePrepareOptions& options) {
  MultifacePreparePlan plan;
  Planner(options, &plan).Run();
  return plan;
}

nlohmann::ordered_json BenchmarkJson(const BenchmarkSpec& definition) {
  nlohmann::ordered_json json;
  json["name"] = definition.name;
  json["image_size"] = {definition.width, definition.height};
  json["units"] = definition.units;
  json["topology"] = definition.topology;
  if (definition.options.is_object() && !definition.options.empty())
    json["options"] = definition.options;
  nlohmann::ordered_json sequences = nlohmann::ordered_json::array();
  for (const SequenceSpec& s : definition.sequences) {
    nlohmann::ordered_json sequence;
    sequence["id"] = s.id;
    sequence["subject"] = s.subject;
    sequence["segment"] = s.segment;
    sequence["camera"] = s.camera;
    if (!s.frames.empty()) sequence["frames"] = s.frames;
    sequences.push_back(std::move(sequence));
  }
  json["sequences"] = std::move(sequences);
  return json;
}

void PrintPreparePlan(const MultifacePreparePlan& plan, std::ostream& out) {
  size_t frames = 0, segments = 0;
  std::set<std::string> cameras;
  for (const SequenceSpec& s : plan.definition.sequences) {
    frames += s.frames.size();
    cameras.insert(s.subject + '\n' + s.camera);
  }
  for (const PrepareSubject& subject : plan.subjects) segments += subject.segments.size();
  out << fmt::format("prepare {}: {} subject folder{}; selection: {}\n", plan.root,
                     plan.subjects.size(), plan.subjects.size() == 1 ? "" : "s", plan.selection);
  for (const PrepareSubject& subject : plan.subjects) {
    if (!subject.usable) {
      out << fmt::format("  {}: not used (below)\n", subject.name);
      continue;
    }
    out << fmt::format(
        "  {}: KRT {} cameras, frame_list.txt {} segments / {} frames; {} segments used{}\n",
        subject.name, subject.krt_cameras, subject.listed_segments, subject.listed_frames,
        subject.segments.size(),
        subject.segments.empty()
            ? ""
            : (subject.head_pose ? ", head poses (<frame>_transform.txt)" : ", no head poses"));
    for (const PrepareSegment& segment : subject.segments) {
      std::string names;
      for (const std::string& camera : segment.cameras) names += " " + camera;
      const std::string candidates =
          segment.cameras_with_images == 0
              ? ""
              : fmt::format(", {} cameras with every image", segment.cameras_with_images);
      out << fmt::format("    {}: {} frames{}; sequences:{}\n", segment.name, segment.frames,
                         candidates, names);
    }
  }
  if (!plan.skipped.empty()) {
    out << fmt::format("  not used ({}):\n", plan.skipped.size());
    for (const PrepareSkip& s : plan.skipped) {
      out << fmt::format("    {}{}{}: {}\n", s.subject, s.segment.empty() ? "" : "/" + s.segment,
                         s.camera.empty() ? "" : " camera " + s.camera, s.reason);
    }
  }
  for (const std::string& warning : plan.warnings) out << "  warning: " << warning << "\n";
  out << fmt::format(
      "  image size {} x {} (read from the header of one image per camera, e.g. {})\n",
      plan.definition.width, plan.definition.height, plan.image_source);
  out << fmt::format("  topology {} ({} vertices)\n", plan.definition.topology,
                     plan.topology_vertices);
  out << fmt::format("  {} sequences ({} segments, {} subject cameras), {} frames\n",
                     plan.definition.sequences.size(), segments, cameras.size(), frames);
}

}  // namespace ssme
