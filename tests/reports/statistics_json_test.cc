// The statistics of protocol 8 in the files: results (spread and intervals beside each summary
// value, breakdowns, the sequences' segment and view), the leaderboard (the same per region and
// the comparison with the next rank), the comparison of `ssme_eval compare`, the --ci tables; and
// that every field written before stays where it was, with the same value.

#include "reports/statistics_json.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <regex>

#include "core/error.h"
#include "reports/html_report.h"
#include "reports/leaderboard.h"
#include "reports/results_file.h"
#include "reports/tables.h"
#include "sample_results.h"

using namespace ssme;
using test::MultiSequenceEntry;
using test::SampleEntry;

namespace {

std::vector<std::string> Keys(const ordered_json& object) {
  std::vector<std::string> keys;
  for (auto it = object.begin(); it != object.end(); ++it) keys.push_back(it.key());
  return keys;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

std::vector<EntryResult> ThreeEntries() {
  // A is better than B on every one of 8 sequences (p = 2/256); B (2.05) and C (2.1125) differ
  // by noise.
  return {MultiSequenceEntry("A", "a", "single-image", {1.0, 1.2, 0.9, 1.1, 1.3, 1.0, 0.95, 1.05}),
          MultiSequenceEntry("B", "b", "single-image", {2.0, 2.1, 1.8, 2.3, 2.2, 1.9, 2.0, 2.1}),
          MultiSequenceEntry("C", "c", "single-image", {2.3, 1.9, 2.0, 2.2, 2.4, 1.8, 2.1, 2.2})};
}

}  // namespace

TEST_CASE("Results files: spread and intervals after the summary fields, then breakdowns") {
  const EntryResult entry = MultiSequenceEntry("A", "a", "single-image", {1, 2, 3, 4});
  const ordered_json json = ResultsJson(entry);
  CHECK(Keys(json) == std::vector<std::string>{"schema", "benchmark", "method", "config", "regions",
                                               "summary", "statistics", "breakdowns", "sequences"});
  const ordered_json& face = json["summary"]["face"];
  CHECK(Keys(face) == std::vector<std::string>{"ssme", "ssme_h", "windows_used", "sequences_per_h",
                                               "coverage", "sequences_used", "cd", "ssme_spread",
                                               "ssme_ci", "cd_spread", "cd_ci"});
  CHECK(face["ssme"] == 2.5);
  CHECK(face["ssme_spread"]["sequences"] == 4);
  CHECK(face["ssme_spread"]["q1"] == 1.75);
  CHECK(face["ssme_spread"]["median"] == 2.5);
  CHECK(face["cd_spread"]["max"] == 2.0);
  REQUIRE(face["ssme_ci"].is_array());
  CHECK(face["ssme_ci"][0].get<double>() <= 2.5);
  CHECK(face["ssme_ci"][1].get<double>() >= 2.5);
  CHECK(json["statistics"]["seed"] == kStatisticsSeed);
  CHECK(json["statistics"]["bootstrap_resamples"] == 2000);
  CHECK(json["statistics"]["view_bin_degrees"] == 15);
  // Views -40, -20, 0, 20 degrees: four yaw bins of one sequence; pitches -15, 0, 15, -15.
  const ordered_json& yaw = json["breakdowns"]["yaw"];
  REQUIRE(yaw.size() == 4);
  CHECK(yaw[0]["bin"] == -3);
  CHECK(yaw[0]["from"] == -52.5);
  CHECK(yaw[0]["ssme"]["face"] == 1.0);
  CHECK(json["breakdowns"]["pitch"].size() == 3);
  CHECK(json["breakdowns"]["pitch"][0]["sequences"] == 2);
  const ordered_json& segments = json["breakdowns"]["segment"];
  REQUIRE(segments.size() == 2);
  CHECK(segments[0]["segment"] == "E000");
  CHECK(segments[0]["ssme"]["face"] == 2.0);  // the values 1 and 3
  // Sequences end with their segment and view.
  const ordered_json& sequence = json["sequences"][1];
  const std::vector<std::string> keys = Keys(sequence);
  CHECK(std::vector<std::string>(keys.end() - 2, keys.end()) ==
        std::vector<std::string>{"segment", "view"});
  CHECK(sequence["view"]["yaw"] == -20.0);

  // Round trip, and a file written before protocol 8 (no segment, no view) still reads.
  const EntryResult back = ParseResultsJson(ordered_json::parse(json.dump()), "x.json");
  CHECK(ResultsJson(back).dump() == json.dump());
  ordered_json old = json;
  for (ordered_json& s : old["sequences"]) {
    s.erase("segment");
    s.erase("view");
  }
  const EntryResult older = ParseResultsJson(old, "old.json");
  CHECK_FALSE(older.sequences[0].view);
  CHECK(older.sequences[0].view_reason == "not recorded (written before protocol 8.4)");
  const ordered_json again = ResultsJson(older);
  CHECK(again["breakdowns"]["yaw"].empty());
  CHECK(again["breakdowns"]["sequences_without_view"] == 4);
  CHECK(again["breakdowns"]["sequences_without_segment"] == 4);
  CHECK(again["sequences"][0]["view"].is_null());
  // The summary values themselves do not depend on views or segments.
  CHECK(again["summary"]["face"].dump() == json["summary"]["face"].dump());
}

TEST_CASE("Results files: nulls of protocol 8 have reasons") {
  const ordered_json json = ResultsJson(SampleEntry("A", "a", "single-image", 2.0, 1.0, false));
  const ordered_json& face = json["summary"]["face"];  // one sequence: no interval
  CHECK(face["ssme_spread"]["sequences"] == 1);
  CHECK(face["ssme_ci"].is_null());
  CHECK(face["ssme_ci_reason"].get<std::string>().find("only 1 sequence") != std::string::npos);
  const ordered_json& ears = json["summary"]["ears"];
  CHECK(ears["ssme_spread"].is_null());
  CHECK(ears["ssme_spread_reason"] == "no sequence has a value");
  CHECK(ears["cd_ci_reason"] == "no sequence has a value");
}

TEST_CASE("Leaderboard: statistics per region and the paired comparison with the next rank") {
  const std::vector<EntryResult> results = ThreeEntries();
  const Leaderboard board = BuildLeaderboard(results);
  const ordered_json json = LeaderboardJson(board);
  CHECK(Keys(json) == std::vector<std::string>{"schema", "benchmark", "rank_region", "regions",
                                               "config", "entries", "statistics"});
  const ordered_json& first = json["entries"][0];
  CHECK(Keys(first) ==
        std::vector<std::string>{"rank",           "id",        "method",         "category",
                                 "adapter",        "folder",    "temporal_sigma", "ssme",
                                 "ssme_reason",    "cd",        "cd_reason",      "coverage",
                                 "ssme_h",         "sequences", "ssme_sequences", "cd_sequences",
                                 "missing_frames", "results",   "ssme_spread",    "ssme_ci",
                                 "ssme_ci_reason", "cd_spread", "cd_ci",          "cd_ci_reason",
                                 "vs_next"});
  CHECK(first["id"] == "a");
  CHECK(first["ssme_spread"]["face"]["sequences"] == 8);
  CHECK(first["ssme_ci"]["eyes"].is_array());
  CHECK(first["ssme_ci_reason"].empty());
  const ordered_json& vs = first["vs_next"];
  CHECK(vs["id"] == "b");
  CHECK(vs["region"] == "face");
  CHECK(vs["pairs"] == 8);
  CHECK(vs["mean_difference"].get<double>() == Approx(1.0625 - 2.05));
  CHECK(vs["p_method"] == "exact");
  CHECK(vs["p_count"] == 2);
  CHECK(vs["p_total"] == 256);
  CHECK(vs["significant"] == true);
  CHECK(vs["ci"][1].get<double>() < 0);
  // The next pair, B against C, is noise; the last rank has no successor.
  CHECK(json["entries"][1]["vs_next"]["id"] == "c");
  CHECK(json["entries"][1]["vs_next"]["significant"] == false);
  CHECK(json["entries"][2]["vs_next"].is_null());
  // The same numbers as the comparison of the two results files.
  const PairedComparison direct = CompareEntriesOn(results[0], results[1], "face", false);
  CHECK(vs["p"] == direct.test.p);
  CHECK(vs["ci"][0] == direct.ci->lo);

  // Entries of different categories are not compared.
  std::vector<EntryResult> mixed = ThreeEntries();
  mixed[1].method.category = "sequence";
  const ordered_json mixed_json = LeaderboardJson(BuildLeaderboard(mixed));
  for (const ordered_json& entry : mixed_json["entries"]) {
    if (entry["id"] == "a") CHECK(entry["vs_next"]["id"] == "c");
    if (entry["id"] == "b") CHECK(entry["vs_next"].is_null());
  }
}

TEST_CASE("Tables: --ci prints the intervals; without it nothing changes") {
  const std::vector<EntryResult> results = ThreeEntries();
  const Leaderboard board = BuildLeaderboard(results);
  const std::string md = MarkdownTable(board), tex = LatexTable(board);
  CHECK(MarkdownTable(board, TableOptions{false}) == md);
  CHECK(LatexTable(board, TableOptions{false}) == tex);
  CHECK(md.find('[') == std::string::npos);
  CHECK(tex.find("scriptsize") == std::string::npos);

  const std::string md_ci = MarkdownTable(board, TableOptions{true});
  const std::string tex_ci = LatexTable(board, TableOptions{true});
  const RegionStatistics& face = board.rows[0].statistics.regions[0];
  CHECK(md_ci.find(fmt::format("**1.06** {} |", IntervalText(*face.ssme_ci))) != std::string::npos);
  CHECK(tex_ci.find(fmt::format("\\textbf{{1.06}} {{\\scriptsize {}}}",
                                IntervalText(*face.ssme_ci))) != std::string::npos);
  CHECK(md_ci.find("bootstrap percentile interval") != std::string::npos);
  CHECK(tex_ci.find("bootstrap percentile interval") != std::string::npos);
  // Removing the intervals and the note gives the table without --ci, byte for byte.
  const std::regex interval(R"( \[-?[0-9]+\.[0-9]{2}, -?[0-9]+\.[0-9]{2}\])");
  const std::regex tex_interval(R"( \{\\scriptsize \[-?[0-9]+\.[0-9]{2}, -?[0-9]+\.[0-9]{2}\]\})");
  std::string stripped = std::regex_replace(md_ci, interval, "");
  stripped = stripped.substr(0, stripped.rfind("\n\n") + 1);
  CHECK(stripped == md);
  std::string tex_stripped = std::regex_replace(tex_ci, tex_interval, "");
  tex_stripped = tex_stripped.substr(0, tex_stripped.rfind("\\par{"));
  CHECK(tex_stripped == tex);
  // Every non-null value got its interval: 3 rows x 10 columns.
  CHECK(Count(md_ci, "] |") == 30);
}

TEST_CASE("Comparison of two results: JSON and table") {
  const std::vector<EntryResult> results = ThreeEntries();
  EntryResult b = results[1];
  b.sequences.pop_back();  // B lacks seq7
  b.summary = AggregateSequences(b.sequences, b.region_names, 3);
  const EntryComparison comparison = CompareEntries(results[0], b);
  const ordered_json json = ComparisonJson(results[0], b, comparison, "x/a.json", "x/b.json");
  CHECK(json["schema"] == kComparisonSchema);
  CHECK(json["a"]["file"] == "x/a.json");
  CHECK(json["difference"] == "a - b");
  CHECK(json["sequences"]["common"] == 7);
  CHECK(json["sequences"]["only_a"] == ordered_json::array({"seq7"}));
  CHECK(Keys(json["regions"]) == results[0].region_names);
  const ordered_json& face = json["regions"]["face"]["ssme"];
  CHECK(face["pairs"] == 7);
  CHECK(face["p"] == 2.0 / 128);
  CHECK(face["p_count"] == 2);
  CHECK(face["significant"] == true);
  const std::string table = ComparisonTable(results[0], b, comparison);
  CHECK(table.find("7 common sequences (only in A: 1, only in B: 0)") != std::string::npos);
  CHECK(table.find("| face | SSME (px) | 7 | -0.979 |") != std::string::npos);
  CHECK(table.find("0.01562 (2/128, exact) | yes |") != std::string::npos);
  CHECK(table.find("smallest possible p") == std::string::npos);

  // Identical entries: difference 0, p = 1, and the few-pairs note below 6 pairs.
  EntryResult small = MultiSequenceEntry("S", "s", "single-image", {1, 2, 3});
  const EntryComparison same = CompareEntries(small, small);
  const ordered_json same_json = ComparisonJson(small, small, same, "s.json", "s.json");
  CHECK(same_json["regions"]["mouth"]["cd"]["mean_difference"] == 0.0);
  CHECK(same_json["regions"]["mouth"]["cd"]["ci"] == ordered_json::array({0.0, 0.0}));
  CHECK(same_json["regions"]["mouth"]["cd"]["p"] == 1.0);
  const std::string same_table = ComparisonTable(small, small, same);
  CHECK(same_table.find("smallest possible p is 2/2^3 = 0.25") != std::string::npos);
}

TEST_CASE("Report: intervals, marks on adjacent ranks, box plots and breakdowns") {
  std::vector<EntryResult> results = ThreeEntries();
  results[2].sequences[0].segment = "<b>E</b>";  // names from benchmark.json are escaped
  const std::string html = HtmlReport(BuildLeaderboard(results));
  // Every summary value of the leaderboard carries its interval: 3 entries x 10 columns.
  CHECK(Count(html, "<span class=\"ci\" title=\"95% bootstrap interval") == 30);
  // a-b is significant (no mark), b-c is not: one mark, in b's rank cell.
  CHECK(Count(html, "class=\"ns-mark\"") == 1);
  CHECK(html.find("2 <span class=\"ns-mark\"") != std::string::npos);
  CHECK(Count(html, "<td class=\"sig\"") == 1);
  CHECK(Count(html, "<td class=\"ns\"") == 1);
  CHECK(Count(html, "<svg class=\"box\"") == 2);
  CHECK(Count(html, "<g class=\"boxplot\"") == 2 * 3 * 5);
  CHECK(Count(html, "<line class=\"ci\"") == 2 * 3 * 5);
  CHECK(html.find("id=\"adjacent\"") != std::string::npos);
  CHECK(Count(html, "<svg class=\"breakdown\"") == 3);
  CHECK(Count(html, "<circle class=\"bin-point\"") == 3 * (8 + 3));  // 8 yaw + 3 pitch bins
  CHECK(html.find("<b>E</b>") == std::string::npos);
  CHECK(html.find("&lt;b&gt;E&lt;/b&gt;") != std::string::npos);
  // Eight sequences: no few-pairs warning.
  CHECK(html.find("cannot show a significant difference") == std::string::npos);

  // Without views (older results): a sentence instead of an empty chart.
  for (EntryResult& entry : results) {
    for (SequenceResult& sequence : entry.sequences) sequence.view.reset();
  }
  const std::string no_views = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(no_views, "class=\"breakdown-empty\"") == 2);
  CHECK(Count(no_views, "<svg class=\"breakdown\"") == 1);
}
