#include "reports/tables.h"

#include <catch2/catch.hpp>
#include <map>
#include <sstream>

#include "core/error.h"
#include "sample_results.h"

using namespace ssme;
using test::Lines;
using test::SampleEntry;

namespace {

std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  bool escaped = false;
  for (char c : row) {
    if (c == '|' && !escaped) {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
    escaped = c == '\\' && !escaped;
  }
  std::vector<std::string> trimmed;
  for (size_t i = 1; i < cells.size(); ++i) {
    std::string s = cells[i];
    s.erase(0, s.find_first_not_of(' '));
    s.erase(s.find_last_not_of(' ') + 1);
    trimmed.push_back(s);
  }
  return trimmed;
}

std::vector<EntryResult> PaperLike() {
  // DECA-like (single image + smoothed), MPT-like (sequence only, no ears), Ours.
  std::vector<EntryResult> results = {SampleEntry("DECA", "deca", "single-image", 5.66, 1.37),
                                      SampleEntry("DECA", "deca_smoothed", "sequence", 5.26, 1.37),
                                      SampleEntry("MPT", "mpt", "sequence", 5.74, 1.30, false),
                                      SampleEntry("Ours", "ours", "single-image", 2.58, 1.20)};
  results[1].method.folder = "deca";  // the smoothed entry of the deca folder (same row)
  results[1].method.temporal_sigma = 2;
  return results;
}

}  // namespace

TEST_CASE("The bold rule: the lowest value of a column at two decimals, never a null") {
  using Column = std::vector<std::optional<double>>;
  // 1.004 and 1.001 both print as 1.00; 0.996 too (rounded up).
  CHECK(BestCells(Column{1.004, 1.001, std::nullopt, 2.0}) ==
        std::vector<bool>{true, true, false, false});
  CHECK(BestCells(Column{1.004, 0.996, 1.006}) == std::vector<bool>{true, true, false});
  CHECK(BestCells(Column{std::nullopt, std::nullopt}) == std::vector<bool>{false, false});
  CHECK(BestCells(Column{}).empty());
  CHECK(TableValue(2.346) == "2.35");  // two decimals, as printed
}

TEST_CASE("Region order follows the paper's Table 2") {
  CHECK(TableRegionOrder({"face", "eyes", "nose", "mouth", "ears", "forehead"}) ==
        std::vector<std::string>{"face", "mouth", "nose", "eyes", "ears", "forehead"});
  CHECK(TableRegionOrder({"eyes", "face"}) == std::vector<std::string>{"face", "eyes"});
}

TEST_CASE("Markdown table: Table 2 blocks, one row per method, '-' for null, best in bold") {
  const std::vector<EntryResult> results = PaperLike();
  const Leaderboard board = BuildLeaderboard(results);
  const std::vector<std::string> lines = Lines(MarkdownTable(board));
  REQUIRE(lines.size() == 2 + 2 + 3);  // caption, blank, header, rule, 3 methods
  const std::vector<std::string> header = Cells(lines[2]);
  REQUIRE(header.size() == 1 + 2 * 2 * 5);
  CHECK(header[1] == "single-image CD (mm) face");
  CHECK(header[2] == "single-image CD (mm) mouth");
  CHECK(header[5] == "single-image CD (mm) ears");
  CHECK(header[6] == "single-image SSME (px) face");
  CHECK(header[11] == "sequence CD (mm) face");
  CHECK(header[16] == "sequence SSME (px) face");
  // Rows in leaderboard order: Ours (rank 1 single-image), DECA, then MPT (sequence only).
  const std::vector<std::string> ours = Cells(lines[4]);
  const std::vector<std::string> deca = Cells(lines[5]);
  const std::vector<std::string> mpt = Cells(lines[6]);
  CHECK(ours[0] == "Ours");
  CHECK(deca[0] == "DECA");
  CHECK(mpt[0] == "MPT");
  CHECK(ours[1] == "**1.20**");
  CHECK(ours[6] == "**2.58**");
  CHECK(deca[6] == "5.66");
  CHECK(deca[16] == "**5.26**");  // smoothed entry fills DECA's sequence block
  CHECK(deca[11] == "1.37");
  CHECK(mpt[11] == "**1.30**");
  for (int c = 1; c <= 10; ++c) CHECK(mpt[c] == "-");  // no single-image entry
  CHECK(mpt[15] == "-");                               // ears CD null
  CHECK(mpt[20] == "-");                               // ears SSME null
  for (int c = 11; c <= 20; ++c) CHECK(ours[c] == "-");
}

TEST_CASE("A sequence method's smoothed entry gets a row of its own") {
  // protocol 5: temporal_sigma works for any adapter; a sequence method's smoothed entry would
  // otherwise claim its own method's sequence cell.
  std::vector<EntryResult> results = {SampleEntry("Seq", "seq", "sequence", 2.0, 1.0),
                                      SampleEntry("Seq", "seq_smoothed", "sequence", 1.5, 1.0),
                                      SampleEntry("Img", "img", "single-image", 3.0, 1.0),
                                      SampleEntry("Img", "img_smoothed", "sequence", 2.5, 1.0)};
  results[1].method.temporal_sigma = 2;
  results[3].method.temporal_sigma = 2;
  const std::vector<std::string> lines = Lines(MarkdownTable(BuildLeaderboard(results)));
  REQUIRE(lines.size() == 4 + 3);  // rows Img, Seq, Seq (smoothed)
  std::map<std::string, std::vector<std::string>> rows;
  for (size_t i = 4; i < lines.size(); ++i) rows[Cells(lines[i])[0]] = Cells(lines[i]);
  REQUIRE(rows.count("Seq (smoothed)"));
  CHECK(rows["Seq"][16] == "2.00");
  CHECK(rows["Seq (smoothed)"][16] == "**1.50**");
  CHECK(rows["Seq (smoothed)"][6] == "-");
  CHECK(rows["Img"][6] == "**3.00**");
  CHECK(rows["Img"][16] == "2.50");  // the single-image method's smoothed entry shares its row
  // A method that is itself named "Seq (smoothed)" would share that row's cell: refused.
  results.push_back(SampleEntry("Seq (smoothed)", "other", "sequence", 1.0, 1.0));
  CHECK_THROWS_AS(MarkdownTable(BuildLeaderboard(results)), InputError);
}

