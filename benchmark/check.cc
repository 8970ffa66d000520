#include "benchmark/check.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/selection.h"
#include "core/error.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

// The missing frames of a sequence as runs of consecutive GT frames: "000132 .. 000145 (14)".
std::string MissingFrameRuns(const std::vector<std::string>& frames,
                             const std::vector<std::string>& missing) {
  std::map<std::string, size_t> index;
  for (size_t t = 0; t < frames.size(); ++t) index.emplace(frames[t], t);
  std::vector<size_t> ts;
  for (const std::string& name : missing) ts.push_back(index.at(name));
  std::sort(ts.begin(), ts.end());
  std::string out;
  for (size_t i = 0; i < ts.size();) {
    size_t j = i;
    while (j + 1 < ts.size() && ts[j + 1] == ts[j] + 1) ++j;
    out += i ? ", " : "";
    out += j == i ? frames[ts[i]]
                  : fmt::format("{} .. {} ({})", frames[ts[i]], frames[ts[j]], j - i + 1);
    i = j + 1;
  }
  return out;
}

std::string MethodLabel(const MethodEntry& entry) {
  const MethodSpec& definition = entry.definition;
  return fmt::format(
      "\"{}\" [{}, adapter {}{}]", definition.name, definition.category, definition.adapter,
      definition.options.contains("temporal_sigma") ? ", with a smoothed entry" : "");
}

// The topology against the meshes and the GT: a vertex count unlike every mesh's, no keypoints7
// for the CD, no GT region declared.
void CheckTopology(const MethodEntry& entry, const GtDataset& gt, const CheckOptions& options,
                   const std::map<uint32_t, std::vector<std::string>>& wrong_counts,
                   MethodCheckReport* report) {
  const std::string where = (fs::path(entry.dir) / "method.json").string();
  const Topology& topology = entry.topology;
  for (const auto& [count, files] : wrong_counts) {
    report->problems.push_back(fmt::format(
        "{}: {} mesh{} of {} vertices (e.g. {}), but the topology \"{}\" has {}: a wrong "
        "\"topology\", or meshes cut or merged by the export? A descriptor for these meshes: "
        "ssme_topology transfer --mesh {} --name NAME --out {}/NAME.json (docs/protocol.md 5.14)",
        where, files.size(), files.size() == 1 ? "" : "es", count, files.front(), topology.name,
        topology.num_vertices, files.front(), entry.dir));
  }
  if (options.cd_alignment != "none" && topology.keypoints7.size() != 7) {
    report->problems.push_back(fmt::format(
        "{}: the topology \"{}\" has no keypoints7, which the CD alignment needs (protocol 3.1; "
        "--cd-alignment none skips it); ssme_topology transfer gives a descriptor keypoints7 "
        "(regions/README.md)",
        where, topology.name));
  }
  std::vector<std::string> modelled;
  for (const std::string& region : gt.topology.region_names) {
    if (topology.HasRegion(region)) modelled.push_back(region);
  }
  if (modelled.empty()) {
    std::string regions;
    for (const std::string& r : gt.topology.region_names)
      regions += (regions.empty() ? "" : ", ") + r;
    report->problems.push_back(fmt::format(
        "{}: the topology \"{}\" declares none of the GT regions ({}): every value would be null "
        "(\"not modelled by the prediction\", protocol 2.8)",
        where, topology.name, regions));
  }
}

MethodCheckReport CheckMethod(const std::string& dir, const GtDataset& gt,
                              const std::vector<std::string>& all_ids,
                              const CheckOptions& options) {
  MethodCheckReport report;
  report.dir = dir;
  MethodFolderCheck folder = CheckMethodFolder(dir);
  report.problems = std::move(folder.problems);
  // Where missing things go: problems, or warnings with --allow-missing.
  std::vector<std::string>& missing_sink =
      options.allow_missing ? report.warnings : report.problems;
  std::string topology_reference;
  if (!folder.entries.empty()) topology_reference = folder.entries.front().definition.topology;
  try {
    for (const ForeignFolder& stray : ForeignSequenceFolders(dir, all_ids, topology_reference)) {
      missing_sink.push_back(ForeignFolderMessage(stray));
    }
  } catch (const InputError& e) {
    report.problems.push_back(e.what());
  }
  if (folder.entries.empty()) return report;          // method.json or its topology does not load
  const MethodEntry& entry = folder.entries.front();  // the raw entry: the files are the same
  report.label = MethodLabel(entry);
  std::map<uint32_t, std::vector<std::string>> wrong_counts;
  for (size_t s = 0; s < gt.sequences.size(); ++s) {
    const PredictionFileCheck files = CheckPredictionFiles(entry, gt, s, options.strict);
    const GtSequence& sequence = gt.sequences[s];
    const std::string folder_path = (fs::path(dir) / sequence.definition.id).string();
    ++report.sequences;
    report.frames += files.num_frames;
    report.matched += files.num_frames - files.missing_frames.size();
    if (files.num_frames > 0 && files.missing_frames.size() == files.num_frames) {
      missing_sink.push_back(fmt::format(
          "{}: {}: none of the {} GT frames has a mesh{}", folder_path,
          files.folder_present ? "0 frames matched" : "no such folder", files.num_frames,
          files.unmatched_files.empty()
              ? ""
              : fmt::format(" (meshes/ holds {} files named otherwise, e.g. {})",
                            files.unmatched_files.size(),
                            fs::path(files.unmatched_files.front()).filename().string())));
    } else if (!files.missing_frames.empty()) {
      missing_sink.push_back(fmt::format(
          "{}: {} of {} frames missing: {}", folder_path, files.missing_frames.size(),
          files.num_frames, MissingFrameRuns(sequence.definition.frames, files.missing_frames)));
    }
    if (!files.unmatched_files.empty() && files.missing_frames.size() != files.num_frames) {
      report.warnings.push_back(fmt::format(
          "{}/meshes: {} mesh files match no GT frame (e.g. {}); they are not evaluated",
          folder_path, files.unmatched_files.size(),
          fs::path(files.unmatched_files.front()).filename().string()));
    }
    report.problems.insert(report.problems.end(), files.problems.begin(), files.problems.end());
    report.warnings.insert(report.warnings.end(), files.warnings.begin(), files.warnings.end());
    for (const auto& [count, meshes] : files.wrong_vertex_counts) {
      std::vector<std::string>& all = wrong_counts[count];
      all.insert(all.end(), meshes.begin(), meshes.end());
    }
  }
  CheckTopology(entry, gt, options, wrong_counts, &report);
  return report;
}

}  // namespace

