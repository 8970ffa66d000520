#include "benchmark/cache.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "benchmark/atomic_write.h"
#include "benchmark/result_json.h"
#include "core/error.h"
#include "io/dataset_json.h"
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
                           const MethodInfo& method, const EvalConfig& config) {
  const GtSequence& sequence = gt.sequences.at(sequence_index);
  const fs::path gt_dir(gt.dir);
  std::vector<std::string> parts;
  parts.push_back("ssme-cache/1");
  parts.push_back(ToolVersion());
  parts.push_back(DumpJson(ConfigToJson(config), -1));
  parts.push_back(DumpJson(MethodToJson(method), -1));
  parts.push_back(DumpJson(entry.spec.options, -1));
  parts.push_back(FileStamp(gt_dir / "benchmark.json", "gt/benchmark.json"));
  parts.push_back(TopologyStamp(gt.spec.topology, gt.dir, "gt/topology"));
  const std::string subject = sequence.spec.subject;
  parts.push_back(FileStamp(gt_dir / subject / "KRT", "gt/" + subject + "/KRT"));
  parts.push_back(FileStamp(gt_dir / subject / "frame_list.txt", "gt/" + subject + "/frame_list"));
  parts.push_back("gt/sequence:" + sequence.spec.id);
  for (const std::string& frame : sequence.spec.frames) parts.push_back("frame:" + frame);
  for (const std::string& mesh : sequence.mesh_paths) {
    std::error_code ec;
    const fs::path relative = fs::relative(mesh, gt_dir, ec);
    parts.push_back(FileStamp(mesh, "gt/" + (ec ? mesh : relative.generic_string())));
  }
  const fs::path method_dir(entry.dir);
  parts.push_back(FileStamp(method_dir / "method.json", "pred/method.json"));
  parts.push_back(TopologyStamp(entry.spec.topology, entry.dir, "pred/topology"));
  for (std::string& stamp : TreeStamps(method_dir / sequence.spec.id, "pred/" + sequence.spec.id)) {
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
  const std::string text = ReadWholeFile(path);
  ordered_json json;
  try {
    json = ordered_json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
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
