#include "reports/html_report.h"

#include <catch2/catch.hpp>

#include "sample_results.h"

using namespace ssme;
using test::SampleEntry;

namespace {
size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

// Entries A and B, each with a map of `frame` (PNG bytes "PNG") on the scale [0, vmax_a / vmax_b].
std::vector<EntryResult> TwoEntriesWithMaps(const std::string& frame, double vmax_a,
                                            double vmax_b) {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, 1.0),
                                      SampleEntry("B", "b", "single-image", 1.0, 1.0)};
  ErrorMapImage map;
  map.frame = frame;
  map.png = "PNG";
  map.vmax = vmax_a;
  results[0].sequences[0].error_maps = {map};
  map.vmax = vmax_b;
  results[1].sequences[0].error_maps = {map};
  return results;
}
}  // namespace

TEST_CASE("HTML escaping") {
  CHECK(HtmlEscape("<script>alert(1)</script>") == "&lt;script&gt;alert(1)&lt;/script&gt;");
  CHECK(HtmlEscape("a&b\"c'd") == "a&amp;b&quot;c&#39;d");
}

TEST_CASE("The report escapes every input string and contains table rows and curves") {
  std::vector<EntryResult> results = {
      SampleEntry("<script>alert(1)</script>", "evil", "single-image", 3.0, 1.0),
      SampleEntry("Good", "good", "single-image", 2.0, 1.1, false),
      SampleEntry("Seq\"'&", "seq", "sequence", 1.0, 1.2)};
  results[0].sequences[0].id = "<img src=x onerror=alert(2)>";
  results[0].sequences[0].missing_frames = {"<b>frame</b>"};
  results[1].summary[4].ssme_reason = "reason <i>html</i>";
  ErrorMapImage map;
  map.frame = "000000";
  map.png = "PNGDATA";
  map.vmax = 3;
  results[1].sequences[0].error_maps = {map};
  const Leaderboard board = BuildLeaderboard(results);
  const std::string html = HtmlReport(board);

  CHECK(html.find("<script>alert(1)</script>") == std::string::npos);
  CHECK(html.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
  CHECK(html.find("<img src=x") == std::string::npos);
  CHECK(html.find("<b>frame</b>") == std::string::npos);
  CHECK(html.find("<i>html</i>") == std::string::npos);
  CHECK(html.find("Seq&quot;&#39;&amp;") != std::string::npos);
  // Only our own script element.
  CHECK(Count(html, "<script") == 1);
  // No network: no external URL anywhere, only data: images.
  CHECK(html.find("http://") == html.find("http://www.w3.org/2000/svg"));
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("src=\"data:image/png;base64,UE5HREFUQQ==\"") != std::string::npos);

  // Leaderboard rows: one per entry; curve panels: 5 regions x 2 categories.
  const size_t table = html.find("<table id=\"leaderboard\"");
  const size_t table_end = html.find("</table>", table);
  CHECK(Count(html.substr(table, table_end - table), "<tr>") == 1 + 3);
  CHECK(Count(html, "<svg class=\"curve\"") == 10);
  CHECK(Count(html, "class=\"series\"") == 2 * 5 - 1 + 5);  // Good has no ears curve
  CHECK(Count(html, "<svg class=\"bars\"") == 2);
  CHECK(html.find("title=\"reason &lt;i&gt;html&lt;/i&gt;\">-</td>") != std::string::npos);
  CHECK(html.find("NaN") == std::string::npos);
}

TEST_CASE(
    "Error maps: one block per frame, the caption states the scale, mixed scales are flagged") {
  std::vector<EntryResult> results = TwoEntriesWithMaps("000000", 3, 4);
  const std::string kNote = "do not share one colour scale";
  std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, kNote) == 1);
  // One block for the frame, both entries side by side, one colour bar.
  CHECK(Count(html, "<h3>seq01 — frame 000000 (t = 0)</h3>") == 1);
  CHECK(Count(html, "class=\"colourbar\"") == 1);
  CHECK(Count(html, "<figure class=\"map\">") == 2);
  CHECK(Count(html, "A — 0 to 3.00 px (the map&#39;s largest value)") == 2);
  CHECK(Count(html, "B — 0 to 4.00 px (the map&#39;s largest value)") == 2);

  for (EntryResult& entry : results) {
    entry.config.heatmap_max = 3;
    entry.sequences[0].error_maps[0].vmax = 3;
  }
  html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, kNote) == 0);
  // alt text and caption of both maps
  CHECK(Count(html, "— 0 to 3.00 px (--heatmap-max; larger saturate)") == 4);
  CHECK(html.find("<span>3.00 px</span>") != std::string::npos);  // the bar's top

  // The same scale on different frames needs no note either way.
  results[1].sequences[0].error_maps[0].vmax = 4;
  results[1].sequences[0].error_maps[0].frame_index = 1;
  html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, kNote) == 0);
  CHECK(Count(html, "<h3>seq01 — frame 000000") == 2);  // t = 0 and t = 1
}

