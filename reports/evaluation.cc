#include "reports/evaluation.h"

#include <fmt/format.h>

#include "io/output_set.h"

namespace ssme {

EvaluationRun RunEvaluation(const RunOptions& options, const OutputOptions& output_options,
                            std::ostream& log) {
  // Before the first byte is written: one writer per output folder (protocol 6.7).
  std::string lock_warning;
  const OutputFolderLock lock(options.out_dir, &lock_warning);
  log << lock_warning;
  const RunPlan plan = PlanRun(options);
  if (!options.quiet) {
    PrintPlan(plan, log);
  } else {
    // A folder laid out like a method but without method.json is said even with --quiet.
    for (const std::string& warning : UnlistedMethodWarnings(plan)) log << warning << "\n";
  }
  EvaluationRun run;
  run.stats = EvaluatePairs(plan, options, log);
  if (!options.quiet) {
    log << fmt::format("{} pairs evaluated, {} taken from the cache\n", run.stats.computed,
                       run.stats.cached);
  }
  size_t pairs = 0;
  for (const PlannedPair& pair : plan.pairs) pairs += pair.in_shard ? 1 : 0;
  if (!run.stats.failures.empty()) {
    throw PairFailuresError(run.stats.failures, pairs, options.out_dir);
  }
  if (options.shard_count > 1) return run;
  run.results = AssembleResults({options.out_dir});
  run.files = WriteOutputs(options.out_dir, run.results, true, output_options);
  return run;
}

}  // namespace ssme
