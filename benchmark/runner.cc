#include "benchmark/runner.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "benchmark/aggregate.h"
#include "benchmark/atomic_write.h"
#include "benchmark/cache.h"
#include "benchmark/progress.h"
#include "benchmark/result_json.h"
#include "core/error.h"
#include "metrics/chamfer.h"
#include "metrics/error_map.h"
#include "metrics/ssme.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestSchema = "ssme-manifest/1";

std::string ManifestPath(const std::string& out_dir) {
  return (fs::path(out_dir) / "cache" / "manifest.json").string();
}

// Ids become file names (results/<id>.json, cache/<entry>/<sequence>.json).
void CheckFileName(const std::string& id, const std::string& what) {
  const bool bad = id.empty() || id[0] == '.' || std::any_of(id.begin(), id.end(), [](char c) {
                     return c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20;
                   });
  if (bad) {
    throw InputError(
        fmt::format("{} \"{}\" cannot be used as a file name (no '/', '\\', control "
                    "characters or leading '.')",
                    what, id));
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

ordered_json ManifestJson(const RunPlan& plan) {
  ordered_json json = ordered_json::object();
  json["schema"] = kManifestSchema;
  json["benchmark"] = plan.gt.spec.name;
  json["config"] = ConfigToJson(plan.config);
  json["regions"] = plan.region_names;
  ordered_json sequences = ordered_json::array();
  for (const GtSequence& sequence : plan.gt.sequences) sequences.push_back(sequence.spec.id);
  json["sequences"] = std::move(sequences);
  ordered_json entries = ordered_json::array();
  for (const MethodInfo& method : plan.methods) entries.push_back(MethodToJson(method));
  json["entries"] = std::move(entries);
  ordered_json pairs = ordered_json::array();
  for (const PlannedPair& pair : plan.pairs) {
    ordered_json p = ordered_json::object();
    p["entry"] = plan.methods[pair.entry].id;
    p["sequence"] = plan.gt.sequences[pair.sequence].spec.id;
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

std::vector<std::string> FindMethodFolders(const std::string& pred_dir,
                                           std::vector<std::string>* ignored) {
  std::error_code ec;
  if (!fs::is_directory(pred_dir, ec)) {
    throw InputError(fmt::format("{}: prediction folder does not exist", pred_dir));
  }
  if (fs::is_regular_file(fs::path(pred_dir) / "method.json", ec)) return {pred_dir};
  std::vector<std::string> folders;
  for (const fs::directory_entry& item : fs::directory_iterator(pred_dir, ec)) {
    if (!item.is_directory(ec)) continue;
    if (fs::is_regular_file(item.path() / "method.json", ec)) {
      folders.push_back(item.path().string());
    } else if (ignored != nullptr) {
      ignored->push_back(item.path().filename().string());
    }
  }
  std::sort(folders.begin(), folders.end());
  if (ignored != nullptr) std::sort(ignored->begin(), ignored->end());
  if (folders.empty()) {
    throw InputError(fmt::format(
        "{}: no method.json here and no subfolder with one (SPEC 5: <pred>/<method>/method.json)",
        pred_dir));
  }
  return folders;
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
  plan.region_names = plan.gt.topology.region_names;
  for (const GtSequence& sequence : plan.gt.sequences) {
    CheckFileName(sequence.spec.id, "sequence id");
  }
  {
    std::set<std::string> ids;
    for (const GtSequence& sequence : plan.gt.sequences) {
      if (!ids.insert(sequence.spec.id).second) {
        throw InputError(fmt::format("{}/benchmark.json: sequence id \"{}\" appears twice",
                                     options.gt_dir, sequence.spec.id));
      }
    }
  }

  // A method may come as two folders of one name, one per category (the paper's Table 2 shows
  // "Ours" in both blocks); two entries of one name in one category would be ambiguous rows. A
  // smoothed entry has a row of its own where needed (BuildTableLayout), so it is told apart.
  std::map<std::tuple<std::string, std::string, bool>, std::string> folder_of_name;
  std::map<std::string, size_t> entry_of_id;
  for (const std::string& folder : FindMethodFolders(options.pred_dir, &plan.ignored_folders)) {
    std::vector<MethodEntry> entries = LoadMethod(folder);
    if (entries.empty()) continue;
    for (const MethodEntry& entry : entries) {
      const std::string& name = entry.spec.name;
      const bool smoothed = entry.temporal_sigma > 0;
      auto [it, inserted] =
          folder_of_name.emplace(std::make_tuple(name, entry.spec.category, smoothed), folder);
      if (!inserted) {
        throw InputError(fmt::format(
            "{}/method.json and {}/method.json both have the name \"{}\" in category \"{}\"{}; "
            "a method name identifies one leaderboard row per category and must be unique there",
            it->second, folder, name, entry.spec.category,
            smoothed ? " (temporal_sigma entries)" : ""));
      }
    }
    for (MethodEntry& entry : entries) {
      CheckFileName(entry.id, "method entry id");
      if (entry_of_id.count(entry.id)) {
        throw InputError(fmt::format("{}: entry id \"{}\" is also produced by another folder",
                                     folder, entry.id));
      }
      entry_of_id[entry.id] = 0;
      plan.entries.push_back(std::move(entry));
    }
  }
  std::sort(plan.entries.begin(), plan.entries.end(),
            [](const MethodEntry& a, const MethodEntry& b) { return a.id < b.id; });
  for (const MethodEntry& entry : plan.entries) {
    MethodInfo info;
    info.name = entry.spec.name;
    info.category = entry.spec.category;
    info.adapter = entry.spec.adapter;
    info.folder = entry.folder;
    info.id = entry.id;
    info.temporal_sigma = entry.temporal_sigma;
    plan.methods.push_back(info);
  }

  std::vector<size_t> sequence_order(plan.gt.sequences.size());
  for (size_t s = 0; s < sequence_order.size(); ++s) sequence_order[s] = s;
  std::sort(sequence_order.begin(), sequence_order.end(), [&](size_t a, size_t b) {
    return plan.gt.sequences[a].spec.id < plan.gt.sequences[b].spec.id;
  });
  std::vector<std::string> strict_problems;
  for (size_t e = 0; e < plan.entries.size(); ++e) {
    for (size_t s : sequence_order) {
      PlannedPair pair;
      pair.entry = e;
      pair.sequence = s;
      const GtSequence& sequence = plan.gt.sequences[s];
      const PredictionSequence prediction =
          OpenPrediction(plan.entries[e], plan.gt, s, plan.config.strict);
      pair.num_frames = sequence.spec.frames.size();
      for (size_t t : prediction.missing_frames) {
        pair.missing_frames.push_back(sequence.spec.frames.at(t));
      }
      pair.unmatched_files = prediction.unmatched_files;
      pair.warnings = prediction.warnings;
      pair.key = ComputePairKey(plan.gt, s, plan.entries[e], plan.methods[e], plan.config);
      pair.in_shard =
          (plan.pairs.size() % options.shard_count) == static_cast<size_t>(options.shard_index);
      if (plan.config.strict && !pair.missing_frames.empty()) {
        strict_problems.push_back(fmt::format("{}/{}: {} missing frames ({})", plan.methods[e].id,
                                              sequence.spec.id, pair.missing_frames.size(),
                                              JoinNames(pair.missing_frames, 10)));
      }
      plan.pairs.push_back(std::move(pair));
    }
  }
  if (!strict_problems.empty()) {
    // One line (issue 8): scripts read the message as the last line of stderr.
    std::string message = "--strict: predicted frames are missing: ";
    for (size_t i = 0; i < strict_problems.size(); ++i) {
      message += (i ? "; " : "") + strict_problems[i];
    }
    throw InputError(message);
  }
  return plan;
}

void PrintPlan(const RunPlan& plan, std::ostream& out) {
  size_t total_frames = 0;
  for (const GtSequence& sequence : plan.gt.sequences) total_frames += sequence.spec.frames.size();
  std::set<std::string> folders;
  for (const MethodInfo& method : plan.methods) folders.insert(method.folder);
  out << fmt::format("Ground truth \"{}\": {} sequences, {} frames, image {}x{}, regions {}\n",
                     plan.gt.spec.name, plan.gt.sequences.size(), total_frames, plan.gt.spec.width,
                     plan.gt.spec.height, JoinNames(plan.region_names, 100));
  out << fmt::format("Predictions: {} methods, {} entries\n", folders.size(), plan.methods.size());
  if (!plan.ignored_folders.empty()) {
    out << fmt::format("  ignored (no method.json): {}\n", JoinNames(plan.ignored_folders, 20));
  }
  size_t missing_total = 0, unmatched_total = 0;
  for (size_t e = 0; e < plan.methods.size(); ++e) {
    const MethodInfo& method = plan.methods[e];
    out << fmt::format(
        "  {} \"{}\" [{}, adapter {}{}]\n", method.id, method.name, method.category, method.adapter,
        method.temporal_sigma > 0 ? fmt::format(", temporal sigma {} frames", method.temporal_sigma)
                                  : "");
    for (const PlannedPair& pair : plan.pairs) {
      if (pair.entry != e) continue;
      const std::string& id = plan.gt.sequences[pair.sequence].spec.id;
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
      beyond += static_cast<size_t>(frame) >= sequence.spec.frames.size() ? 1 : 0;
    }
    if (beyond > 0) {
      out << fmt::format(
          "warning: --heatmaps frame {} is beyond the last frame of {} of {} sequences: no error "
          "map there\n",
          frame, beyond, plan.gt.sequences.size());
    }
  }
  size_t in_shard = 0;
  for (const PlannedPair& pair : plan.pairs) in_shard += pair.in_shard ? 1 : 0;
  out << fmt::format(
      "{} (entry, sequence) pairs, {} in this run; {} missing frames, {} unmatched "
      "files in total\n",
      plan.pairs.size(), in_shard, missing_total, unmatched_total);
  out << std::flush;
}

SequenceResult EvaluatePair(const RunPlan& plan, const PlannedPair& pair, int threads) {
  const MethodEntry& entry = plan.entries.at(pair.entry);
  const MethodInfo& method = plan.methods.at(pair.entry);
  const GtSequence& sequence = plan.gt.sequences.at(pair.sequence);
  const EvalConfig& config = plan.config;
  const PredictionSequence prediction =
      OpenPrediction(entry, plan.gt, pair.sequence, plan.config.strict);
  const size_t num_frames = sequence.source->NumFrames();

  SsmeInput input;
  input.gt = sequence.source.get();
  input.pred = prediction.source.get();
  input.width = plan.gt.spec.width;
  input.height = plan.gt.spec.height;
  input.gt_vertex_regions = plan.gt.topology.VertexRegionMasks();
  for (const std::string& name : plan.region_names) {
    input.regions.push_back({name, entry.topology.HasRegion(name)});
  }
  SsmeOptions ssme_options;
  ssme_options.num_windows = config.num_windows;
  ssme_options.stride = config.stride;
  ssme_options.min_coverage = config.min_coverage;
  ssme_options.num_threads = threads;
  for (int frame : config.heatmap_frames) {
    if (static_cast<size_t>(frame) < num_frames) ssme_options.error_map_frames.push_back(frame);
  }
  const SsmeSequenceResult ssme = ComputeSsme(input, ssme_options);
  // A GT that no sample pixel sees in any frame (camera behind the mesh or looking away) leaves
  // nothing to measure: invalid input (issue 8, docs/reliability.md), not a row of nulls.
  uint64_t gt_pixels = 0;
  for (const SsmeRegionResult& region : ssme.regions) gt_pixels += region.gt_pixels;
  if (gt_pixels == 0) {
    throw InputError(fmt::format(
        "{}: sequence \"{}\": the GT mesh covers no sample pixel of camera \"{}\" in any of its {} "
        "frames (camera behind the mesh or looking away? check {}/KRT)",
        (fs::path(plan.gt.dir) / "benchmark.json").string(), sequence.spec.id, sequence.spec.camera,
        num_frames, (fs::path(plan.gt.dir) / sequence.spec.subject).string()));
  }

  SequenceResult result;
  result.id = sequence.spec.id;
  result.num_frames = static_cast<int>(num_frames);
  for (size_t t : prediction.missing_frames) {
    result.missing_frames.push_back(sequence.spec.frames.at(t));
  }
  result.unmatched_files = prediction.unmatched_files;
  result.warnings = prediction.warnings;
  for (size_t r = 0; r < plan.region_names.size(); ++r) {
    const SsmeRegionResult& in = ssme.regions.at(r);
    RegionResult out;
    out.name = plan.region_names[r];
    out.ssme = in.ssme;
    out.ssme_reason = in.ssme ? "" : in.null_reason;
    out.ssme_h = in.ssme_h;
    out.ssme_h.resize(config.num_windows);
    out.windows_used = in.windows_used;
    out.counts_per_h = in.frames_per_h;
    out.counts_per_h.resize(config.num_windows, 0);
    out.coverage = in.coverage;
    result.regions.push_back(std::move(out));
  }

  // CD frames: t = 0, k, 2k, ... (SPEC 3); none present means no CD rather than an error.
  bool any_cd_frame = false;
  if (config.cd_every > 0) {
    for (size_t t = 0; t < num_frames; t += config.cd_every) {
      if (prediction.source->HasFrame(t)) {
        any_cd_frame = true;
        break;
      }
    }
  }
  if (any_cd_frame) {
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
      RegionResult& out = result.regions[r];
      if (in.cd) {
        out.cd = CdValues{in.cd->mean, in.cd->median, in.cd->std, in.cd->count};
      } else {
        out.cd_reason = in.null_reason;
      }
    }
    for (const CdFrameResult& frame : cd.frames) {
      CdFrameRecord record;
      record.frame = sequence.spec.frames.at(frame.frame);
      record.scale = frame.gt_from_pred.scale;
      record.rotation = frame.gt_from_pred.rotation;
      record.translation = frame.gt_from_pred.translation;
      record.iterations = frame.iterations;
      record.converged = frame.converged;
      record.final_msd = frame.final_msd;
      result.cd_frames.push_back(record);
    }
  } else {
    const std::string reason = config.cd_every == 0
                                   ? "CD not evaluated (--cd-every 0)"
                                   : "no evaluated frame (every predicted frame is missing)";
    for (RegionResult& region : result.regions) region.cd_reason = reason;
  }

  for (const ErrorMap& map : ssme.error_maps) {
    ErrorMapImage image;
    image.frame_index = map.frame;
    image.frame = sequence.spec.frames.at(map.frame);
    // One fixed scale makes the maps of different methods comparable (the paper's Fig. 5);
    // without it each map spans its own range.
    const double vmax = config.heatmap_max > 0 ? config.heatmap_max : OwnErrorMapScale(map);
    image.valid_pixels = std::count_if(map.windows.begin(), map.windows.end(),
                                       [](int windows) { return windows > 0; });
    const std::vector<uint8_t> png = EncodeErrorMapPng(map, vmax);
    image.png.assign(png.begin(), png.end());
    image.vmax = vmax;
    image.file = fmt::format("error_maps/{}/{}_{}.png", method.id, sequence.spec.id, image.frame);
    result.error_maps.push_back(std::move(image));
  }
  return result;
}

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
  for (const PlannedPair& pair : plan.pairs) {
    if (!pair.in_shard) continue;
    const MethodInfo& method = plan.methods[pair.entry];
    const std::string& sequence_id = plan.gt.sequences[pair.sequence].spec.id;
    const std::string label = method.id + "/" + sequence_id;
    const std::string path = CacheFilePath(options.out_dir, method.id, sequence_id);
    progress.Begin(label);
    bool cached = false;
    try {
      const std::optional<CacheRecord> record = ReadCacheRecord(path);
      cached = record && record->key == pair.key && record->entry_id == method.id &&
               record->sequence_id == sequence_id;
    } catch (const InputError& e) {
      if (!options.quiet)
        progress_stream << "\nignoring a damaged cache record: " << e.what() << "\n";
    }
    if (!cached) {
      CacheRecord record;
      record.key = pair.key;
      record.entry_id = method.id;
      record.sequence_id = sequence_id;
      record.result = EvaluatePair(plan, pair, options.threads);
      WriteCacheRecord(path, record, plan.region_names);
      ++stats.computed;
    } else {
      ++stats.cached;
    }
    progress.Finish(label, static_cast<double>(pair.num_frames), cached);
  }
  progress.Done();
  return stats;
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
    ordered_json json;
    try {
      json = ordered_json::parse(ReadWholeFile(path));
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(fmt::format("{}: not valid JSON: {}", path, e.what()));
    }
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
