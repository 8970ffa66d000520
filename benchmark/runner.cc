#include "benchmark/runner.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

#include "benchmark/aggregate.h"
#include "benchmark/cache.h"
#include "benchmark/progress.h"
#include "benchmark/result_codec.h"
#include "benchmark/selection.h"
#include "benchmark/statistics.h"
#include "core/closest_name.h"
#include "core/error.h"
#include "io/dataset_json.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "metrics/chamfer.h"
#include "metrics/gt_render.h"
#include "metrics/ssme.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestSchema = "ssme-manifest/1";

std::string ManifestPath(const std::string& out_dir) {
  return (fs::path(out_dir) / "cache" / "manifest.json").string();
}

// Ids become file names (results/<id>.json, cache/<entry>/<sequence>.json): the one file-name rule
// of io/file_io.h.
void CheckFileName(const std::string& id, const std::string& what) {
  if (const std::string reason = UnsafeFileNameReason(id); !reason.empty()) {
    throw InputError(fmt::format("{} \"{}\" cannot be used as a file name ({})", what, id, reason));
  }
}

std::string JoinNames(const std::vector<std::string>& names, size_t max_shown) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < max_shown; ++i) {
    if (i > 0) out += ", ";
    out += names[i];
  }
  if (names.size() > max_shown) out += fmt::format(", ... ({} more)", names.size() - max_shown);
  return out;
}

CdAlignment ParseAlignment(const std::string& name) {
  if (name == "similarity") return CdAlignment::kSimilarity;
  if (name == "rigid") return CdAlignment::kRigid;
  if (name == "none") return CdAlignment::kNone;
  throw UsageError(
      fmt::format("--cd-alignment must be similarity, rigid or none, not \"{}\"", name));
}

void CheckConfig(const EvalConfig& config) {
  if (config.num_windows < 1) throw UsageError("--windows must be at least 1");
  if (config.stride < 1) throw UsageError("--stride must be at least 1");
  if (!(config.min_coverage >= 0 && config.min_coverage <= 1)) {
    throw UsageError("--min-coverage must be in [0, 1]");
  }
  if (config.cd_every < 0) throw UsageError("--cd-every must be 0 (no CD) or at least 1");
  for (int frame : config.heatmap_frames) {
    if (frame < 0) throw UsageError("--heatmaps frame indices must be >= 0");
  }
  // 0 is "not given" (EvalConfig); the CLI refuses an explicit 0 before it gets here.
  if (!(config.heatmap_max >= 0) || !std::isfinite(config.heatmap_max)) {
    throw UsageError("--heatmap-max must be a finite number of pixels > 0");
  }
  ParseAlignment(config.cd_alignment);
}

// --strict: a frame gap (protocol 5.6) is an input error listing the gaps of every sequence.
void CheckFrameGaps(const GtDataset& gt) {
  std::vector<std::string> problems;
  for (const GtSequence& sequence : gt.sequences) {
    const FrameSpacing& spacing = sequence.spacing;
    if (spacing.gaps.empty()) continue;
    std::vector<std::string> gaps;
    for (const FrameGap& gap : spacing.gaps) {
      gaps.push_back(fmt::format("{} -> {} (step {})", gap.from, gap.to, gap.step));
    }
    problems.push_back(
        fmt::format("sequence \"{}\" (frames of {}): {} gap{} where the usual step is {}: {}",
                    sequence.definition.id, sequence.frames_source, gaps.size(),
                    gaps.size() == 1 ? "" : "s", *spacing.step, JoinNames(gaps, 5)));
  }
  if (problems.empty()) return;
  std::string message = "--strict: frame gaps (protocol 5.6): ";
  for (size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : "") + problems[i];
  throw InputError(message);
}

// The GT warnings of a sequence: its frame gaps (protocol 5.6).
std::vector<std::string> SequenceWarnings(const GtSequence& sequence) {
  std::vector<std::string> warnings;
  for (const FrameGap& gap : sequence.spacing.gaps) {
    warnings.push_back(FrameGapWarning(gap, *sequence.spacing.step));
  }
  return warnings;
}

// "head pose applied (60 <frame>_transform.txt files)" and the like, for the plan.
std::string HeadPoseNote(const GtSequence& sequence) {
  if (sequence.head_pose_applied) {
    return fmt::format("head pose applied ({} <frame>_transform.txt files)",
                       sequence.head_pose_paths.size());
  }
  if (sequence.head_pose_files == 0)
    return "head pose not applied (no <frame>_transform.txt files)";
  return fmt::format(
      "head pose not applied (apply_head_pose is false; {} <frame>_transform.txt files ignored)",
      sequence.head_pose_files);
}

// Why a pair has no matched frame, naming the folder and what is closest to it.
std::string EmptyPairMessage(const MethodEntry& entry, const GtSequence& sequence,
                             const PredictionSequence& prediction,
                             const std::vector<ForeignFolder>& foreign) {
  const std::string folder = (fs::path(entry.dir) / sequence.definition.id).string();
  if (!prediction.folder_present) {
    std::vector<std::string> names;
    for (const ForeignFolder& stray : foreign) {
      names.push_back(fs::path(stray.path).filename().string());
    }
    const std::string closest = ClosestName(sequence.definition.id, names);
    return fmt::format(
        "{}: no such folder, so none of the {} frames of GT sequence \"{}\" is "
        "predicted{}",
        folder, sequence.definition.frames.size(), sequence.definition.id,
        closest.empty() ? "" : fmt::format(" (closest folder there: \"{}\")", closest));
  }
  std::string files;
  if (!prediction.unmatched_files.empty()) {
    files = fmt::format("; meshes/ holds {} files named otherwise, e.g. {}",
                        prediction.unmatched_files.size(),
                        fs::path(prediction.unmatched_files.front()).filename().string());
  }
  return fmt::format(
      "{}: 0 of {} frames matched: no meshes/<frame>.obj or .ply named after a GT frame ({} ... "
      "{}){}",
      folder, sequence.definition.frames.size(), sequence.definition.frames.front(),
      sequence.definition.frames.back(), files);
}

