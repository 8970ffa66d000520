#pragma once

// Everything a run (or merge, or leaderboard rebuild) writes into --out, published together as
// one output set (io/output_set.h, protocol 6.6) listed in output_set.json:
//   results/<entry id>.json     ssme-results/1 (only with write_results)
//   error_maps/<entry>/<sequence>_<frame>.png   (only with write_results)
//   leaderboard.json            ssme-leaderboard/1
//   leaderboard.md, leaderboard.tex   Table 2 style tables
//   report.html                 the self-contained HTML report
//   figures/table2.svg, figures/ssme_h_<region>.svg, figures/maps/<sequence>.svg   its figures
// and the comparison files of `ssme_eval compare` (CompareResultsFiles, CompareRunFiles).
// JSON files are dumped with 1-space indentation and a final newline; the same results give the
// same bytes. A run or merge replaces the whole previous set (results of entries it does not have
// are deleted); a leaderboard rebuild (write_results false) replaces the boards, report and
// figures, and keeps as members the results files it read from out_dir/results/.

#include <string>
#include <vector>

#include "benchmark/results.h"

namespace ssme {

struct OutputFiles {
  std::vector<std::string> results;
  std::string leaderboard, markdown, latex, html;
  std::vector<std::string> figures;  // the standalone SVG figures (reports/figures.h)
  std::string terminal_table;  // the leaderboard's numbers for the terminal (not a file)
};

struct OutputOptions {
  bool table_intervals = false;  // --ci: bootstrap intervals in leaderboard.md / .tex
};

// `ssme_eval compare`: the paired comparison of two results files (protocol 8.3). Returns the
// text table; writes the "ssme-comparison/1" JSON to `out_json` unless it is empty. InputError
// when the files cannot be read or compared (protocol 5.16).
std::string CompareResultsFiles(const std::string& file_a, const std::string& file_b,
                                const std::string& out_json);

// The results of a run: an output folder (the files its leaderboard.json lists, in leaderboard
// order; without one, every results/*.json by name) or a leaderboard.json (its folder). InputError
// when `path` is neither.
std::vector<EntryResult> ReadRun(const std::string& path);

// Whether `path` names a run for ReadRun (a folder, or a file of schema ssme-leaderboard/1)
// rather than a results file.
bool IsRunPath(const std::string& path);

// `ssme_eval compare` of two runs (reports/run_comparison.h): `a` and `b` are each one run path
// (ReadRun) or a list of results files. Returns the terminal table; writes the
// "ssme-run-comparison/1" JSON to `out_json` and the Markdown to `out_markdown` unless empty.
std::string CompareRunFiles(const std::vector<std::string>& a, const std::vector<std::string>& b,
                            const std::string& out_json, const std::string& out_markdown);

OutputFiles WriteOutputs(const std::string& out_dir, const std::vector<EntryResult>& results,
                         bool write_results, const OutputOptions& options = {});

}  // namespace ssme
