#pragma once

// Everything a run (or merge, or leaderboard rebuild) writes into --out, each file atomically
// (benchmark/atomic_write.h):
//   results/<entry id>.json     ssme-results/1 (only with write_results)
//   error_maps/<entry>/<sequence>_<frame>.png   (only with write_results)
//   leaderboard.json            ssme-leaderboard/1
//   leaderboard.md, leaderboard.tex   Table 2 style tables
//   report.html                 the self-contained HTML report
// JSON files are dumped with 1-space indentation and a final newline; the same results give the
// same bytes.

#include <string>
#include <vector>

#include "benchmark/results.h"

namespace ssme {

struct OutputFiles {
  std::vector<std::string> results;
  std::string leaderboard, markdown, latex, html;
};

OutputFiles WriteOutputs(const std::string& out_dir, const std::vector<EntryResult>& results,
                         bool write_results);

}  // namespace ssme