size_t TreeCheckReport::NumProblems() const {
  size_t n = problems.size();
  for (const MethodCheckReport& method : methods) n += method.problems.size();
  return n;
}

TreeCheckReport CheckPredictionTree(const CheckOptions& options) {
  GtDataset gt = LoadGroundTruth(options.gt_dir);
  std::vector<std::string> all_ids;
  for (const GtSequence& sequence : gt.sequences) all_ids.push_back(sequence.definition.id);
  SelectSequences(options.sequence_globs, &gt);
  TreeCheckReport report;
  report.gt_name = gt.definition.name;
  report.sequences = gt.sequences.size();
  for (const GtSequence& sequence : gt.sequences)
    report.frames += sequence.definition.frames.size();
  const PredictionFolders folders = FindPredictionFolders(options.pred_dir, options.method_globs);
  for (const std::string& name : folders.ignored) {
    const bool method_like =
        std::any_of(folders.unlisted_methods.begin(), folders.unlisted_methods.end(),
                    [&](const std::string& path) { return fs::path(path).filename() == name; });
    if (!method_like) report.ignored.push_back(name);
  }
  for (const std::string& path : folders.unlisted_methods) {
    report.problems.push_back(fmt::format(
        "{}: has sequence folders with meshes/ but no method.json, so an evaluation ignores it "
        "(ssme_eval init {} --gt {} --adapter A --category C --topology T writes one)",
        path, path, options.gt_dir));
  }
  for (const std::string& dir : folders.methods) {
    report.methods.push_back(CheckMethod(dir, gt, all_ids, options));
  }
  return report;
}

void PrintTreeCheck(const TreeCheckReport& report, std::ostream& out) {
  out << fmt::format("Ground truth \"{}\": {} sequences, {} frames\n", report.gt_name,
                     report.sequences, report.frames);
  size_t methods_with_problems = 0;
  for (const MethodCheckReport& method : report.methods) {
    const std::string name = fs::path(method.dir).lexically_normal().filename().string();
    const std::string label = method.label.empty() ? "" : " " + method.label;
    const std::string counts = method.label.empty()
                                   ? "its sequences are checked once method.json loads"
                                   : fmt::format("{} sequences, {}/{} frames matched",
                                                 method.sequences, method.matched, method.frames);
    if (method.problems.empty()) {
      out << fmt::format(
          "{}{}: ok ({}{})\n", name, label, counts,
          method.warnings.empty() ? "" : fmt::format(", {} warnings", method.warnings.size()));
    } else {
      ++methods_with_problems;
      out << fmt::format("{}{}: {} problem{} ({})\n", name, label, method.problems.size(),
                         method.problems.size() == 1 ? "" : "s", counts);
    }
    for (const std::string& problem : method.problems) out << "  problem: " << problem << "\n";
    for (const std::string& warning : method.warnings) out << "  warning: " << warning << "\n";
  }
  for (const std::string& problem : report.problems) out << "problem: " << problem << "\n";
  if (!report.ignored.empty()) {
    std::string names;
    for (const std::string& name : report.ignored) names += (names.empty() ? "" : ", ") + name;
    out << "ignored (no method.json, no sequence folders): " << names << "\n";
  }
  const size_t problems = report.NumProblems();
  if (problems == 0) {
    out << fmt::format("{} methods checked: no problems\n", report.methods.size());
  } else {
    out << fmt::format("{} problem{} in {} of {} methods{}\n", problems, problems == 1 ? "" : "s",
                       methods_with_problems, report.methods.size(),
                       report.problems.empty()
                           ? ""
                           : fmt::format(" and {} other folder{}", report.problems.size(),
                                         report.problems.size() == 1 ? "" : "s"));
  }
  out << std::flush;
}

}  // namespace ssme
