// ssme_eval: the benchmark's command line (SPEC 6, issue 7; docs/cli.md). Parses arguments, calls
// the runner (benchmark/runner.h) and the reports (reports/outputs.h), and maps exceptions to the
// exit codes of SPEC 6: 0 success, 2 usage error, 3 invalid input data, 1 internal error.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <sstream>

#include "benchmark/runner.h"
#include "core/error.h"
#include "core/thread_policy.h"
#include "reports/outputs.h"
#include "reports/results_json.h"

namespace ssme {
namespace {

std::vector<int> ParseFrameList(const std::string& text) {
  std::vector<int> frames;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    size_t used = 0;
    int value = -1;
    try {
      value = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || value < 0) {
      throw UsageError(fmt::format(
          "--heatmaps takes comma-separated frame indices t >= 0 (e.g. 0,10,20), not \"{}\"",
          text));
    }
    frames.push_back(value);
  }
  return frames;
}

void PrintWritten(const OutputFiles& files, bool quiet) {
  if (quiet) return;
  for (const std::string& path : files.results) std::cerr << "wrote " << path << "\n";
  for (const std::string* path : {&files.leaderboard, &files.markdown, &files.latex, &files.html}) {
    std::cerr << "wrote " << *path << "\n";
  }
}

int Main(int argc, char** argv) {
  CLI::App app{
      "ssme_eval: the FlowFace SSME benchmark (screen space motion error + NoW-style CD).\n"
      "  ssme_eval --gt DIR --pred DIR [options]        evaluate predictions\n"
      "  ssme_eval merge OUT_DIR... --out DIR           combine --shard outputs\n"
      "  ssme_eval leaderboard RESULTS.json... --out DIR   rebuild leaderboard and reports\n"
      "Exit codes: 0 success, 2 usage error, 3 invalid input data, 1 internal error.",
      "ssme_eval"};
  app.set_version_flag("--version", ToolVersion());
  RunOptions options;
  std::string shard = "0/1", heatmaps;
  app.add_option("--gt", options.gt_dir, "ground-truth folder (benchmark.json, Multiface layout)");
  app.add_option("--pred", options.pred_dir,
                 "a folder of method folders, or one method folder (with method.json)");
  app.add_option("--out", options.out_dir, "output folder")->capture_default_str();
  app.add_option("--windows", options.config.num_windows, "N_H: frame horizons h = 1..N_H")
      ->capture_default_str();
  app.add_option("--stride", options.config.stride, "pixel stride of the SSME sample grid")
      ->capture_default_str();
  app.add_option("--min-coverage", options.config.min_coverage,
                 "regions covered less than this get SSME null")
      ->capture_default_str();
  app.add_option("--cd-alignment", options.config.cd_alignment, "similarity | rigid | none")
      ->capture_default_str();
  app.add_option("--cd-every", options.config.cd_every, "CD on every K-th frame (0: no CD)")
      ->capture_default_str();
  app.add_option("--threads", options.threads,
                 "threads (0: all cores); results do not depend on it")
      ->capture_default_str();
  app.add_option("--shard", shard,
                 "i/N: evaluate only pairs k with k mod N == i (0-based) and write the cache; "
                 "combine with `ssme_eval merge`")
      ->capture_default_str();
  app.add_flag("--strict", options.config.strict, "missing predicted frames are an error (exit 3)");
  app.add_option("--heatmaps", heatmaps,
                 "comma-separated frame indices t for error-map images (e.g. 0,50)");
  double heatmap_max = 0;
  CLI::Option* heatmap_max_option =
      app.add_option("--heatmap-max", heatmap_max,
                     "top of every error map's colour scale in pixels, so that the maps of "
                     "different methods compare (default: each map's largest value)");
  app.add_flag("--quiet", options.quiet, "no progress or summary on stderr");

  CLI::App* merge = app.add_subcommand("merge", "combine the outputs of --shard runs");
  std::vector<std::string> merge_dirs;
  std::string merge_out = "ssme_out";
  bool merge_quiet = false;
  merge->add_option("dirs", merge_dirs, "output folders of the shards")->required();
  merge->add_option("--out", merge_out, "output folder")->capture_default_str();
  merge->add_flag("--quiet", merge_quiet, "no summary on stderr");

  CLI::App* leaderboard =
      app.add_subcommand("leaderboard", "rebuild leaderboard.json and the reports from results");
  std::vector<std::string> result_files;
  std::string leaderboard_out = "ssme_out";
  bool leaderboard_quiet = false;
  leaderboard->add_option("results", result_files, "results/<entry>.json files")->required();
  leaderboard->add_option("--out", leaderboard_out, "output folder")->capture_default_str();
  leaderboard->add_flag("--quiet", leaderboard_quiet, "no summary on stderr");
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (merge->parsed()) {
    const std::vector<EntryResult> results = AssembleResults(merge_dirs);
    PrintWritten(WriteOutputs(merge_out, results, true), merge_quiet);
    return 0;
  }
  if (leaderboard->parsed()) {
    std::vector<EntryResult> results;
    for (const std::string& path : result_files) results.push_back(ReadResultsFile(path));
    PrintWritten(WriteOutputs(leaderboard_out, results, false), leaderboard_quiet);
    return 0;
  }

  if (options.gt_dir.empty()) throw UsageError("--gt DIR is required (see --help)");
  if (options.pred_dir.empty()) throw UsageError("--pred DIR is required (see --help)");
  ParseShard(shard, &options.shard_index, &options.shard_count);
  if (options.threads < 0) throw UsageError("--threads must be 0 (all cores) or more");
  if (!heatmaps.empty()) options.config.heatmap_frames = ParseFrameList(heatmaps);
  if (heatmap_max_option->count() > 0) {
    if (!(heatmap_max > 0) || !std::isfinite(heatmap_max)) {
      throw UsageError(
          fmt::format("--heatmap-max must be a finite number of pixels > 0, not {}", heatmap_max));
    }
    options.config.heatmap_max = heatmap_max;
  }

  const RunPlan plan = PlanRun(options);
  if (!options.quiet) PrintPlan(plan, std::cerr);
  const EvaluateStats stats = EvaluatePairs(plan, options, std::cerr);
  if (!options.quiet) {
    std::cerr << fmt::format("{} pairs evaluated, {} taken from the cache\n", stats.computed,
                             stats.cached);
  }
  if (options.shard_count > 1) {
    if (!options.quiet) {
      std::cerr << fmt::format(
          "shard {}/{} done; results are in {}/cache. Combine all shards with:\n  ssme_eval merge "
          "<shard out dirs...> --out DIR\n",
          options.shard_index, options.shard_count, options.out_dir);
    }
    return 0;
  }
  const std::vector<EntryResult> results = AssembleResults({options.out_dir});
  PrintWritten(WriteOutputs(options.out_dir, results, true), options.quiet);
  return 0;
}

}  // namespace
}  // namespace ssme

int main(int argc, char** argv) {
  ssme::UsePassiveOpenMpWaitPolicy(argv);
  try {
    return ssme::Main(argc, argv);
  } catch (const ssme::UsageError& e) {
    std::cerr << "ssme_eval: usage error: " << e.what() << "\n";
    return 2;
  } catch (const ssme::InputError& e) {
    std::cerr << "ssme_eval: invalid input: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "ssme_eval: internal error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "ssme_eval: internal error (unknown exception)\n";
    return 1;
  }
}
