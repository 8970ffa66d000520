#include "reports/results_file.h"

#include <fmt/format.h>

#include <filesystem>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "io/output_set.h"
#include "reports/figures.h"
#include "reports/statistics_json.h"

namespace ssme {
namespace {

// An error map PNG read back to embed in the report: at most a 16384 x 16384 RGB image (protocol
// 6.5), which compresses far below this.
constexpr size_t kMaxErrorMapPngBytes = size_t{256} << 20;

}  // namespace

ordered_json ResultsJson(const EntryResult& result) {
  ordered_json json = ordered_json::object();
  json["schema"] = kResultsSchema;
  json["benchmark"] = result.benchmark;
  json["method"] = MethodToJson(result.method);
  json["config"] = ConfigToJson(result.config);
  json["regions"] = result.region_names;
  // Protocol 8: spread and intervals beside each summary value, then the breakdowns.
  const EntryStatistics statistics = ComputeEntryStatistics(result);
  ordered_json summary = ordered_json::object();
  for (size_t r = 0; r < result.summary.size(); ++r) {
    const RegionResult& region = result.summary[r];
    summary[region.name] = RegionToJson(region, true);
    if (r < statistics.regions.size()) {
      AppendRegionStatistics(statistics.regions[r], &summary[region.name]);
    }
  }
  json["summary"] = std::move(summary);
  json["statistics"] = StatisticsMethodJson();
  json["breakdowns"] = BreakdownsJson(statistics, result.region_names);
  ordered_json sequences = ordered_json::array();
  for (const SequenceResult& sequence : result.sequences) {
    sequences.push_back(SequenceToJson(sequence, result.region_names, false));
  }
  json["sequences"] = std::move(sequences);
  return json;
}

EntryResult ParseResultsJson(const ordered_json& json, const std::string& source) {
  if (!json.is_object()) throw InputError(fmt::format("{}: expected a JSON object", source));
  if (!json.contains("schema") || json["schema"] != kResultsSchema) {
    throw InputError(fmt::format("{}: \"schema\" must be \"{}\"", source, kResultsSchema));
  }
  EntryResult result;
  try {
    result.benchmark = json.at("benchmark").get<std::string>();
    result.region_names = json.at("regions").get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: benchmark / regions: {}", source, e.what()));
  }
  if (!json.contains("method") || !json.contains("config") || !json.contains("summary") ||
      !json.contains("sequences")) {
    throw InputError(
        fmt::format("{}: needs \"method\", \"config\", \"summary\" and \"sequences\"", source));
  }
  result.method = MethodFromJson(json["method"], source + ": method");
  result.config = ConfigFromJson(json["config"], source + ": config");
  const ordered_json& summary = json["summary"];
  for (const std::string& name : result.region_names) {
    if (!summary.is_object() || !summary.contains(name)) {
      throw InputError(fmt::format("{}: summary has no region \"{}\"", source, name));
    }
    result.summary.push_back(
        RegionFromJson(summary[name], name, true, fmt::format("{}: summary.{}", source, name)));
  }
  const ordered_json& sequences = json["sequences"];
  if (!sequences.is_array())
    throw InputError(fmt::format("{}: sequences must be an array", source));
  for (size_t s = 0; s < sequences.size(); ++s) {
    SequenceResult sequence =
        SequenceFromJson(sequences[s], fmt::format("{}: sequences[{}]", source, s));
    for (size_t r = 0; r < sequence.regions.size(); ++r) {
      if (r >= result.region_names.size() || sequence.regions[r].name != result.region_names[r]) {
        throw InputError(
            fmt::format("{}: sequences[{}] regions differ from \"regions\"", source, s));
      }
    }
    result.sequences.push_back(std::move(sequence));
  }
  return result;
}

EntryResult ReadResultsFile(const std::string& path) {
  CheckCurrentOutput(path);  // protocol 6.6: never a file of an earlier or unfinished run
  const ordered_json json = ReadJsonFile(path, kMaxOutputJsonBytes);
  EntryResult result = ParseResultsJson(json, path);
  result.source = path;
  const std::filesystem::path out_dir = std::filesystem::absolute(path).parent_path().parent_path();
  for (SequenceResult& sequence : result.sequences) {
    for (ErrorMapImage& map : sequence.error_maps) {
      // Only files inside the output folder: a results file from elsewhere must not make the
      // report embed arbitrary files.
      const std::filesystem::path file(map.file);
      bool inside = !file.is_absolute() && !map.file.empty();
      for (const auto& part : file) inside = inside && part != "..";
      if (!inside) {
        map.png.clear();
        continue;
      }
      try {
        map.png = ReadFileToString((out_dir / map.file).string(), kMaxErrorMapPngBytes);
      } catch (const InputError&) {
        map.png.clear();
      }
      // The GT render the run's report kept beside it (reports/figures.h), when there is one.
      const std::filesystem::path gt = out_dir / GtRenderFile(sequence.id, map.frame);
      if (UnsafeFileNameReason(sequence.id).empty() && UnsafeFileNameReason(map.frame).empty() &&
          std::filesystem::is_regular_file(gt)) {
        try {
          map.gt_png = ReadFileToString(gt.string(), kMaxErrorMapPngBytes);
          map.face_box = GtRenderFaceBox(map.gt_png);
        } catch (const InputError&) {
          map.gt_png.clear();
        }
      }
    }
  }
  return result;
}

}  // namespace ssme