ordered_json ManifestJson(const RunPlan& plan) {
  ordered_json json = ordered_json::object();
  json["schema"] = kManifestSchema;
  json["benchmark"] = plan.gt.definition.name;
  json["config"] = ConfigToJson(plan.config);
  json["regions"] = plan.region_names;
  ordered_json sequences = ordered_json::array();
  for (const GtSequence& sequence : plan.gt.sequences) sequences.push_back(sequence.definition.id);
  json["sequences"] = std::move(sequences);
  ordered_json entries = ordered_json::array();
  for (const MethodEntry& entry : plan.entries) entries.push_back(MethodToJson(entry.method));
  json["entries"] = std::move(entries);
  ordered_json pairs = ordered_json::array();
  for (const PlannedPair& pair : plan.pairs) {
    ordered_json p = ordered_json::object();
    p["entry"] = plan.entries[pair.entry].method.id;
    p["sequence"] = plan.gt.sequences[pair.sequence].definition.id;
    p["key"] = pair.key;
    pairs.push_back(std::move(p));
  }
  json["pairs"] = std::move(pairs);
  return json;
}

}  // namespace

void ParseShard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  int i = -1, n = -1;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t used_i = 0, used_n = 0;
    const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
    i = std::stoi(a, &used_i);
    n = std::stoi(b, &used_n);
    if (used_i != a.size() || used_n != b.size()) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw UsageError(fmt::format("--shard must be i/N (e.g. 0/4), not \"{}\"", text));
  }
  if (n < 1 || i < 0 || i >= n) {
    throw UsageError(fmt::format("--shard {}: need N >= 1 and 0 <= i < N", text));
  }
  *index = i;
  *count = n;
}

RunPlan PlanRun(const RunOptions& options) {
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw UsageError("bad shard");
  }
  RunPlan plan;
  plan.config = options.config;
  plan.config.tool_version = ToolVersion();
  CheckConfig(plan.config);

  plan.gt = LoadGroundTruth(options.gt_dir);
  // Every GT id, also those --sequences leaves out: a folder named after one is no stray folder.
  std::vector<std::string> all_ids;
  for (const GtSequence& sequence : plan.gt.sequences) all_ids.push_back(sequence.definition.id);
  SelectSequences(plan.config.sequence_filter, &plan.gt);
  if (plan.config.strict) CheckFrameGaps(plan.gt);
  plan.region_names = plan.gt.topology.region_names;
  for (const GtSequence& sequence : plan.gt.sequences) {
    CheckFileName(sequence.definition.id, "sequence id");
  }
  {
    std::set<std::string> ids;
    for (const GtSequence& sequence : plan.gt.sequences) {
      if (!ids.insert(sequence.definition.id).second) {
        throw InputError(fmt::format("{}/benchmark.json: sequence id \"{}\" appears twice",
                                     options.gt_dir, sequence.definition.id));
      }
    }
  }

  // A method may come as two folders of one name, one per category (the paper's Table 2 shows
  // "Ours" in both blocks); two entries of one name in one category would be ambiguous rows. A
  // smoothed entry has a row of its own where needed (BuildTableLayout), so it is told apart.
  std::map<std::tuple<std::string, std::string, bool>, std::string> folder_of_name;
  std::map<std::string, size_t> entry_of_id;
  const PredictionFolders folders = FindPredictionFolders(options.pred_dir, options.method_globs);
  plan.ignored_folders = folders.ignored;
  plan.unlisted_methods = folders.unlisted_methods;
  // Protocol 5.7: a folder that names no GT sequence holds predictions nobody evaluates (e.g. one
  // named after the segment), and a pair without a matched frame evaluates nothing; both are
  // refused unless --allow-missing, so that an empty evaluation cannot rank.
  std::vector<std::string> empties;
  std::map<std::string, std::vector<ForeignFolder>> foreign_of_folder;
  for (const std::string& folder : folders.methods) {
    std::vector<MethodEntry> entries = LoadMethod(folder);
    if (entries.empty()) continue;
    std::vector<ForeignFolder>& foreign = foreign_of_folder[entries.front().dir];
    foreign = ForeignSequenceFolders(folder, all_ids, entries.front().definition.topology);
    for (const ForeignFolder& stray : foreign) empties.push_back(ForeignFolderMessage(stray));
    for (const MethodEntry& entry : entries) {
      const std::string& name = entry.method.name;
      const bool smoothed = entry.method.temporal_sigma > 0;
      auto [it, inserted] =
          folder_of_name.emplace(std::make_tuple(name, entry.method.category, smoothed), folder);
      if (!inserted) {
        throw InputError(fmt::format(
            "{}/method.json and {}/method.json both have the name \"{}\" in category \"{}\"{}; "
            "a method name identifies one leaderboard row per category and must be unique there",
            it->second, folder, name, entry.method.category,
            smoothed ? " (temporal_sigma entries)" : ""));
      }
    }
    for (MethodEntry& entry : entries) {
      CheckFileName(entry.method.id, "method entry id");
      if (entry_of_id.count(entry.method.id)) {
        throw InputError(fmt::format("{}: entry id \"{}\" is also produced by another folder",
                                     folder, entry.method.id));
      }
      entry_of_id[entry.method.id] = 0;
      plan.entries.push_back(std::move(entry));
    }
  }
  std::sort(plan.entries.begin(), plan.entries.end(),
            [](const MethodEntry& a, const MethodEntry& b) { return a.method.id < b.method.id; });

  std::vector<size_t> sequence_order(plan.gt.sequences.size());
  for (size_t s = 0; s < sequence_order.size(); ++s) sequence_order[s] = s;
  std::sort(sequence_order.begin(), sequence_order.end(), [&](size_t a, size_t b) {
    return plan.gt.sequences[a].definition.id < plan.gt.sequences[b].definition.id;
  });
  std::vector<std::string> strict_problems;
  for (size_t e = 0; e < plan.entries.size(); ++e) {
    for (size_t rank = 0; rank < sequence_order.size(); ++rank) {
      const size_t s = sequence_order[rank];
      PlannedPair pair;
      pair.entry = e;
      pair.sequence = s;
      const GtSequence& sequence = plan.gt.sequences[s];
      const PredictionSequence prediction =
          OpenPrediction(plan.entries[e], plan.gt, s, plan.config.strict);
      pair.num_frames = sequence.definition.frames.size();
      for (size_t t : prediction.missing_frames) {
        pair.missing_frames.push_back(sequence.definition.frames.at(t));
      }
      pair.unmatched_files = prediction.unmatched_files;
      pair.warnings = prediction.warnings;
      // The raw entry speaks for its smoothed one: one message per folder and sequence.
      if (pair.missing_frames.size() == pair.num_frames &&
          plan.entries[e].method.temporal_sigma == 0) {
        empties.push_back(EmptyPairMessage(plan.entries[e], sequence, prediction,
                                           foreign_of_folder[plan.entries[e].dir]));
      }
      pair.key = ComputePairKey(plan.gt, s, plan.entries[e], plan.config);
      // Whole sequences per shard, so that a shard evaluates all entries of a sequence in shared
      // passes (protocol 6.9).
      pair.in_shard = rank % options.shard_count == static_cast<size_t>(options.shard_index);
      if (plan.config.strict && !pair.missing_frames.empty()) {
        strict_problems.push_back(fmt::format(
            "{}/{}: {} missing frames ({})", plan.entries[e].method.id, sequence.definition.id,
            pair.missing_frames.size(), JoinNames(pair.missing_frames, 10)));
      }
      plan.pairs.push_back(std::move(pair));
    }
  }
  if (!empties.empty()) {
    if (!options.allow_missing) {
      std::string message;
      for (size_t i = 0; i < empties.size(); ++i) message += (i ? "; " : "") + empties[i];
      throw InputError(message + " (--allow-missing evaluates them anyway)");
    }
    for (const std::string& empty : empties) plan.warnings.push_back(empty);
  }
  for (const GtSequence& sequence : plan.gt.sequences) {
    const size_t frames = sequence.definition.frames.size();
    if (frames == 0 || static_cast<size_t>(plan.config.num_windows) <= frames - 1) continue;
    plan.warnings.push_back(fmt::format(
        "--windows {}: sequence \"{}\" has {} frames, so its windows stop at h = {} (SSME_h of "
        "larger h is null there; protocol 2.6)",
        plan.config.num_windows, sequence.definition.id, frames, frames - 1));
  }
  if (!strict_problems.empty()) {
    // One line: scripts read the message as the last line of stderr.
    std::string message = "--strict: predicted frames are missing: ";
    for (size_t i = 0; i < strict_problems.size(); ++i) {
      message += (i ? "; " : "") + strict_problems[i];
    }
    throw InputError(message);
  }
  return plan;
}

