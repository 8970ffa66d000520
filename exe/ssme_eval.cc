// ssme_eval: the benchmark's command line (protocol 6; docs/cli.md). Parses arguments, calls
// the evaluation run (reports/evaluation.h), the reports (reports/outputs.h) and, for `prepare`,
// the plan of a Multiface download (adapters/multiface_prepare.h), and maps exceptions to the exit
// codes of protocol 6: 0 success, 2 usage error, 3 invalid input data, 1 internal error.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "adapters/multiface_prepare.h"
#include "benchmark/check.h"
#include "benchmark/method_init.h"
#include "benchmark/runner.h"
#include "core/error.h"
#include "core/thread_policy.h"
#include "io/file_io.h"
#include "io/output_set.h"
#include "reports/evaluation.h"
#include "reports/outputs.h"
#include "reports/results_file.h"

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

// --export-maps png,tiff,flo.
void ParseExportMaps(const std::string& text, ExportOptions* exports) {
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item == "png") {
      exports->png = true;
    } else if (item == "tiff") {
      exports->tiff = true;
    } else if (item == "flo") {
      exports->flo = true;
    } else {
      throw UsageError(fmt::format(
          "--export-maps takes a comma-separated list of png, tiff, flo, not \"{}\"", text));
    }
  }
}

// The files written, then the numbers (reports/terminal_table.h), unless --quiet.
void PrintWritten(const OutputFiles& files, bool quiet) {
  if (quiet) return;
  for (const std::string& path : files.results) std::cerr << "wrote " << path << "\n";
  for (const std::string* path : {&files.leaderboard, &files.markdown, &files.latex, &files.html}) {
    std::cerr << "wrote " << *path << "\n";
  }
  std::cerr << "\n" << files.terminal_table << std::flush;
}

