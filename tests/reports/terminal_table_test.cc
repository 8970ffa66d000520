#include "reports/terminal_table.h"

#include <catch2/catch.hpp>
#include <sstream>

#include "sample_results.h"

using namespace ssme;
using test::Lines;
using test::MultiSequenceEntry;
using test::SampleEntry;

namespace {

std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> tokens;
  std::stringstream stream(line);
  for (std::string token; stream >> token;) tokens.push_back(token);
  return tokens;
}

}  // namespace

TEST_CASE("Terminal table: one line per entry in leaderboard order, the rank region's numbers") {
  const std::vector<EntryResult> results = {
      SampleEntry("A", "a", "single-image", 2.0, 1.0),
      SampleEntry("B", "b", "sequence", 1.5, 0.25),
      SampleEntry("Null", "n", "single-image", std::nullopt, 1.0),
      SampleEntry("C", "c", "single-image", 1.25, std::nullopt),
  };
  const Leaderboard board = BuildLeaderboard(results);
  const std::vector<std::string> lines = Lines(TerminalTable(board));
  REQUIRE(lines.size() == 5);  // header + 4 entries, no partial value
  CHECK(Tokens(lines[0]) == std::vector<std::string>{"entry", "category", "rank", "SSME", "face",
                                                     "px", "CD", "face", "mm", "cov", "face",
                                                     "missing"});
  // Single-image block first, ranked by face SSME-bar; the null entry last in its block; coverage
  // 0.9 of SampleRegion (0 for a nulled one); each SampleEntry misses one frame.
  CHECK(Tokens(lines[1]) ==
        std::vector<std::string>{"c", "single-image", "1", "1.250", "-", "0.900", "1"});
  CHECK(Tokens(lines[2]) ==
        std::vector<std::string>{"a", "single-image", "2", "2.000", "1.000", "0.900", "1"});
  CHECK(Tokens(lines[3]) ==
        std::vector<std::string>{"n", "single-image", "-", "-", "1.000", "0.000", "1"});
  CHECK(Tokens(lines[4]) ==
        std::vector<std::string>{"b", "sequence", "1", "1.500", "0.250", "0.900", "1"});
  // Numbers are right-aligned under their header: each ends where its header ends.
  const size_t ssme_end = lines[0].find("SSME face px") + std::string("SSME face px").size();
  CHECK(lines[2].substr(ssme_end - 5, 5) == "2.000");
  CHECK(lines[2].substr(lines[2].size() - 1) == "1");
  CHECK(lines[0].substr(lines[0].size() - 7) == "missing");
  CHECK(lines[2].size() == lines[0].size());
}

TEST_CASE("Terminal table: at most `width` columns; long ids are cut, UTF-8 by code points") {
  const std::string long_id = std::string(120, 'x');
  const std::string utf8_id = "m\xc3\xa9thode_\xe6\x97\xa5\xe6\x9c\xac_" + std::string(60, 'y');
  const std::vector<EntryResult> results = {SampleEntry("L", long_id, "sequence", 1.0, 1.0),
                                            SampleEntry("U", utf8_id, "sequence", 2.0, 1.0)};
  const Leaderboard board = BuildLeaderboard(results);
  for (size_t width : {100, 80, 70}) {
    INFO(width);
    const std::vector<std::string> lines = Lines(TerminalTable(board, width));
    REQUIRE(lines.size() == 3);
    for (const std::string& line : lines) CHECK(TerminalWidth(line) <= width);
    CHECK(Tokens(lines[1]).front().back() == '~');
    CHECK(Tokens(lines[1]).front().substr(0, 5) == std::string(5, 'x'));
    // The UTF-8 id is cut between code points: it starts as written and stays valid.
    const std::string cut = Tokens(lines[2]).front();
    CHECK(cut.substr(0, 9) == utf8_id.substr(0, 9));  // "m\xc3\xa9thode_", whole code points
    CHECK(TerminalWidth(cut) == TerminalWidth(Tokens(lines[1]).front()));
  }
  CHECK(FitTerminalWidth("abcdef", 4) == "abc~");
  CHECK(FitTerminalWidth("abc", 4) == "abc");
  CHECK(FitTerminalWidth("\xc3\xa9\xc3\xa9\xc3\xa9", 2) == "\xc3\xa9~");
  CHECK(TerminalWidth("\xe6\x97\xa5x") == 2);
  CHECK(PadTerminalWidth("\xc3\xa9", 3, true) == "  \xc3\xa9");
}

TEST_CASE("Terminal table: a value averaging fewer than all sequences is marked") {
  // Three sequences; the second one's face SSME-bar is null (e.g. coverage below min_coverage),
  // so the summary averages two of three sequences (protocol 4.2).
  EntryResult entry = MultiSequenceEntry("M", "m", "sequence", {1.0, 2.0, 4.0});
  RegionResult& face = entry.sequences[1].regions[0];
  face.ssme = std::nullopt;
  face.ssme_reason = "coverage 0.1000 below min_coverage 0.5";
  face.ssme_h.assign(3, std::nullopt);
  entry.summary = AggregateSequences(entry.sequences, entry.region_names, 3);
  const std::vector<EntryResult> results = {entry};
  const std::vector<std::string> lines = Lines(TerminalTable(BuildLeaderboard(results)));
  REQUIRE(lines.size() == 3);
  // Face SSME-bar: the mean of 1 and 4; CD mean of 0.5, 1 and 2 over all three.
  CHECK(Tokens(lines[1]) ==
        std::vector<std::string>{"m", "sequence", "1", "2.500*", "1.167", "0.900", "0"});
  CHECK(lines[2] == "* averages fewer than all sequences (docs/protocol.md 4.2)");
}