std::vector<std::string> UnlistedMethodWarnings(const RunPlan& plan) {
  std::vector<std::string> warnings;
  for (const std::string& folder : plan.unlisted_methods) {
    warnings.push_back(fmt::format(
        "warning: {} has sequence folders with meshes/ but no method.json: ignored (ssme_eval "
        "init {} --gt GT --adapter A --category C --topology T writes one)",
        folder, folder));
  }
  return warnings;
}

void PrintPlan(const RunPlan& plan, std::ostream& out) {
  size_t total_frames = 0;
  for (const GtSequence& sequence : plan.gt.sequences)
    total_frames += sequence.definition.frames.size();
  std::set<std::string> folders;
  for (const MethodEntry& entry : plan.entries) folders.insert(entry.method.folder);
  out << fmt::format("Ground truth \"{}\": {} sequences, {} frames, image {}x{}, regions {}\n",
                     plan.gt.definition.name, plan.gt.sequences.size(), total_frames,
                     plan.gt.definition.width, plan.gt.definition.height,
                     JoinNames(plan.region_names, 100));
  for (const GtSequence& sequence : plan.gt.sequences) {
    out << fmt::format("  {}: {} frames, {}\n", sequence.definition.id,
                       sequence.definition.frames.size(), HeadPoseNote(sequence));
    const std::vector<std::string> warnings = SequenceWarnings(sequence);
    constexpr size_t kShown = 10;
    for (size_t i = 0; i < warnings.size() && i < kShown; ++i) {
      out << "      warning: " << warnings[i] << "\n";
    }
    if (warnings.size() > kShown) {
      out << fmt::format("      warning: ... {} more frame gaps (listed in the results)\n",
                         warnings.size() - kShown);
    }
  }
  out << fmt::format("Predictions: {} methods, {} entries\n", folders.size(), plan.entries.size());
  if (!plan.ignored_folders.empty()) {
    out << fmt::format("  ignored (no method.json): {}\n", JoinNames(plan.ignored_folders, 20));
  }
  for (const std::string& warning : UnlistedMethodWarnings(plan)) out << "  " << warning << "\n";
  size_t missing_total = 0, unmatched_total = 0;
  for (size_t e = 0; e < plan.entries.size(); ++e) {
    const MethodInfo& method = plan.entries[e].method;
    out << fmt::format(
        "  {} \"{}\" [{}, adapter {}{}]\n", method.id, method.name, method.category, method.adapter,
        method.temporal_sigma > 0 ? fmt::format(", temporal sigma {} frames", method.temporal_sigma)
                                  : "");
    for (const PlannedPair& pair : plan.pairs) {
      if (pair.entry != e) continue;
      const std::string& id = plan.gt.sequences[pair.sequence].definition.id;
      const size_t matched = pair.num_frames - pair.missing_frames.size();
      out << fmt::format("    {}: {}/{} frames matched", id, matched, pair.num_frames);
      if (!pair.missing_frames.empty()) {
        out << fmt::format(", {} missing: {}", pair.missing_frames.size(),
                           JoinNames(pair.missing_frames, 8));
      }
      if (!pair.unmatched_files.empty()) {
        out << fmt::format(", {} unmatched files: {}", pair.unmatched_files.size(),
                           JoinNames(pair.unmatched_files, 5));
      }
      out << "\n";
      for (const std::string& warning : pair.warnings) out << "      warning: " << warning << "\n";
      missing_total += pair.missing_frames.size();
      unmatched_total += pair.unmatched_files.size();
    }
  }
  // A --heatmaps frame a sequence does not have gives no map there; say so before the long work.
  for (int frame : plan.config.heatmap_frames) {
    size_t beyond = 0;
    for (const GtSequence& sequence : plan.gt.sequences) {
      beyond += static_cast<size_t>(frame) >= sequence.definition.frames.size() ? 1 : 0;
    }
    if (beyond > 0) {
      out << fmt::format(
          "warning: --heatmaps frame {} is beyond the last frame of {} of {} sequences: no error "
          "map there\n",
          frame, beyond, plan.gt.sequences.size());
    }
  }
  for (const std::string& warning : plan.warnings) out << "warning: " << warning << "\n";
  size_t in_shard = 0;
  for (const PlannedPair& pair : plan.pairs) in_shard += pair.in_shard ? 1 : 0;
  out << fmt::format(
      "{} (entry, sequence) pairs, {} in this run; {} missing frames, {} unmatched "
      "files in total\n",
      plan.pairs.size(), in_shard, missing_total, unmatched_total);
  out << std::flush;
}

