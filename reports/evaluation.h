#pragma once

// One evaluation run, `ssme_eval --gt DIR --pred DIR` (protocol 6.1), as one function shared by the
// program and the Python package (docs/python.md), so both run the same steps on the same files:
//   the lock of --out (protocol 6.7); PlanRun; PrintPlan (unless quiet); EvaluatePairs (the shard's pairs, through the cache);
//   "N pairs evaluated, M taken from the cache" (unless quiet); InputErrors if a pair failed
//   (protocol 6.8: nothing is assembled or written then); then, for an unsharded run,
//   AssembleResults of --out and WriteOutputs (results files, error maps, leaderboard, tables,
//   report). A shard (shard_count > 1) stops after its cache records (merge them with
//   `ssme_eval merge`).

#include <ostream>
#include <vector>

#include "benchmark/runner.h"
#include "reports/outputs.h"

namespace ssme {

struct EvaluationRun {
  EvaluateStats stats;
  std::vector<EntryResult> results;  // empty for a shard
  OutputFiles files;                 // empty for a shard
};

// Plan, progress and summary go to `log`. Throws what PlanRun, EvaluatePairs, AssembleResults and
// WriteOutputs throw (UsageError for a bad option, InputError for bad data).
EvaluationRun RunEvaluation(const RunOptions& options, const OutputOptions& output_options,
                            std::ostream& log);

}  // namespace ssme
