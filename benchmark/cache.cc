#include "benchmark/cache.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "benchmark/result_codec.h"
#include "core/error.h"
#include "io/dataset_json.h"
#include "io/file_io.h"
#include "regions/shipped.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

// "<label>|<size>|<mtime ns>" or "<label>|absent".
std::string FileStamp(const fs::path& path, const std::string& label) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) return label + "|absent";
  if (fs::is_directory(status)) return label + "|dir";
  const auto size = fs::file_size(path, ec);
  const auto mtime = fs::last_write_time(path, ec);
  return fmt::format(
      "{}|{}|{}", label, size,
      std::chrono::duration_cast<std::chrono::nanoseconds>(mtime.time_since_epoch()).count());
}

// Stamps of every regular file under `dir`, sorted by relative path.
std::vector<std::string> TreeStamps(const fs::path& dir, const std::string& label) {
  std::vector<std::string> stamps;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {label + "|absent"};
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_regular_file(ec)) {
      stamps.push_back(
          FileStamp(it->path(), label + "/" + fs::relative(it->path(), dir).generic_string()));
    }
  }
  std::sort(stamps.begin(), stamps.end());
  return stamps;
}

std::string TopologyStamp(const std::string& reference, const std::string& base_dir,
                          const std::string& label) {
  try {
    return FileStamp(ResolveTopologyPath(reference, base_dir, label), label + ":" + reference);
  } catch (const InputError&) {
    return label + ":" + reference + "|unresolved";
  }
}

}  // namespace

std::string CacheFilePath(const std::string& out_dir, const std::string& entry_id,
                          const std::string& sequence_id) {
  return (fs::path(out_dir) / "cache" / entry_id / (sequence_id + ".json")).string();
}

std::string HashHex(const std::string& text) {
  uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return fmt::format("{:016x}", hash);
}

std::string ComputePairKey(const GtDataset& gt, size_t sequence_index, const MethodEntry& entry,
                           const EvalConfig& config) {
  const GtSequence& sequence = gt.sequences.at(sequence_index);
  const fs::path gt_dir(gt.dir);
  std::vector<std::string> parts;
  parts.push_back("ssme-cache/1");
  parts.push_back(ToolVersion());
  // Without --sequences: it chooses which pairs run, not what a pair computes, so a selection
  // reuses the records of a full run.
  EvalConfig pair_config = config;
  pair_config.sequence_filter.clear();
  parts.push_back(DumpJson(ConfigToJson(pair_config), -1));
  parts.push_back(DumpJson(MethodToJson(entry.method), -1));
  parts.push_back(DumpJson(entry.definition.options, -1));
  parts.push_back(FileStamp(gt_dir / "benchmark.json", "gt/benchmark.json"));
  parts.push_back(TopologyStamp(gt.definition.topology, gt.dir, "gt/topology"));
  const std::string subject = sequence.definition.subject;
  parts.push_back(FileStamp(gt_dir / subject / "KRT", "gt/" + subject + "/KRT"));
  parts.push_back(FileStamp(gt_dir / subject / "frame_list.txt", "gt/" + subject + "/frame_list"));
  parts.push_back("gt/sequence:" + sequence.definition.id);
  for (const std::string& frame : sequence.definition.frames) parts.push_back("frame:" + frame);
  parts.push_back(sequence.head_pose_applied ? "gt/head_pose:applied" : "gt/head_pose:not applied");
  auto gt_stamp = [&](const std::string& path) {
    std::error_code ec;
    const fs::path relative = fs::relative(path, gt_dir, ec);
    return FileStamp(path, "gt/" + (ec ? path : relative.generic_string()));
  };
  for (const std::string& mesh : sequence.mesh_paths) parts.push_back(gt_stamp(mesh));
  for (const std::string& pose : sequence.head_pose_paths) parts.push_back(gt_stamp(pose));
  const fs::path method_dir(entry.dir);
  parts.push_back(FileStamp(method_dir / "method.json", "pred/method.json"));
  parts.push_back(TopologyStamp(entry.definition.topology, entry.dir, "pred/topology"));
  for (std::string& stamp :
       TreeStamps(method_dir / sequence.definition.id, "pred/" + sequence.definition.id)) {
    parts.push_back(std::move(stamp));
  }
  std::string canonical;
  for (const std::string& part : parts) {
    canonical += part;
    canonical += '\n';
  }
  return HashHex(canonical);
}

void WriteCacheRecord(const std::string& path, const CacheRecord& record,
                      const std::vector<std::string>& region_names) {
  ordered_json json = ordered_json::object();
  json["schema"] = "ssme-cache/1";
  json["key"] = record.key;
  json["entry"] = record.entry_id;
  json["sequence"] = record.sequence_id;
  json["result"] = SequenceToJson(record.result, region_names, true);
  WriteFileAtomic(path, DumpJson(json, -1));
}

std::optional<CacheRecord> ReadCacheRecord(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const ordered_json json = ReadJsonFile(path, kMaxOutputJsonBytes);
  if (!json.is_object() || json.value("schema", "") != "ssme-cache/1") {
    throw InputError(fmt::format("{}: not an ssme-cache/1 record", path));
  }
  CacheRecord record;
  for (const char* key : {"key", "entry", "sequence"}) {
    if (!json.contains(key) || !json[key].is_string()) {
      throw InputError(fmt::format("{}: missing string field \"{}\"", path, key));
    }
  }
  record.key = json["key"].get<std::string>();
  record.entry_id = json["entry"].get<std::string>();
  record.sequence_id = json["sequence"].get<std::string>();
  if (!json.contains("result")) throw InputError(fmt::format("{}: missing \"result\"", path));
  record.result = SequenceFromJson(json["result"], path + ": result");
  return record;
}

}  // namespace ssme