namespace {

// The prediction-independent inputs of protocol 2 for a sequence: the run's windows, stride and
// coverage floor, the --heatmaps frames inside the sequence, and the flows for the .flo export.
SsmeOptions SsmeOptionsFor(const RunPlan& plan, const GtSequence& sequence, int threads,
                           int flow_h) {
  const EvalConfig& config = plan.config;
  SsmeOptions options;
  options.num_windows = config.num_windows;
  options.stride = config.stride;
  options.min_coverage = config.min_coverage;
  options.num_threads = threads;
  options.flow_h = flow_h;  // flows for the .flo export; no number depends on it
  for (int frame : config.heatmap_frames) {
    if (static_cast<size_t>(frame) < sequence.source->NumFrames()) {
      options.error_map_frames.push_back(frame);
    }
  }
  return options;
}

// The GT's regions, each with whether the entry's topology models it (protocol 2.9).
std::vector<SsmeRegionInput> RegionInputsOf(const RunPlan& plan, const MethodEntry& entry) {
  std::vector<SsmeRegionInput> regions;
  for (const std::string& name : plan.region_names) {
    regions.push_back({name, entry.topology.HasRegion(name)});
  }
  return regions;
}

// A GT that no sample pixel sees in any frame (camera behind the mesh or looking away) leaves
// nothing to measure: invalid input (docs/reliability.md), not a row of nulls.
void CheckGtSeen(const RunPlan& plan, const GtSequence& sequence, const SsmeSequenceResult& ssme) {
  uint64_t gt_pixels = 0;
  for (const SsmeRegionResult& region : ssme.regions) gt_pixels += region.gt_pixels;
  if (gt_pixels != 0) return;
  throw InputError(fmt::format(
      "{}: sequence \"{}\": the GT mesh covers no sample pixel of camera \"{}\" in any of its {} "
      "frames (camera behind the mesh or looking away? check {}/KRT)",
      (fs::path(plan.gt.dir) / "benchmark.json").string(), sequence.definition.id,
      sequence.definition.camera, sequence.source->NumFrames(),
      (fs::path(plan.gt.dir) / sequence.definition.subject).string()));
}

}  // namespace

// Protocol 2 on one pair; InputError when the GT covers no sample pixel in any frame.
SsmeSequenceResult EvaluateSsme(const RunPlan& plan, const MethodEntry& entry,
                                const GtSequence& sequence, const PredictionSequence& prediction,
                                int threads, int flow_h) {
  SsmeInput input;
  input.gt = sequence.source.get();
  input.pred = prediction.source.get();
  input.width = plan.gt.definition.width;
  input.height = plan.gt.definition.height;
  input.gt_vertex_regions = plan.gt.topology.VertexRegionMasks();
  input.regions = RegionInputsOf(plan, entry);
  SsmeSequenceResult ssme = ComputeSsme(input, SsmeOptionsFor(plan, sequence, threads, flow_h));
  CheckGtSeen(plan, sequence, ssme);
  return ssme;
}

// The pair's frames, warnings and GT facts, and its regions' SSME figures.
SequenceResult SequenceRecord(const RunPlan& plan, size_t sequence_index,
                              const PredictionSequence& prediction,
                              const SsmeSequenceResult& ssme) {
  const GtSequence& sequence = plan.gt.sequences.at(sequence_index);
  SequenceResult result;
  result.id = sequence.definition.id;
  result.num_frames = static_cast<int>(sequence.source->NumFrames());
  for (size_t t : prediction.missing_frames) {
    result.missing_frames.push_back(sequence.definition.frames.at(t));
  }
  result.unmatched_files = prediction.unmatched_files;
  result.warnings = SequenceWarnings(sequence);
  result.warnings.insert(result.warnings.end(), prediction.warnings.begin(),
                         prediction.warnings.end());
  result.head_pose_applied = sequence.head_pose_applied;
  result.frame_step = sequence.spacing.step;
  result.frame_gaps = sequence.spacing.gaps;
  result.segment = sequence.definition.segment;
  result.view = SequenceViewOf(plan.gt, sequence_index, &result.view_reason);
  for (size_t r = 0; r < plan.region_names.size(); ++r) {
    const SsmeRegionResult& in = ssme.regions.at(r);
    RegionResult out;
    out.name = plan.region_names[r];
    out.ssme = in.ssme;
    out.ssme_reason = in.ssme ? "" : in.null_reason;
    out.ssme_h = in.ssme_h;
    out.ssme_h.resize(plan.config.num_windows);
    out.windows_used = in.windows_used;
    out.counts_per_h = in.frames_per_h;
    out.counts_per_h.resize(plan.config.num_windows, 0);
    out.coverage = in.coverage;
    result.regions.push_back(std::move(out));
  }
  return result;
}