TEST_CASE("Values over fewer than all sequences are marked in every table") {
  // B's face SSME averages 1 of its 2 sequences (the other below min_coverage, protocol 4), its CD
  // both; A has both everywhere.
  std::vector<EntryResult> results = {SampleEntry("A", "a", "sequence", 2.0, 1.0),
                                      SampleEntry("B", "b", "sequence", 1.0, 1.0)};
  for (EntryResult& entry : results) {
    entry.sequences.push_back(entry.sequences[0]);
    entry.sequences[1].id = "seq02";
    for (RegionResult& region : entry.summary) {
      region.sequences_used = 2;
      if (region.cd) region.cd->count = 2;
    }
  }
  results[1].summary[0].sequences_used = 1;  // face
  const Leaderboard board = BuildLeaderboard(results);
  const TableLayout layout = BuildTableLayout(board);
  REQUIRE(AnyPartial(layout));
  const std::vector<std::string> lines = Lines(MarkdownTable(board));
  const std::vector<std::string> b = Cells(lines[4]);  // B ranks first
  const std::vector<std::string> a = Cells(lines[5]);
  REQUIRE(b[0] == "B");
  CHECK(b[6] == "**1.00†**");  // sequence SSME face (no single-image block here)
  CHECK(b[1] == "**1.00**");   // CD face: both sequences
  CHECK(a[6] == "2.00");
  CHECK(lines.back().rfind("† averaged over fewer than all sequences", 0) == 0);
  const std::string latex = LatexTable(board);
  CHECK(latex.find("\\textbf{1.00$^\\dagger$}") != std::string::npos);
  CHECK(latex.find("\\par{\\footnotesize $^\\dagger$ averaged over") != std::string::npos);
  CHECK(latex.find("min\\_coverage") != std::string::npos);  // escaped

  const ordered_json json = LeaderboardJson(board);
  CHECK(json["entries"][0]["sequences"] == 2);
  CHECK(json["entries"][0]["ssme_sequences"]["face"] == 1);
  CHECK(json["entries"][0]["cd_sequences"]["face"] == 2);
  CHECK(json["entries"][1]["ssme_sequences"]["face"] == 2);

  results[1].summary[0].sequences_used = 2;
  const Leaderboard full = BuildLeaderboard(results);
  CHECK_FALSE(AnyPartial(BuildTableLayout(full)));
  CHECK(MarkdownTable(full).find("†") == std::string::npos);
  CHECK(LatexTable(full).find("dagger") == std::string::npos);
}

TEST_CASE("Bold marks every value tied at the displayed precision") {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "sequence", 1.001, 1.0),
                                      SampleEntry("B", "b", "sequence", 1.004, 2.0)};
  const std::vector<std::string> lines = Lines(MarkdownTable(BuildLeaderboard(results)));
  CHECK(Cells(lines[4])[6] == "**1.00**");
  CHECK(Cells(lines[5])[6] == "**1.00**");
  CHECK(Cells(lines[5])[1] == "2.00");
}

TEST_CASE("LaTeX table: multicolumn block headers, escaped names, bold best") {
  std::vector<EntryResult> results = PaperLike();
  results[3].method.name = "Ours_v2 & 100% {new}";
  const std::string tex = LatexTable(BuildLeaderboard(results));
  CHECK(tex.find("\\begin{tabular}{l|ccccc|ccccc|ccccc|ccccc}") != std::string::npos);
  CHECK(tex.find("\\multicolumn{10}{c|}{No temporal information sharing (single image)}") !=
        std::string::npos);
  CHECK(tex.find("\\multicolumn{10}{c}{With temporal information sharing (sequence)}") !=
        std::string::npos);
  CHECK(tex.find("\\multicolumn{5}{c|}{CD (mm) $\\downarrow$}") != std::string::npos);
  CHECK(tex.find("Method & face & mouth & nose & eyes & ears & face") != std::string::npos);
  CHECK(tex.find("Ours\\_v2 \\& 100\\% \\{new\\} & \\textbf{1.20}") != std::string::npos);
  CHECK(tex.find("MPT & - & - & - & - & - & - & - & - & - & - & \\textbf{1.30}") !=
        std::string::npos);
  CHECK(tex.find("\\end{tabular}") != std::string::npos);
}

TEST_CASE("Escaping of table text") {
  CHECK(MarkdownEscape("a|b_<c>\n") == "a\\|b\\_\\<c\\> ");
  CHECK(LatexEscape("\\^~#$") == "\\textbackslash{}\\textasciicircum{}\\textasciitilde{}\\#\\$");
  CHECK(LatexEscape("a|\"b\"") == "a\\textbar{}\\textquotedbl{}b\\textquotedbl{}");
}