// Repeatable options taking one value each (--sequences A --sequences B).
template <typename App>
CLI::Option* AddGlobOption(App* app, const std::string& name, std::vector<std::string>* globs,
                           const std::string& help) {
  return app->add_option(name, *globs, help)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

// `ssme_eval check`: the report on stdout; problems make it an input error (exit 3).
int Check(const CheckOptions& options) {
  const TreeCheckReport report = CheckPredictionTree(options);
  PrintTreeCheck(report, std::cout);
  const size_t problems = report.NumProblems();
  if (problems > 0) {
    throw InputError(fmt::format("{}: {} problem{} (listed on stdout)", options.pred_dir, problems,
                                 problems == 1 ? "" : "s"));
  }
  return 0;
}

// `ssme_eval init`: method.json and the sequence folders.
int Init(const MethodInitOptions& options, bool quiet) {
  const MethodInitPlan plan = PlanMethodInit(options);
  WriteMethodInit(plan);
  if (!quiet) {
    PrintMethodInit(plan, std::cerr);
    const std::string parent =
        std::filesystem::path(options.method_dir).lexically_normal().parent_path().string();
    std::cerr << fmt::format("then: ssme_eval check --gt {} --pred {}\n", options.gt_dir,
                             parent.empty() ? "." : parent);
  }
  return 0;
}

struct CompareArgs {
  std::vector<std::string> inputs, a, b;
  std::string out, markdown;
};

// `ssme_eval compare`: two results files pair two entries (protocol 8.3); two runs (output
// folders or leaderboard.json files, or --a / --b sets of results files) compare entry by entry.
int Compare(const CompareArgs& args) {
  const bool sets = !args.a.empty() || !args.b.empty();
  if (sets && (args.a.empty() || args.b.empty() || !args.inputs.empty())) {
    throw UsageError("compare --a FILES... --b FILES... takes both sets and no other file");
  }
  if (!sets && args.inputs.size() != 2) {
    throw UsageError(
        "compare takes two results files (two entries), two output folders or leaderboard.json "
        "files (two runs), or --a FILES... --b FILES... (two runs as sets of results files)");
  }
  if (sets) {
    std::cout << CompareRunFiles(args.a, args.b, args.out, args.markdown);
    return 0;
  }
  const bool run_a = IsRunPath(args.inputs[0]), run_b = IsRunPath(args.inputs[1]);
  if (run_a != run_b) {
    throw UsageError(fmt::format(
        "compare: {} is {} and {} is {}; give two results files or two runs", args.inputs[0],
        run_a ? "a run" : "a results file", args.inputs[1], run_b ? "a run" : "a results file"));
  }
  if (run_a) {
    std::cout << CompareRunFiles({args.inputs[0]}, {args.inputs[1]}, args.out, args.markdown);
    return 0;
  }
  const std::string table = CompareResultsFiles(args.inputs[0], args.inputs[1], args.out);
  if (!args.markdown.empty()) WriteFileAtomic(args.markdown, table);
  std::cout << table;
  return 0;
}

struct PrepareArgs {
  MultifacePrepareOptions options;
  std::string out;
  bool force = false, dry_run = false, quiet = false;
};

// `ssme_eval prepare` (protocol 5.20): plan, print, write ROOT/benchmark.json.
int Prepare(const PrepareArgs& args) {
  namespace fs = std::filesystem;
  if (!args.out.empty()) {
    std::error_code ec;
    // A missing ROOT is the scan's input error; an --out other than ROOT a usage error.
    if (!fs::equivalent(args.out, args.options.root, ec) && fs::exists(args.options.root, ec)) {
      throw UsageError(fmt::format(
          "--out {} must be the Multiface root {}: benchmark.json names the subjects as folders "
          "beside it (protocol 5.20; docs/cli.md says what to do with a read-only download)",
          args.out, args.options.root));
    }
  }
  // Refused before the scan: a failure prints one line (protocol 6.4).
  const std::string target = (fs::path(args.options.root) / "benchmark.json").string();
  std::error_code ec;
  if (!args.dry_run && !args.force && fs::exists(target, ec)) {
    throw UsageError(fmt::format("{} exists; --force replaces it", target));
  }
  const MultifacePreparePlan plan = PlanMultifaceBenchmark(args.options);
  if (!args.quiet) PrintPreparePlan(plan, std::cerr);
  if (args.dry_run) {
    if (!args.quiet) std::cerr << "dry run: " << plan.benchmark_path << " not written\n";
    return 0;
  }
  WriteFileAtomic(plan.benchmark_path, BenchmarkJson(plan.definition).dump(1) + "\n");
  if (!args.quiet) {
    std::cerr << fmt::format(
        "wrote {} ({} sequences); evaluate with: ssme_eval --gt {} --pred DIR\n",
        plan.benchmark_path, plan.definition.sequences.size(), plan.root);
  }
  return 0;
}

int EvaluateFromCommandLine(int argc, char** argv) {
  CLI::App app{
      "ssme_eval: the FlowFace SSME benchmark (screen space motion error + NoW-style CD).\n"
      "  ssme_eval --gt DIR --pred DIR [options]        evaluate predictions\n"
      "  ssme_eval merge OUT_DIR... --out DIR           combine --shard outputs\n"
      "  ssme_eval leaderboard RESULTS.json... --out DIR   rebuild leaderboard and reports\n"
      "  ssme_eval prepare ROOT --topology NAME|PATH    write ROOT/benchmark.json for a Multiface "
      "download\n"
      "  ssme_eval compare A.json B.json [--out FILE]   paired comparison of two entries\n"
      "  ssme_eval compare RUN_A RUN_B [--out FILE]     two runs (output folders) entry by entry\n"
      "  ssme_eval check --gt DIR --pred DIR            validate predictions, every problem at "
      "once\n"
      "  ssme_eval init METHOD_DIR --gt DIR --adapter A --category C --topology T\n"
      "                                                 write method.json and sequence folders\n"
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
                 "i/N: evaluate only the sequences of rank k mod N == i (0-based; all their "
                 "entries) and write the cache; combine with `ssme_eval merge`")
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
  AddGlobOption(&app, "--sequences", &options.config.sequence_filter,
                "evaluate only the GT sequences whose id matches this glob (repeatable)");
  AddGlobOption(&app, "--methods", &options.method_globs,
                "evaluate only the method folders whose name matches this glob (repeatable)");
  app.add_flag("--allow-missing", options.allow_missing,
               "evaluate a sequence without any predicted frame, and go on past prediction "
               "folders that name no GT sequence (warnings instead of errors)");
  std::string export_maps;
  app.add_option("--export-maps", export_maps,
                 "png,tiff,flo: also write the --heatmaps frames' error maps as colour PNG, "
                 "float TIFF and the Middlebury .flo flows into <out>/exports/");
  app.add_flag("--export-cd-ply", options.exports.cd_ply,
               "write each --heatmaps frame's GT mesh with per-vertex CD as PLY into "
               "<out>/exports/");
  app.add_option("--export-flow-h", options.exports.flow_h,
                 "the window (t, t + H) of the exported .flo flows")
      ->capture_default_str();
  // Protocol 8.2: bootstrap intervals in the Markdown / LaTeX tables (JSON and report always).
  OutputOptions output_options;
  const char* ci_help = "print each table value with its 95% bootstrap interval";
  app.add_flag("--ci", output_options.table_intervals, ci_help);

  CLI::App* merge = app.add_subcommand("merge", "combine the outputs of --shard runs");
  std::vector<std::string> merge_dirs;
  std::string merge_out = "ssme_out";
  bool merge_quiet = false;
  merge->add_option("dirs", merge_dirs, "output folders of the shards")->required();
  merge->add_option("--out", merge_out, "output folder")->capture_default_str();
  merge->add_flag("--quiet", merge_quiet, "no summary on stderr");
  merge->add_flag("--ci", output_options.table_intervals, ci_help);

  CLI::App* leaderboard =
      app.add_subcommand("leaderboard", "rebuild leaderboard.json and the reports from results");
  std::vector<std::string> result_files;
  std::string leaderboard_out = "ssme_out";
  bool leaderboard_quiet = false;
  leaderboard->add_option("results", result_files, "results/<entry>.json files")->required();
  leaderboard->add_option("--out", leaderboard_out, "output folder")->capture_default_str();
  leaderboard->add_flag("--quiet", leaderboard_quiet, "no summary on stderr");
  leaderboard->add_flag("--ci", output_options.table_intervals, ci_help);

  CLI::App* compare = app.add_subcommand(
      "compare",
      "two results files: paired comparison of two entries on their common sequences; two runs "
      "(output folders): the changes entry by entry");
  CompareArgs compare_args;
  compare->add_option("inputs", compare_args.inputs,
                      "two results/<entry>.json (two entries), or two output folders or "
                      "leaderboard.json files (two runs)");
  compare->add_option("--a", compare_args.a, "run A as results files (with --b)");
  compare->add_option("--b", compare_args.b, "run B as results files (with --a)");
  compare->add_option("--out", compare_args.out, "write the comparison as JSON to this file");
  compare->add_option("--markdown", compare_args.markdown,
                      "write the comparison as Markdown to this file");

  CLI::App* check = app.add_subcommand(
      "check",
      "validate a prediction tree against the GT without evaluating: every problem at "
      "once (exit 3 if any)");
  CheckOptions check_options;
  check->add_option("--gt", check_options.gt_dir, "ground-truth folder")->required();
  check->add_option("--pred", check_options.pred_dir, "a folder of method folders, or one")
      ->required();
  AddGlobOption(check, "--sequences", &check_options.sequence_globs,
                "check only the GT sequences whose id matches this glob (repeatable)");
  AddGlobOption(check, "--methods", &check_options.method_globs,
                "check only the method folders whose name matches this glob (repeatable)");
  check
      ->add_option("--cd-alignment", check_options.cd_alignment,
                   "the CD alignment to check for (none: no keypoints7 needed)")
      ->check(CLI::IsMember({"similarity", "rigid", "none"}))
      ->capture_default_str();
  check->add_flag("--strict", check_options.strict, "sanity-check warnings are problems");
  check->add_flag("--allow-missing", check_options.allow_missing,
                  "missing frames, empty sequences and stray folders are warnings");

  CLI::App* init = app.add_subcommand(
      "init", "write METHOD_DIR/method.json and the sequence folders the adapter reads");
  MethodInitOptions init_options;
  bool init_quiet = false;
  init->add_option("method_dir", init_options.method_dir, "the method folder to create")
      ->required();
  init->add_option("--gt", init_options.gt_dir, "ground-truth folder (its sequence ids)")
      ->required();
  init->add_option("--adapter", init_options.adapter,
                   "perspective | screen | ortho_crop | mpt | hrn (docs/adapters.md)")
      ->required();
  init->add_option("--category", init_options.category, "single-image | sequence")->required();
  init->add_option("--topology", init_options.topology,
                   "a topology descriptor file, or a shipped name (protocol 5.14)")
      ->required();
  init->add_option("--name", init_options.name, "display name (default: the folder name)");
  AddGlobOption(init, "--option", &init_options.options,
                "KEY=VALUE adapter option, e.g. y_flip=H (repeatable)");
  AddGlobOption(init, "--sequences", &init_options.sequence_globs,
                "only the GT sequences whose id matches this glob (repeatable)");
  init->add_flag("--force", init_options.force, "replace an existing method.json");
  init->add_flag("--quiet", init_quiet, "nothing on stderr except errors");

  CLI::App* prepare = app.add_subcommand(
      "prepare",
      "write ROOT/benchmark.json for a Multiface download (m--*--GHS folders), read in place "
      "(protocol 5.20)");
  PrepareArgs prepare_args;
  prepare
      ->add_option("root", prepare_args.options.root,
                   "the download: the folder holding the m--*--GHS subject folders")
      ->required();
  prepare
      ->add_option("--topology", prepare_args.options.topology,
                   "GT topology descriptor: a file, or a shipped name (protocol 5.14)")
      ->required();
  CLI::Option* per_segment =
      prepare
          ->add_option("--cameras-per-segment", prepare_args.options.cameras_per_segment,
                       "K: per subject and segment, the K cameras of most diverse view direction "
                       "(farthest-point sampling from the most frontal one)")
          ->check(CLI::Range(1, 1000000))
          ->capture_default_str();
  prepare
      ->add_option("--sequences", prepare_args.options.sequences_file,
                   "instead of the rule: a text file of lines \"<subject> <segment> <camera>\"")
      ->excludes(per_segment);
  prepare->add_option("--name", prepare_args.options.name, "benchmark name")->capture_default_str();
  prepare->add_option("--out", prepare_args.out,
                      "where benchmark.json goes: must be ROOT (the default)");
  prepare->add_flag("--force", prepare_args.force, "replace an existing ROOT/benchmark.json");
  prepare->add_flag("--dry-run", prepare_args.dry_run, "print the plan, write nothing");
  prepare->add_flag("--quiet", prepare_args.quiet, "nothing on stderr except errors");
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (prepare->parsed()) return Prepare(prepare_args);
  if (merge->parsed()) {
    std::string lock_warning;
    const OutputFolderLock lock(merge_out, &lock_warning);
    std::cerr << lock_warning;
    const std::vector<EntryResult> results = AssembleResults(merge_dirs);
    PrintWritten(WriteOutputs(merge_out, results, true, output_options), merge_quiet);
    return 0;
  }
  if (leaderboard->parsed()) {
    std::string lock_warning;
    const OutputFolderLock lock(leaderboard_out, &lock_warning);
    std::cerr << lock_warning;
    std::vector<EntryResult> results;
    for (const std::string& path : result_files) results.push_back(ReadResultsFile(path));
    PrintWritten(WriteOutputs(leaderboard_out, results, false, output_options), leaderboard_quiet);
    return 0;
  }
  if (compare->parsed()) return Compare(compare_args);
  if (check->parsed()) return Check(check_options);
  if (init->parsed()) return Init(init_options, init_quiet);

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
  if (!export_maps.empty()) ParseExportMaps(export_maps, &options.exports);
  if (options.exports.Any() && options.config.heatmap_frames.empty()) {
    throw UsageError("--export-maps and --export-cd-ply export the --heatmaps frames: give them");
  }
  if (options.exports.flow_h < 1 || options.exports.flow_h > options.config.num_windows) {
    throw UsageError(fmt::format("--export-flow-h must be in 1..{} (--windows), not {}",
                                 options.config.num_windows, options.exports.flow_h));
  }

  const EvaluationRun run = RunEvaluation(options, output_options, std::cerr);
  if (options.shard_count > 1) {
    if (!options.quiet) {
      std::cerr << fmt::format(
          "shard {}/{} done; results are in {}/cache. Combine all shards with:\n  ssme_eval merge "
          "<shard out dirs...> --out DIR\n",
          options.shard_index, options.shard_count, options.out_dir);
    }
    return 0;
  }
  PrintWritten(run.files, options.quiet);
  return 0;
}

}  // namespace

int RunSsmeEval(int argc, char** argv) {
  UsePassiveOpenMpWaitPolicy(argv);
  try {
    return EvaluateFromCommandLine(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "ssme_eval: usage error: " << PrintableMessage(e.what()) << "\n";
    return 2;
  } catch (const InputErrors& e) {
    // One line per problem (protocol 6.8), then what the run did about them.
    for (const std::string& problem : e.problems()) {
      std::cerr << "ssme_eval: invalid input: " << PrintableMessage(problem) << "\n";
    }
    std::cerr << "ssme_eval: " << PrintableMessage(e.summary()) << "\n";
    return 3;
  } catch (const InputError& e) {
    std::cerr << "ssme_eval: invalid input: " << PrintableMessage(e.what()) << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "ssme_eval: internal error: " << PrintableMessage(e.what()) << "\n";
    return 1;
  } catch (...) {
    std::cerr << "ssme_eval: internal error (unknown exception)\n";
    return 1;
  }
}

}  // namespace ssme

int main(int argc, char** argv) { return ssme::RunSsmeEval(argc, argv); }