// Protocol 3 on the frames t = 0, k, 2k, ... (protocol 3.5) into `result`; none present means
// no CD rather than an error.
void AddCd(const RunPlan& plan, const MethodEntry& entry, const GtSequence& sequence,
           const PredictionSequence& prediction, int threads, SequenceResult* result) {
  const EvalConfig& config = plan.config;
  bool any_cd_frame = false;
  if (config.cd_every > 0) {
    for (size_t t = 0; t < sequence.source->NumFrames(); t += config.cd_every) {
      if (prediction.source->HasFrame(t)) {
        any_cd_frame = true;
        break;
      }
    }
  }
  if (!any_cd_frame) {
    const std::string reason = config.cd_every == 0
                                   ? "CD not evaluated (--cd-every 0)"
                                   : "no evaluated frame (every predicted frame is missing)";
    for (RegionResult& region : result->regions) region.cd_reason = reason;
    return;
  }
  CdInput cd_input;
  cd_input.gt = sequence.source.get();
  cd_input.pred = prediction.source.get();
  cd_input.gt_topology = &plan.gt.topology;
  cd_input.pred_topology = &entry.topology;
  cd_input.regions = plan.region_names;
  CdOptions cd_options;
  cd_options.alignment = ParseAlignment(config.cd_alignment);
  cd_options.frame_step = config.cd_every;
  cd_options.num_threads = threads;
  const CdSequenceResult cd = ComputeCdSequence(cd_input, cd_options);
  for (size_t r = 0; r < plan.region_names.size(); ++r) {
    const CdRegionResult& in = cd.regions.at(r);
    RegionResult& out = result->regions[r];
    if (in.cd) {
      out.cd = in.cd;
    } else {
      out.cd_reason = in.null_reason;
    }
  }
  for (const CdFrameResult& frame : cd.frames) {
    CdFrameResult record = frame;
    record.frame_name = sequence.definition.frames.at(frame.frame);
    record.distances.clear();
    result->cd_frames.push_back(std::move(record));
  }
}

// The error maps as PNG images (protocol 2.11) on the run's colour scale, each with the GT render
// of its frame for the report's figures: the shading and the box of the face pixels (the rank
// region of protocol 5.16: "face", else the first region).
std::vector<ErrorMapImage> RenderErrorMaps(const RunPlan& plan, const MethodInfo& method,
                                           const GtSequence& sequence,
                                           const std::vector<ErrorMap>& maps, int threads) {
  const EvalConfig& config = plan.config;
  const std::vector<uint32_t> vertex_regions = plan.gt.topology.VertexRegionMasks();
  const int face = plan.gt.topology.RegionIndex("face");
  const uint32_t box_regions = plan.gt.topology.region_names.empty() ? 0 : 1u << std::max(face, 0);
  const SampleGrid grid(plan.gt.definition.width, plan.gt.definition.height, config.stride);
  std::vector<ErrorMapImage> images;
  for (const ErrorMap& map : maps) {
    ErrorMapImage image;
    image.frame_index = map.frame;
    image.frame = sequence.definition.frames.at(map.frame);
    // One fixed scale makes the maps of different methods comparable (the paper's Fig. 5);
    // without it each map spans its own range.
    const double vmax = config.heatmap_max > 0 ? config.heatmap_max : OwnErrorMapScale(map);
    image.valid_pixels = std::count_if(map.windows.begin(), map.windows.end(),
                                       [](int windows) { return windows > 0; });
    const std::vector<uint8_t> png = EncodeErrorMapPng(map, vmax);
    image.png.assign(png.begin(), png.end());
    image.vmax = vmax;
    image.file =
        fmt::format("error_maps/{}/{}_{}.png", method.id, sequence.definition.id, image.frame);
    const GtRender gt =
        RenderGt(sequence.source->LoadFrame(map.frame), sequence.source->Triangles(),
                 vertex_regions, box_regions, grid, threads);
    if (!gt.face_box.Empty()) {
      image.face_box = PixelBox{gt.face_box.a0, gt.face_box.b0, gt.face_box.a1, gt.face_box.b1};
    }
    image.gt_png = EncodeGtRenderPng(gt.shade, gt.width, gt.height, image.face_box);
    images.push_back(std::move(image));
  }
  return images;
}

// A record written before the error maps carried their GT render (protocol 5.17) is recomputed,
// so that a resumed run's report equals an uninterrupted one's.
bool HasGtRenders(const SequenceResult& result) {
  return std::all_of(result.error_maps.begin(), result.error_maps.end(),
                     [](const ErrorMapImage& map) { return !map.gt_png.empty(); });
}

namespace {

// Frame t of a source as a sequence of one frame: the CD of that frame alone, for its per-vertex
// export (the same computation as protocol 3 on that frame).
class OneFrameOf : public FrameSource {
 public:
  OneFrameOf(const FrameSource& source, size_t t) : source_(source), t_(t) {}
  size_t NumFrames() const override { return 1; }
  bool HasFrame(size_t t) const override { return t == 0 && source_.HasFrame(t_); }
  MeshFrame LoadFrame(size_t) const override { return source_.LoadFrame(t_); }
  const std::vector<Triangle>& Triangles() const override { return source_.Triangles(); }
  std::string FrameName(size_t) const override { return source_.FrameName(t_); }

