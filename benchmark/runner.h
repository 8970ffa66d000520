#pragma once

// The benchmark runner (issue 7): finds the method entries of --pred, matches them to the GT
// sequences, evaluates every (entry, sequence) pair with ComputeSsme (SPEC 2) and
// ComputeCdSequence (SPEC 3), caches each pair's result (benchmark/cache.h) and assembles the
// per-entry results with the SPEC 4 aggregate. Rendering (JSON files, tables, HTML) is reports/'s.
//
// Work split (issue 7.3): the pairs are sorted by (entry id, sequence id); shard i of N evaluates
// the pairs whose index k in that order has k mod N == i. Each run writes the plan of the whole run
// to <out>/cache/manifest.json ("ssme-manifest/1": benchmark, config, regions, entries, pairs with
// their cache keys), identical for every shard of one run. AssembleResults reads manifests and
// cache records from one or more output folders, so a single run and a merge of shards go through
// the same code and produce the same bytes.

#include <ostream>
#include <string>
#include <vector>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/results.h"

namespace ssme {

struct RunOptions {
  std::string gt_dir;
  std::string pred_dir;  // a folder of method folders, or one method folder (has method.json)
  std::string out_dir = "ssme_out";
  EvalConfig config;  // tool_version is filled in by PlanRun
  int threads = 0;    // 0: OpenMP default
  int shard_index = 0, shard_count = 1;
  bool quiet = false;
};

struct PlannedPair {
  size_t entry = 0;     // index into RunPlan::entries
  size_t sequence = 0;  // index into RunPlan::gt.sequences
  std::string key;      // cache key (ComputePairKey)
  size_t num_frames = 0;
  std::vector<std::string> missing_frames;
  std::vector<std::string> unmatched_files;
  std::vector<std::string> warnings;  // adapter sanity checks in "warn" mode
  bool in_shard = true;
};

struct RunPlan {
  GtDataset gt;
  std::vector<std::string> ignored_folders;  // subfolders of --pred without method.json
  std::vector<MethodEntry> entries;          // sorted by id
  std::vector<MethodInfo> methods;           // per entry
  std::vector<std::string> region_names;     // GT topology regions
  EvalConfig config;
  std::vector<PlannedPair> pairs;  // sorted by (entry id, sequence id)
};

// Method folders of --pred: the folder itself if it has method.json, else its subfolders that
// have one (sorted by name); subfolders without method.json go to `ignored`. InputError if none.
std::vector<std::string> FindMethodFolders(const std::string& pred_dir,
                                           std::vector<std::string>* ignored);

// Loads the GT and the methods, opens every pair's prediction to match frames, computes the cache
// keys and assigns shards. InputError for: two method folders with the same method.json name, two
// entries with the same id, a sequence id that cannot be a file name, missing frames with
// config.strict (listing them). UsageError for a bad shard or option value.
RunPlan PlanRun(const RunOptions& options);

// The report printed before the long work: N sequences, M methods / entries, per entry and
// sequence the frames matched, the missing frames and the unmatched prediction files.
void PrintPlan(const RunPlan& plan, std::ostream& out);

// Evaluates one pair (no cache).
SequenceResult EvaluatePair(const RunPlan& plan, const PlannedPair& pair, int threads);

struct EvaluateStats {
  size_t computed = 0, cached = 0;
};

// Writes the manifest, then evaluates the pairs of this shard that have no valid cache record and
// writes their records. Progress goes to `progress` (see benchmark/progress.h).
EvaluateStats EvaluatePairs(const RunPlan& plan, const RunOptions& options, std::ostream& progress);

// The results of every entry from the manifests and cache records of `out_dirs` (a single run:
// its own --out). InputError if the manifests differ (shards of different runs or options), or a
// pair has no record with the manifest's key in any folder (listing the missing pairs).
std::vector<EntryResult> AssembleResults(const std::vector<std::string>& out_dirs);

// "i/N" with 0 <= i < N; UsageError otherwise.
void ParseShard(const std::string& text, int* index, int* count);

}  // namespace ssme
