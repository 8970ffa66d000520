#include "reports/outputs.h"

#include <filesystem>

#include "benchmark/atomic_write.h"
#include "benchmark/result_json.h"
#include "reports/html_report.h"
#include "reports/leaderboard.h"
#include "reports/results_json.h"
#include "reports/tables.h"

namespace ssme {

OutputFiles WriteOutputs(const std::string& out_dir, const std::vector<EntryResult>& results,
                         bool write_results) {
  namespace fs = std::filesystem;
  const fs::path out(out_dir);
  OutputFiles files;
  if (write_results) {
    for (const EntryResult& entry : results) {
      for (const SequenceResult& sequence : entry.sequences) {
        for (const ErrorMapImage& map : sequence.error_maps) {
          if (!map.png.empty()) WriteFileAtomic((out / map.file).string(), map.png);
        }
      }
      const std::string path = (out / "results" / (entry.method.id + ".json")).string();
      WriteFileAtomic(path, DumpJson(ResultsJson(entry), 1));
      files.results.push_back(path);
    }
  }
  const Leaderboard board = BuildLeaderboard(results);
  files.leaderboard = (out / "leaderboard.json").string();
  WriteFileAtomic(files.leaderboard, DumpJson(LeaderboardJson(board), 1));
  files.markdown = (out / "leaderboard.md").string();
  WriteFileAtomic(files.markdown, MarkdownTable(board));
  files.latex = (out / "leaderboard.tex").string();
  WriteFileAtomic(files.latex, LatexTable(board));
  files.html = (out / "report.html").string();
  WriteFileAtomic(files.html, HtmlReport(board));
  return files;
}

}  // namespace ssme