 private:
  const FrameSource& source_;
  size_t t_;
};

std::string ExportPrefix(const MethodInfo& method, const GtSequence& sequence, size_t t) {
  return fmt::format("exports/{}/{}_{}", method.id, sequence.definition.id,
                     sequence.definition.frames.at(t));
}

// The files of ExportOptions for the pair's --heatmaps frames (ExportFiles lists the same names).
void WriteExports(const RunPlan& plan, const MethodEntry& entry, const GtSequence& sequence,
                  const PredictionSequence& prediction, const std::vector<ErrorMap>& maps,
                  const ExportOptions& exports, const std::string& out_dir, int threads) {
  const fs::path out(out_dir);
  const bool any_map = exports.png || exports.tiff || exports.flo;
  for (const ErrorMap& map : maps) {
    const std::string prefix = ExportPrefix(entry.method, sequence, map.frame);
    if (any_map) {
      ErrorMapWriteOptions options;
      // The run's scale, as the PNG of error_maps/ (protocol 2.11).
      options.vmax = plan.config.heatmap_max > 0 ? plan.config.heatmap_max : OwnErrorMapScale(map);
      options.write_png = exports.png;
      options.write_tiff = exports.tiff;
      options.write_flows = exports.flo;
      const std::string name = fs::path(prefix).filename().string();
      const ErrorMapEncoding encoded = EncodeErrorMap(map, name, options);
      const std::pair<const char*, const std::string*> files[] = {{".png", &encoded.png},
                                                                  {".tiff", &encoded.tiff},
                                                                  {"_gt.flo", &encoded.gt_flo},
                                                                  {"_pred.flo", &encoded.pred_flo},
                                                                  {".json", &encoded.json}};
      for (const auto& [suffix, bytes] : files) {
        if (!bytes->empty()) WriteFileAtomic((out / (prefix + suffix)).string(), *bytes);
      }
    }
    if (exports.cd_ply && prediction.source->HasFrame(map.frame)) {
      const OneFrameOf gt_frame(*sequence.source, map.frame);
      const OneFrameOf pred_frame(*prediction.source, map.frame);
      CdInput input;
      input.gt = &gt_frame;
      input.pred = &pred_frame;
      input.gt_topology = &plan.gt.topology;
      input.pred_topology = &entry.topology;
      input.regions = plan.region_names;
      input.export_frame = 0;
      CdOptions options;
      options.alignment = ParseAlignment(plan.config.cd_alignment);
      options.num_threads = threads;
      const CdSequenceResult cd = ComputeCdSequence(input, options);
      const std::string path = (out / (prefix + "_cd.ply")).string();
      WriteFileAtomic(
          path, ErrorPlyBytes(sequence.source->LoadFrame(map.frame).vertices,
                              sequence.source->Triangles(), cd.frames.at(0).distances, 0, path));
    }
  }
}

}  // namespace

std::vector<std::string> ExportFiles(const RunPlan& plan, const PlannedPair& pair,
                                     const ExportOptions& exports) {
  const MethodInfo& method = plan.entries.at(pair.entry).method;
  const GtSequence& sequence = plan.gt.sequences.at(pair.sequence);
  const std::set<std::string> missing(pair.missing_frames.begin(), pair.missing_frames.end());
  std::vector<std::string> files;
  std::set<int> done;
  for (int frame : plan.config.heatmap_frames) {
    if (static_cast<size_t>(frame) >= sequence.definition.frames.size() ||
        !done.insert(frame).second) {
      continue;
    }
    const std::string prefix = ExportPrefix(method, sequence, frame);
    if (exports.png) files.push_back(prefix + ".png");
    if (exports.tiff) files.push_back(prefix + ".tiff");
    if (exports.flo) {
      files.push_back(prefix + "_gt.flo");
      files.push_back(prefix + "_pred.flo");
    }
    if (exports.png || exports.tiff || exports.flo) files.push_back(prefix + ".json");
    if (exports.cd_ply && !missing.count(sequence.definition.frames[frame])) {
      files.push_back(prefix + "_cd.ply");
    }
  }
  return files;
}

namespace {

// A pair's record once its SSME is known: the SSME figures, the CD, the error maps and the
// exports.
SequenceResult FinishPair(const RunPlan& plan, const PlannedPair& pair,
                          const PredictionSequence& prediction, const SsmeSequenceResult& ssme,
                          int threads, const ExportOptions& exports, const std::string& out_dir) {
  const MethodEntry& entry = plan.entries.at(pair.entry);
  const GtSequence& sequence = plan.gt.sequences.at(pair.sequence);
  SequenceResult result = SequenceRecord(plan, pair.sequence, prediction, ssme);
  AddCd(plan, entry, sequence, prediction, threads, &result);
  result.error_maps = RenderErrorMaps(plan, entry.method, sequence, ssme.error_maps, threads);
  if (exports.Any() && !out_dir.empty()) {
    WriteExports(plan, entry, sequence, prediction, ssme.error_maps, exports, out_dir, threads);
  }
  return result;
}

int FlowHOf(const ExportOptions& exports) { return exports.flo ? exports.flow_h : 0; }

}  // namespace

SequenceResult EvaluatePair(const RunPlan& plan, const PlannedPair& pair, int threads,
                            const ExportOptions& exports, const std::string& out_dir) {
  const MethodEntry& entry = plan.entries.at(pair.entry);
  const GtSequence& sequence = plan.gt.sequences.at(pair.sequence);
  const PredictionSequence prediction =
      OpenPrediction(entry, plan.gt, pair.sequence, plan.config.strict);
  const SsmeSequenceResult ssme =
      EvaluateSsme(plan, entry, sequence, prediction, threads, FlowHOf(exports));
  return FinishPair(plan, pair, prediction, ssme, threads, exports, out_dir);
}

size_t SharedPassBytes(const RunPlan& plan, const PlannedPair& pair, const ExportOptions& exports) {
  const EvalConfig& config = plan.config;
  // metrics/ssme.cc: a ring of max(N_H + 1, 32) slots, 2 slots + 8 doubles per coordinate.
  const size_t slots = std::max(config.num_windows + 1, 32);
  const size_t ring = static_cast<size_t>(plan.entries.at(pair.entry).topology.num_vertices) * 3 *
                      (2 * slots + 8) * sizeof(double);
  const SampleGrid grid(plan.gt.definition.width, plan.gt.definition.height, config.stride);
  const size_t map_bytes =
      grid.Size() * (sizeof(float) + sizeof(int) + (exports.flo ? 4 * sizeof(float) : 0));
  size_t maps = 0;
  const size_t num_frames = plan.gt.sequences.at(pair.sequence).source->NumFrames();
  std::set<int> frames;
  for (int frame : config.heatmap_frames) {
    if (static_cast<size_t>(frame) < num_frames && frames.insert(frame).second) ++maps;
  }
  return ring + maps * map_bytes;
}

std::vector<std::vector<size_t>> SharedPassGroups(const RunPlan& plan,
                                                  const std::vector<size_t>& pairs,
                                                  const ExportOptions& exports) {
  std::vector<std::vector<size_t>> groups;
  size_t bytes = 0;
  for (size_t index : pairs) {
    const size_t need = SharedPassBytes(plan, plan.pairs.at(index), exports);
    if (groups.empty() || groups.back().size() == kMaxSharedEntries ||
        bytes + need > kSharedPassBudget) {
      groups.emplace_back();
      bytes = 0;
    }
    groups.back().push_back(index);
    bytes += need;
  }
  return groups;
}

