#pragma once

// The per-(entry, sequence) result cache that makes reruns resume and shards mergeable
//: <out>/cache/<entry id>/<sequence id>.json, schema "ssme-cache/1":
//   {"schema", "key", "entry", "sequence", "result": <SequenceToJson, error maps embedded>}
// A record is reused only when its key equals the key of the current run. The key is a 64-bit
// FNV-1a hash of: the tool version, every option that changes a number (EvalConfig), the entry
// (method info), whether the GT head pose is applied (protocol 5.5), and the relative path, size
// and modification time of every input file of the pair (benchmark.json, the GT topology, KRT,
// frame_list.txt, the sequence's GT meshes and applied head-pose files; method.json, the method
// topology, every file under <method>/<sequence id>/). Absolute paths are not part of it, so the
// same tree under another mount point hits the same cache; copying files with new modification
// times misses it (and recomputes, which is always safe).

#include <optional>
#include <string>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/results.h"

namespace ssme {

struct CacheRecord {
  std::string key;
  std::string entry_id;
  std::string sequence_id;
  SequenceResult result;
};

std::string CacheFilePath(const std::string& out_dir, const std::string& entry_id,
                          const std::string& sequence_id);

// 16 lowercase hex digits.
std::string ComputePairKey(const GtDataset& gt, size_t sequence_index, const MethodEntry& entry,
                           const EvalConfig& config);

// FNV-1a 64 of `text`, as 16 lowercase hex digits.
std::string HashHex(const std::string& text);

// Atomic (io/file_io.h).
void WriteCacheRecord(const std::string& path, const CacheRecord& record,
                      const std::vector<std::string>& region_names);

// std::nullopt when the file does not exist. Throws InputError naming the file when it exists but
// is not a valid record (a run can treat that as a miss; merge reports it).
std::optional<CacheRecord> ReadCacheRecord(const std::string& path);

}  // namespace ssme
