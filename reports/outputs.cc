#include "reports/outputs.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <set>

#include "benchmark/result_codec.h"
#include "core/error.h"
#include "io/dataset_json.h"
#include "io/file_io.h"
#include "io/output_set.h"
#include "reports/html_report.h"
#include "reports/leaderboard.h"
#include "reports/results_file.h"
#include "reports/run_comparison.h"
#include "reports/statistics_json.h"
#include "reports/tables.h"
#include "reports/terminal_table.h"

namespace ssme {

std::string CompareResultsFiles(const std::string& file_a, const std::string& file_b,
                                const std::string& out_json) {
  const EntryResult a = ReadResultsFile(file_a);
  const EntryResult b = ReadResultsFile(file_b);
  CheckComparable(a, b);
  const EntryComparison comparison = CompareEntries(a, b);
  if (!out_json.empty()) {
    WriteFileAtomic(out_json, DumpJson(ComparisonJson(a, b, comparison, file_a, file_b), 1));
  }
  return ComparisonTable(a, b, comparison);
}

namespace {

std::optional<ordered_json> LeaderboardAt(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  ordered_json json;
  try {
    json = ordered_json::parse(ReadFileToString(path.string(), kMaxOutputJsonBytes));
  } catch (const nlohmann::json::parse_error&) {
    return std::nullopt;
  }
  if (!json.is_object() || json.value("schema", "") != kLeaderboardSchema) return std::nullopt;
  return json;
}

}  // namespace

bool IsRunPath(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) || LeaderboardAt(path).has_value();
}

std::vector<EntryResult> ReadRun(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool folder = fs::is_directory(path, ec);
  const fs::path dir = folder ? fs::path(path) : fs::path(path).parent_path();
  const fs::path board_path = folder ? dir / "leaderboard.json" : fs::path(path);
  std::vector<EntryResult> results;
  if (const std::optional<ordered_json> board = LeaderboardAt(board_path)) {
    CheckCurrentOutput(board_path.string());
    try {
      for (const ordered_json& entry : board->at("entries")) {
        results.push_back(ReadResultsFile((dir / entry.at("results").get<std::string>()).string()));
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(fmt::format("{}: malformed leaderboard: {}", board_path.string(), e.what()));
    }
    return results;
  }
  if (!folder) {
    throw InputError(
        fmt::format("{}: not a leaderboard.json (ssme-leaderboard/1) or an output "
                    "folder",
                    path));
  }
  std::vector<std::string> files;
  for (const auto& item : fs::directory_iterator(dir / "results", ec)) {
    if (item.path().extension() == ".json") files.push_back(item.path().string());
  }
  if (files.empty()) {
    throw InputError(
        fmt::format("{}: an ssme_eval output folder has leaderboard.json or "
                    "results/*.json; this one has neither",
                    path));
  }
  std::sort(files.begin(), files.end());
  for (const std::string& file : files) results.push_back(ReadResultsFile(file));
  return results;
}

std::string CompareRunFiles(const std::vector<std::string>& a, const std::vector<std::string>& b,
                            const std::string& out_json, const std::string& out_markdown) {
  auto read = [](const std::vector<std::string>& inputs) {
    if (inputs.size() == 1 && IsRunPath(inputs.front())) return ReadRun(inputs.front());
    std::vector<EntryResult> results;
    for (const std::string& file : inputs) results.push_back(ReadResultsFile(file));
    return results;
  };
  auto label = [](const std::vector<std::string>& inputs) {
    return inputs.size() == 1
               ? inputs.front()
               : fmt::format("{} and {} more results files", inputs.front(), inputs.size() - 1);
  };
  const std::vector<EntryResult> run_a = read(a), run_b = read(b);
  const RunComparison comparison = CompareRuns(run_a, run_b, label(a), label(b));
  if (!out_json.empty()) WriteFileAtomic(out_json, DumpJson(RunComparisonJson(comparison), 1));
  if (!out_markdown.empty()) WriteFileAtomic(out_markdown, RunComparisonMarkdown(comparison));
  return RunComparisonText(comparison);
}

namespace {

// The places of a set that WriteOutputs owns (io/output_set.h): a run or merge owns its results
// and error maps too; a leaderboard rebuild only the boards, the report and its figures.
std::vector<std::string> SweptPlaces(bool write_results) {
  std::vector<std::string> places = {"leaderboard.json", "leaderboard.md", "leaderboard.tex",
                                     "report.html", "figures/"};
  if (write_results) {
    places.push_back("results/");
    places.push_back("error_maps/");
  }
  return places;
}

}  // namespace

OutputFiles WriteOutputs(const std::string& out_dir, const std::vector<EntryResult>& results,
                         bool write_results, const OutputOptions& options) {
  namespace fs = std::filesystem;
  // A leaderboard rebuild into the folder its results came from keeps them (and their maps) as
  // members of the new set.
  std::set<std::string> kept_entries;
  if (!write_results) {
    std::error_code ec;
    for (const EntryResult& entry : results) {
      const fs::path file(entry.source);
      if (file.parent_path().filename() == "results" &&
          fs::equivalent(file.parent_path().parent_path(), out_dir, ec)) {
        kept_entries.insert(file.stem().string());
      }
    }
  }
  OutputSetWriter set(out_dir, SweptPlaces(write_results), [&](const std::string& path) {
    for (const std::string& id : kept_entries) {
      if (path == "results/" + id + ".json" || path.starts_with("error_maps/" + id + "/")) {
        return true;
      }
    }
    return false;
  });
  OutputFiles files;
  if (write_results) {
    for (const EntryResult& entry : results) {
      for (const SequenceResult& sequence : entry.sequences) {
        for (const ErrorMapImage& map : sequence.error_maps) {
          if (!map.png.empty()) set.Stage(map.file, map.png);
        }
      }
      files.results.push_back(
          set.Stage("results/" + entry.method.id + ".json", DumpJson(ResultsJson(entry), 1)));
    }
  }
  const Leaderboard board = BuildLeaderboard(results);
  files.leaderboard = set.Stage("leaderboard.json", DumpJson(LeaderboardJson(board), 1));
  const TableOptions table_options{options.table_intervals};
  files.markdown = set.Stage("leaderboard.md", MarkdownTable(board, table_options));
  files.latex = set.Stage("leaderboard.tex", LatexTable(board, table_options));
  const HtmlReportFiles report = BuildHtmlReport(board);
  for (const ReportFile& figure : report.figures) {
    files.figures.push_back(set.Stage(figure.path, figure.content));
  }
  files.html = set.Stage("report.html", report.html);
  set.Publish();
  files.terminal_table = TerminalTable(board);
  return files;
}

}  // namespace ssme