std::vector<PairOutcome> EvaluateSharedPass(const RunPlan& plan, const std::vector<size_t>& group,
                                            int threads, const ExportOptions& exports,
                                            const std::string& out_dir) {
  std::vector<PairOutcome> outcomes(group.size());
  if (group.empty()) return outcomes;
  if (group.size() == 1) {
    try {
      outcomes[0].result = EvaluatePair(plan, plan.pairs.at(group[0]), threads, exports, out_dir);
    } catch (const InputError& e) {
      outcomes[0].problem = e.what();
    }
    return outcomes;
  }
  const GtSequence& sequence = plan.gt.sequences.at(plan.pairs.at(group[0]).sequence);
  // Each prediction is opened once; one that cannot be fails its pair only.
  std::vector<std::optional<PredictionSequence>> predictions(group.size());
  std::vector<size_t> opened;
  std::vector<SsmePrediction> inputs;
  for (size_t j = 0; j < group.size(); ++j) {
    const PlannedPair& pair = plan.pairs.at(group[j]);
    if (pair.sequence != plan.pairs.at(group[0]).sequence) {
      throw std::invalid_argument("EvaluateSharedPass: pairs of different sequences");
    }
    try {
      predictions[j] =
          OpenPrediction(plan.entries.at(pair.entry), plan.gt, pair.sequence, plan.config.strict);
    } catch (const InputError& e) {
      outcomes[j].problem = e.what();
      continue;
    }
    opened.push_back(j);
    inputs.push_back(
        {predictions[j]->source.get(), RegionInputsOf(plan, plan.entries.at(pair.entry))});
  }
  if (opened.empty()) return outcomes;
  std::vector<SsmeSequenceResult> ssme;
  try {
    ssme = ComputeSsmeShared(*sequence.source, inputs, plan.gt.definition.width,
                             plan.gt.definition.height, plan.gt.topology.VertexRegionMasks(),
                             SsmeOptionsFor(plan, sequence, threads, FlowHOf(exports)));
  } catch (const InputError&) {
    // Invalid input somewhere in the pass: each pair alone, so that each failure is its own pair's
    // message, as in a run of that pair alone (protocol 6.8).
    ssme.clear();
  }
  for (size_t k = 0; k < opened.size(); ++k) {
    const size_t j = opened[k];
    const PlannedPair& pair = plan.pairs.at(group[j]);
    try {
      if (ssme.empty()) {
        outcomes[j].result = EvaluatePair(plan, pair, threads, exports, out_dir);
      } else {
        CheckGtSeen(plan, sequence, ssme[k]);
        outcomes[j].result =
            FinishPair(plan, pair, *predictions[j], ssme[k], threads, exports, out_dir);
      }
    } catch (const InputError& e) {
      outcomes[j].problem = e.what();
    }
  }
  return outcomes;
}

std::string FailuresPath(const std::string& out_dir) {
  return (fs::path(out_dir) / "failures.json").string();
}

namespace {

// <out>/failures.json ("ssme-failures/1", protocol 6.8) while a run has failed pairs; removed by
// a run without any, so it never describes an earlier run.
void WriteFailures(const std::string& out_dir, const std::vector<PairFailure>& failures) {
  const std::string path = FailuresPath(out_dir);
  if (failures.empty()) {
    std::error_code ec;
    fs::remove(path, ec);
    return;
  }
  ordered_json json;
  json["schema"] = "ssme-failures/1";
  json["failures"] = ordered_json::array();
  for (const PairFailure& failure : failures) {
    ordered_json item;
    item["entry"] = failure.entry_id;
    item["method"] = failure.method_name;
    item["sequence"] = failure.sequence_id;
    item["problem"] = failure.problem;
    json["failures"].push_back(std::move(item));
  }
  WriteFileAtomic(path, DumpJson(json, 1));
}

}  // namespace

