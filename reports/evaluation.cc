#include "reports/evaluation.h"

#include <fmt/format.h>

namespace ssme {

EvaluationRun RunEvaluation(const RunOptions& options, const OutputOptions& output_options,
                            std::ostream& log) {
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
  if (options.shard_count > 1) return run;
  run.results = AssembleResults({options.out_dir});
  run.files = WriteOutputs(options.out_dir, run.results, true, output_options);
  return run;
}

}  // namespace ssme