TEST_CASE("Error maps: an all-black map is said to be one and sets no scale") {
  // B's map has no valid pixel; its vmax 1 is OwnErrorMapScale's placeholder.
  std::vector<EntryResult> results = TwoEntriesWithMaps("000009", 2, 1);
  results[0].sequences[0].error_maps[0].valid_pixels = 100;
  results[1].sequences[0].error_maps[0].valid_pixels = 0;
  const std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "do not share one colour scale") == 0);
  CHECK(html.find("<span>2.00 px</span>") != std::string::npos);
  CHECK(Count(html, "B — all black: no pixel has a window at this frame") == 2);  // alt, caption
  CHECK(html.find("0 to 1.00 px") == std::string::npos);
}

TEST_CASE("Report header: the options as given, the rank region's coverage, no empty charts") {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, std::nullopt),
                                      SampleEntry("B", "b", "single-image", 1.0, std::nullopt)};
  for (EntryResult& entry : results) {
    entry.config.min_coverage = 0.125;
    entry.config.cd_every = 0;
  }
  const std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(html.find("min coverage 0.125,") != std::string::npos);
  CHECK(html.find("<th data-type=\"num\">Coverage face</th>") != std::string::npos);
  // No CD value anywhere: a sentence instead of empty axes; the SSME chart is drawn.
  CHECK(html.find("CD per region: no entry has a value") != std::string::npos);
  CHECK(html.find("--cd-every 0") != std::string::npos);
  CHECK(Count(html, "<svg class=\"bars\"") == 1);
}

TEST_CASE("Leaderboard cells over fewer than all sequences carry the mark and the count") {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "sequence", 2.0, 1.0)};
  results[0].sequences.push_back(results[0].sequences[0]);
  for (RegionResult& region : results[0].summary) {
    region.sequences_used = 2;
    if (region.cd) region.cd->count = 2;
  }
  std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(html.find("of 2 sequences") == std::string::npos);
  results[0].summary[0].sequences_used = 1;
  html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "title=\"1 of 2 sequences: averaged over fewer") == 1);
  CHECK(html.find(">2.00†</td>") != std::string::npos);
  CHECK(html.find("<p>† averaged over fewer than all sequences") != std::string::npos);
}

TEST_CASE("The report lists the adapter sanity warnings, escaped") {
  std::vector<EntryResult> results = {SampleEntry("Flipped", "flipped", "single-image", 3.0, 1.0),
                                      SampleEntry("Clean", "clean", "sequence", 1.0, 1.2)};
  const Leaderboard clean = BuildLeaderboard(results);
  CHECK(HtmlReport(clean).find("No adapter sanity warnings.") != std::string::npos);

  results[0].sequences[0].warnings = {"frame 000003: 41% of the vertices <outside> the image",
                                      "frame 000004: keypoints mirrored"};
  const std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(html.find("No adapter sanity warnings.") == std::string::npos);
  CHECK(html.find("2 warnings from the adapters") != std::string::npos);
  const size_t table = html.find("<table id=\"warnings\"");
  REQUIRE(table != std::string::npos);
  const std::string rows = html.substr(table, html.find("</table>", table) - table);
  CHECK(Count(rows, "<tr>") == 1 + 2);
  CHECK(rows.find("<td>flipped</td>") != std::string::npos);
  CHECK(rows.find("41% of the vertices &lt;outside&gt; the image") != std::string::npos);
  CHECK(rows.find("<outside>") == std::string::npos);
}

TEST_CASE("Nice ticks") {
  CHECK(NiceTicks(30, 6) == std::vector<double>{0, 5, 10, 15, 20, 25, 30});
  CHECK(NiceTicks(7.3, 5) == std::vector<double>{0, 2, 4, 6, 8});
  CHECK(NiceTicks(0, 5) == std::vector<double>{0, 1});
  CHECK(NiceTicks(0.9, 4).back() >= 0.9);
}