EvaluateStats EvaluatePairs(const RunPlan& plan, const RunOptions& options,
                            std::ostream& progress_stream) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  WriteFileAtomic(ManifestPath(options.out_dir), DumpJson(ManifestJson(plan), 1));
  double total_work = 0;
  size_t total_items = 0;
  for (const PlannedPair& pair : plan.pairs) {
    if (!pair.in_shard) continue;
    total_work += pair.num_frames;
    ++total_items;
  }
  Progress progress(progress_stream, Progress::ModeFor(options.quiet, stderr), total_work,
                    total_items);
  EvaluateStats stats;
  // The pairs without a valid record, per sequence in order of first appearance: the entries of
  // one sequence are evaluated in shared passes (SharedPassGroups).
  std::vector<std::pair<size_t, std::vector<size_t>>> to_evaluate;
  for (size_t index = 0; index < plan.pairs.size(); ++index) {
    const PlannedPair& pair = plan.pairs[index];
    if (!pair.in_shard) continue;
    const MethodInfo& method = plan.entries[pair.entry].method;
    const std::string& sequence_id = plan.gt.sequences[pair.sequence].definition.id;
    const std::string path = CacheFilePath(options.out_dir, method.id, sequence_id);
    bool cached = false;
    try {
      const std::optional<CacheRecord> record = ReadCacheRecord(path);
      cached = record && record->key == pair.key && record->entry_id == method.id &&
               record->sequence_id == sequence_id && HasGtRenders(record->result);
    } catch (const InputError& e) {
      if (!options.quiet)
        progress_stream << "\nignoring a damaged cache record: " << e.what() << "\n";
    }
    if (cached && options.exports.Any()) {
      std::error_code ec;
      for (const std::string& file : ExportFiles(plan, pair, options.exports)) {
        cached = cached && fs::is_regular_file(fs::path(options.out_dir) / file, ec);
      }
    }
    if (cached) {
      ++stats.cached;
      const std::string label = method.id + "/" + sequence_id;
      progress.Begin(label);
      progress.Finish(label, static_cast<double>(pair.num_frames), true);
      continue;
    }
    auto it = std::find_if(to_evaluate.begin(), to_evaluate.end(),
                           [&](const auto& item) { return item.first == pair.sequence; });
    if (it == to_evaluate.end()) {
      to_evaluate.emplace_back(pair.sequence, std::vector<size_t>{});
      it = std::prev(to_evaluate.end());
    }
    it->second.push_back(index);
  }
  std::vector<std::pair<size_t, PairFailure>> failures;  // with their pair's index
  for (const auto& [sequence_index, pairs] : to_evaluate) {
    const std::string& sequence_id = plan.gt.sequences[sequence_index].definition.id;
    for (const std::vector<size_t>& group : SharedPassGroups(plan, pairs, options.exports)) {
      const auto label_of = [&](size_t index) {
        return plan.entries[plan.pairs[index].entry].method.id + "/" + sequence_id;
      };
      progress.Begin(group.size() == 1 ? label_of(group[0])
                                       : fmt::format("{} ({} entries)", sequence_id, group.size()));
      const auto start = std::chrono::steady_clock::now();
      std::vector<PairOutcome> outcomes =
          EvaluateSharedPass(plan, group, options.threads, options.exports, options.out_dir);
      std::vector<std::string> labels;
      std::vector<double> work;
      for (size_t j = 0; j < group.size(); ++j) {
        const PlannedPair& pair = plan.pairs[group[j]];
        const MethodInfo& method = plan.entries[pair.entry].method;
        // A pair whose inputs fail does not stop the others (protocol 6.8): it gets no record,
        // so the run cannot be assembled, and a fixed rerun evaluates only it.
        if (outcomes[j].result) {
          CacheRecord record;
          record.key = pair.key;
          record.entry_id = method.id;
          record.sequence_id = sequence_id;
          record.result = std::move(*outcomes[j].result);
          WriteCacheRecord(CacheFilePath(options.out_dir, method.id, sequence_id), record,
                           plan.region_names);
          ++stats.computed;
        } else {
          failures.push_back(
              {group[j], {method.id, method.name, sequence_id, std::move(outcomes[j].problem)}});
        }
        labels.push_back(label_of(group[j]));
        work.push_back(static_cast<double>(pair.num_frames));
      }
      progress.FinishPass(
          labels, work,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  }
  std::sort(failures.begin(), failures.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [index, failure] : failures) stats.failures.push_back(std::move(failure));
  progress.Done();
  WriteFailures(options.out_dir, stats.failures);
  return stats;
}

std::string PairFailure::Line() const {
  return fmt::format("entry {} (method \"{}\"), sequence {}: {}", entry_id, method_name,
                     sequence_id, problem);
}

InputErrors PairFailuresError(const std::vector<PairFailure>& failures, size_t pairs,
                              const std::string& out_dir) {
  std::vector<std::string> lines;
  for (const PairFailure& failure : failures) lines.push_back(failure.Line());
  return InputErrors(
      fmt::format("{} of {} pairs failed (listed in {}); the other pairs are evaluated and "
                  "cached, no results were written: fix the inputs and run again",
                  failures.size(), pairs, FailuresPath(out_dir)),
      std::move(lines));
}

std::vector<EntryResult> AssembleResults(const std::vector<std::string>& out_dirs) {
  if (out_dirs.empty()) throw UsageError("no output folders to assemble");
  std::string manifest_text;
  ordered_json manifest;
  for (const std::string& dir : out_dirs) {
    const std::string path = ManifestPath(dir);
    if (!fs::is_regular_file(path)) {
      throw InputError(fmt::format("{}: no run manifest (not an ssme_eval output folder?)", path));
    }
    ordered_json json = ReadJsonFile(path, kMaxOutputJsonBytes);
    if (!json.is_object() || json.value("schema", "") != kManifestSchema) {
      throw InputError(fmt::format("{}: not an {} file", path, kManifestSchema));
    }
    const std::string text = json.dump();
    if (manifest_text.empty()) {
      manifest_text = text;
      manifest = std::move(json);
    } else if (text != manifest_text) {
      throw InputError(fmt::format(
          "{}: the run differs from {} (other options, inputs or tool version); shards of one run "
          "must be started with the same arguments on the same files",
          path, ManifestPath(out_dirs.front())));
    }
  }
  const std::string where = ManifestPath(out_dirs.front());
  try {
    const std::string benchmark = manifest.at("benchmark").get<std::string>();
    const EvalConfig config = ConfigFromJson(manifest.at("config"), where + ": config");
    const std::vector<std::string> regions = manifest.at("regions").get<std::vector<std::string>>();
    const std::vector<std::string> sequences =
        manifest.at("sequences").get<std::vector<std::string>>();
    std::map<std::pair<std::string, std::string>, std::string> keys;
    for (const ordered_json& pair : manifest.at("pairs")) {
      keys[{pair.at("entry").get<std::string>(), pair.at("sequence").get<std::string>()}] =
          pair.at("key").get<std::string>();
    }
    std::vector<EntryResult> results;
    std::vector<std::string> missing;
    for (const ordered_json& entry_json : manifest.at("entries")) {
      EntryResult entry;
      entry.benchmark = benchmark;
      entry.method = MethodFromJson(entry_json, where + ": entries");
      entry.config = config;
      entry.region_names = regions;
      for (const std::string& sequence_id : sequences) {
        const std::string& key = keys.at({entry.method.id, sequence_id});
        std::optional<SequenceResult> found;
        for (const std::string& dir : out_dirs) {
          std::optional<CacheRecord> record =
              ReadCacheRecord(CacheFilePath(dir, entry.method.id, sequence_id));
          if (record && record->key == key && record->entry_id == entry.method.id &&
              record->sequence_id == sequence_id) {
            found = std::move(record->result);
            break;
          }
        }
        if (found) {
          entry.sequences.push_back(std::move(*found));
        } else {
          missing.push_back(entry.method.id + "/" + sequence_id);
        }
      }
      if (missing.empty()) {
        entry.summary = AggregateSequences(entry.sequences, regions, config.num_windows);
      }
      results.push_back(std::move(entry));
    }
    if (!missing.empty()) {
      throw InputError(fmt::format("{} (entry, sequence) pairs have no result in {}: {}",
                                   missing.size(), JoinNames(out_dirs, 10),
                                   JoinNames(missing, 20)));
    }
    return results;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: malformed manifest: {}", where, e.what()));
  }
}

}  // namespace ssme
