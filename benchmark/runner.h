#pragma once

// The benchmark runner: finds the method entries of --pred, matches them to the GT
// sequences, evaluates every (entry, sequence) pair with ComputeSsme (protocol 2) and
// ComputeCdSequence (protocol 3), caches each pair's result (benchmark/cache.h) and assembles the
// per-entry results with the protocol 4 aggregate. Rendering (JSON files, tables, HTML) is
// reports/'s.
//
// Work split (protocol 6.9): the pairs are sorted by (entry id, sequence id) and the sequences by
// id; shard i of N evaluates the pairs of the sequences whose rank k has k mod N == i, so that
// the entries of a sequence share its passes. Each run writes the plan of the whole run
// to <out>/cache/manifest.json ("ssme-manifest/1": benchmark, config, regions, entries, pairs with
// their cache keys), identical for every shard of one run. AssembleResults reads manifests and
// cache records from one or more output folders, so a single run and a merge of shards go through
// the same code and produce the same bytes.

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/results.h"
#include "core/error.h"

namespace ssme {

// Files written beside the results for the --heatmaps frames (docs/cli.md "Exports"), by the
// library's writers (io/error_export.h), into <out>/exports/<entry id>/:
//   <sequence>_<frame>.png | .tiff | _gt.flo + _pred.flo   the error map (protocol 2.11) as a
//       colour image on the run's scale, as 32-bit float values, and the GT and predicted flows
//       of window (t, t + flow_h); <sequence>_<frame>.json states scale, units and files;
//   <sequence>_<frame>_cd.ply   the GT mesh of frame t with each vertex's distance to the aligned
//       prediction (protocol 3.4), for the frames the prediction has.
// They change no number: neither the results, the manifest nor the cache key depend on them. A
// cached pair whose export files are not all there is evaluated again, so that they appear.
struct ExportOptions {
  bool png = false, tiff = false, flo = false;
  bool cd_ply = false;
  int flow_h = 1;  // 1..N_H
  bool Any() const { return png || tiff || flo || cd_ply; }
};

struct RunOptions {
  std::string gt_dir;
  std::string pred_dir;  // a folder of method folders, or one method folder (has method.json)
  std::string out_dir = "ssme_out";
  EvalConfig config;  // tool_version is filled in by PlanRun; sequence_filter by --sequences
  int threads = 0;    // 0: OpenMP default
  int shard_index = 0, shard_count = 1;
  bool quiet = false;
  std::vector<std::string> method_globs;  // --methods: method folder names (benchmark/selection.h)
  // Without it, a prediction folder that names no GT sequence and a sequence with no matched frame
  // are input errors (an evaluation of nothing would rank); with it, warnings in the plan.
  bool allow_missing = false;
  ExportOptions exports;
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
  GtDataset gt;                               // the sequences of --sequences only
  std::vector<std::string> ignored_folders;   // subfolders of --pred without method.json
  std::vector<std::string> unlisted_methods;  // of those, the ones laid out like a method
  // Before the work (PrintPlan): --windows beyond a sequence's length, and with --allow-missing the
  // folders that name no GT sequence and the sequences without any matched frame.
  std::vector<std::string> warnings;
  std::vector<MethodEntry> entries;       // sorted by method.id
  std::vector<std::string> region_names;  // GT topology regions
  EvalConfig config;
  std::vector<PlannedPair> pairs;  // sorted by (entry id, sequence id)
};

// Loads the GT (the --sequences selection) and the methods (--methods; the folders of
// benchmark/selection.h), opens every pair's prediction to match frames, computes the cache keys
// and assigns shards. InputError for: two method folders with the same method.json name, two
// entries with the same id, a sequence id that cannot be a file name, frame gaps or missing frames
// with config.strict (listing them), a prediction folder that cannot be read, and, unless
// allow_missing, a method's subfolder that names no GT sequence or an (entry, sequence) pair
// without any matched frame (each named, with the closest GT id or folder). UsageError for a bad
// shard or option value, or a --sequences / --methods pattern that matches nothing.
RunPlan PlanRun(const RunOptions& options);

// One line per ignored folder laid out like a method (RunPlan::unlisted_methods): the program
// prints them even with --quiet, since a method folder without method.json would otherwise vanish
// from the leaderboard unnoticed.
std::vector<std::string> UnlistedMethodWarnings(const RunPlan& plan);

// The report printed before the long work: N sequences (each with its frame count, whether the
// head pose was applied and its frame gaps, protocol 5.5, 5.6), M methods / entries, per entry and
// sequence the frames matched, the missing frames and the unmatched prediction files.
void PrintPlan(const RunPlan& plan, std::ostream& out);

// Evaluates one pair (no cache); with `exports`, also writes its export files into `out_dir`.
SequenceResult EvaluatePair(const RunPlan& plan, const PlannedPair& pair, int threads,
                            const ExportOptions& exports = {}, const std::string& out_dir = "");

// The export files of a pair (ExportOptions), relative to the output folder.
std::vector<std::string> ExportFiles(const RunPlan& plan, const PlannedPair& pair,
                                     const ExportOptions& exports);

// One pass per sequence (protocol 6.9): the entries of a sequence are evaluated together with
// ComputeSsmeShared, whose results are bit-identical to EvaluatePair's, in groups of at most
// kMaxSharedEntries entries whose estimated memory (SharedPassBytes) stays within
// kSharedPassBudget.
constexpr size_t kMaxSharedEntries = 16;
constexpr size_t kSharedPassBudget = size_t{512} << 20;

// What a pair adds to a shared pass: its prediction's ring of N_H + 1 frames of vertices and its
// error maps of the --heatmaps frames.
size_t SharedPassBytes(const RunPlan& plan, const PlannedPair& pair, const ExportOptions& exports);

// `pairs` (indices into plan.pairs, of one sequence) split, in order, into the groups of shared
// passes.
std::vector<std::vector<size_t>> SharedPassGroups(const RunPlan& plan,
                                                  const std::vector<size_t>& pairs,
                                                  const ExportOptions& exports);

// One pair's outcome: its result, or the message of the InputError its evaluation met.
struct PairOutcome {
  std::optional<SequenceResult> result;
  std::string problem;
};

// The pairs `group` (indices into plan.pairs, all of one sequence) in one shared pass, then each
// pair's CD, error maps and exports, as EvaluatePair. A prediction that cannot be opened fails its
// pair only; when the pass meets invalid input, each pair is evaluated alone, so that every
// failure carries its own pair's message (protocol 6.8).
std::vector<PairOutcome> EvaluateSharedPass(const RunPlan& plan, const std::vector<size_t>& group,
                                            int threads, const ExportOptions& exports = {},
                                            const std::string& out_dir = "");

// A pair whose evaluation met invalid input (a collapsed predicted frame, a mesh that does not
// parse): protocol 6.8.
struct PairFailure {
  std::string entry_id, method_name, sequence_id;
  std::string problem;       // the InputError's message, which names the file and frame
  std::string Line() const;  // "entry E (method "M"), sequence S: problem"
};

struct EvaluateStats {
  size_t computed = 0, cached = 0;
  std::vector<PairFailure> failures;  // in pair order
};

// <out>/failures.json.
std::string FailuresPath(const std::string& out_dir);

// The InputErrors a run with failed pairs ends in: one problem per failure and a summary naming
// FailuresPath. `pairs`: the pairs the run evaluated.
InputErrors PairFailuresError(const std::vector<PairFailure>& failures, size_t pairs,
                              const std::string& out_dir);

// Writes the manifest, then evaluates the pairs of this shard that have no valid cache record (or
// whose export files are missing) and writes their records and exports. A pair whose evaluation
// throws InputError is recorded in `failures` and the next pair evaluated; the failures are
// written to FailuresPath (which is removed when there are none). Progress goes to `progress`
// (see benchmark/progress.h).
EvaluateStats EvaluatePairs(const RunPlan& plan, const RunOptions& options, std::ostream& progress);

// The results of every entry from the manifests and cache records of `out_dirs` (a single run:
// its own --out). InputError if the manifests differ (shards of different runs or options), or a
// pair has no record with the manifest's key in any folder (listing the missing pairs).
std::vector<EntryResult> AssembleResults(const std::vector<std::string>& out_dirs);

// "i/N" with 0 <= i < N; UsageError otherwise.
void ParseShard(const std::string& text, int* index, int* count);

}  // namespace ssme
