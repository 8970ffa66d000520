#include "reports/html_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <limits>

#include "benchmark/result_codec.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "reports/figures.h"
#include "reports/outputs.h"
#include "reports/results_file.h"
#include "reports/tables.h"
#include "sample_results.h"

using namespace ssme;
using test::SampleEntry;

namespace {
size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

// A 40 x 30 error map as ssme_eval renders it: values 0..vmax in the block x in [10, 30),
// y in [5, 25), undefined (black) elsewhere.
std::string BlockMapPng(double vmax) {
  ErrorMap map;
  map.width = 40;
  map.height = 30;
  map.mean_epe.assign(40 * 30, std::numeric_limits<float>::quiet_NaN());
  map.windows.assign(40 * 30, 0);
  for (int y = 5; y < 25; ++y) {
    for (int x = 10; x < 30; ++x) {
      map.mean_epe[y * 40 + x] = static_cast<float>(vmax * (x - 10) / 19.0);
      map.windows[y * 40 + x] = 1;
    }
  }
  const std::vector<uint8_t> png = EncodeErrorMapPng(map, vmax);
  return std::string(png.begin(), png.end());
}

// The GT render of the same frame: grey everywhere, its face box [12, 28) x [6, 24).
void AddGtRender(ErrorMapImage* map) {
  const std::vector<uint8_t> gt = EncodeShadingPng(std::vector<float>(40 * 30, 0.5f), 40, 30);
  map->gt_png.assign(gt.begin(), gt.end());
  map->face_box = PixelBox{12, 6, 28, 24};
}

// Entries A and B, each with a map of `frame` on the scale [0, vmax_a / vmax_b], with the GT
// render.
std::vector<EntryResult> TwoEntriesWithMaps(const std::string& frame, double vmax_a,
                                            double vmax_b) {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, 1.0),
                                      SampleEntry("B", "b", "single-image", 1.0, 1.0)};
  ErrorMapImage map;
  map.frame = frame;
  map.png = BlockMapPng(vmax_a);
  map.vmax = vmax_a;
  map.file = "error_maps/a/seq01_" + frame + ".png";
  AddGtRender(&map);
  results[0].sequences[0].error_maps = {map};
  map.png = BlockMapPng(vmax_b);
  map.vmax = vmax_b;
  map.file = "error_maps/b/seq01_" + frame + ".png";
  results[1].sequences[0].error_maps = {map};
  return results;
}

// The SVG element of `html` that starts with `opening`, through its closing tag (nested <svg>
// elements included).
std::string Element(const std::string& html, const std::string& opening) {
  const size_t from = html.find(opening);
  if (from == std::string::npos) return "";
  int depth = 0;
  for (size_t at = from; at < html.size(); ++at) {
    if (html.compare(at, 4, "<svg") == 0) ++depth;
    if (html.compare(at, 6, "</svg>") == 0 && --depth == 0) return html.substr(from, at + 6 - from);
  }
  return "";
}

// The decoded size of the first data-URI PNG after `marker` in `text`.
std::pair<int, int> DataUriSize(const std::string& text, const std::string& marker) {
  const std::string uri = "data:image/png;base64,";
  const size_t at = text.find(uri, text.find(marker));
  if (at == std::string::npos) return {0, 0};
  const size_t from = at + uri.size();
  const std::string png = Base64Decode(text.substr(from, text.find('"', from) - from), "test");
  const std::optional<PngContent> content = InspectPng(png);
  return content ? std::pair{content->width, content->height} : std::pair{0, 0};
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
  map.png = BlockMapPng(3);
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
  CHECK(html.find("xlink:href=\"data:image/png;base64,") != std::string::npos);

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

TEST_CASE("Error maps: one grid per sequence, the GT first, tiles cropped to the GT face") {
  std::vector<EntryResult> results = TwoEntriesWithMaps("000000", 3, 3);
  for (EntryResult& entry : results) entry.config.heatmap_max = 3;
  const std::string html = HtmlReport(BuildLeaderboard(results));
  const std::string grid = Element(html, "<svg class=\"map-grid\" data-sequence=\"seq01\"");
  REQUIRE_FALSE(grid.empty());
  CHECK(Count(html, "<svg class=\"map-grid\"") == 1);
  // Columns: GT, then B and A in leaderboard order; one row label, one label per column.
  CHECK(Count(grid, "class=\"tile gt\"") == 1);
  CHECK(Count(grid, "class=\"tile\" data-entry=") == 2);
  const size_t gt = grid.find("class=\"tile gt\""),
               b = grid.find("class=\"tile\" data-entry=\"b\""),
               a = grid.find("class=\"tile\" data-entry=\"a\"");
  CHECK(gt < b);
  CHECK(b < a);
  CHECK(Count(grid, ">GT</text>") == 1);
  CHECK(Count(grid, "class=\"col-label\" data-entry=\"a\">A</text>") == 1);
  CHECK(Count(grid, ">frame 000000</text>") == 1);
  CHECK(Count(grid, ">t = 0</text>") == 1);
  // The crop: the face box [12, 28) x [6, 24) grown by ceil(0.06 * 18) = 2 pixels per side.
  CHECK(DataUriSize(grid, "class=\"tile gt\"") == std::pair{20, 22});
  CHECK(DataUriSize(grid, "data-entry=\"a\" x=") == std::pair{20, 22});
  // One scale: one colour bar with its top, no per-tile scale, no note.
  CHECK(Count(grid, "class=\"colourbar\"") == 1);
  CHECK(grid.find(">3.00 px (--heatmap-max; larger saturate)</text>") != std::string::npos);
  CHECK(Count(grid, "class=\"tile-scale\"") == 0);
  CHECK(grid.find("do not share one colour scale") == std::string::npos);
  CHECK(grid.find("Tiles cropped to the GT face&#39;s box.") != std::string::npos);
}

TEST_CASE("Error maps: mixed scales are flagged, each tile states its own") {
  std::vector<EntryResult> results = TwoEntriesWithMaps("000000", 3, 4);
  std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "do not share one colour scale") == 1);
  CHECK(Count(html, ">0 to 3.00 px</text>") == 1);
  CHECK(Count(html, ">0 to 4.00 px</text>") == 1);
  CHECK(html.find("each map&#39;s own top (under it)") != std::string::npos);

  // Two frames of one sequence: two rows of one grid.
  results[1].sequences[0].error_maps.push_back(results[1].sequences[0].error_maps[0]);
  results[1].sequences[0].error_maps[1].frame_index = 30;
  results[1].sequences[0].error_maps[1].frame = "000030";
  html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "<svg class=\"map-grid\"") == 1);
  CHECK(Count(html, ">frame 000030</text>") == 1);
  CHECK(Count(html, "class=\"tile gt\"") == 2);
  // A has no map of frame 30: its cell says so.
  CHECK(Count(html, ">no map</text>") == 1);
}

TEST_CASE("Error maps: an all-black map is said to be one and sets no scale") {
  // B's map has no valid pixel; its vmax 1 is OwnErrorMapScale's placeholder.
  std::vector<EntryResult> results = TwoEntriesWithMaps("000009", 2, 1);
  results[0].sequences[0].error_maps[0].valid_pixels = 100;
  results[1].sequences[0].error_maps[0].valid_pixels = 0;
  const std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "do not share one colour scale") == 0);
  CHECK(html.find(">2.00 px</text>") != std::string::npos);
  // The tile's text, wrapped to its width: the lines read "no window at this frame".
  std::string said;
  const std::string marker = "class=\"on-black\">";
  for (size_t at = html.find(marker); at != std::string::npos; at = html.find(marker, at + 1)) {
    const size_t from = at + marker.size();
    said += (said.empty() ? "" : " ") + html.substr(from, html.find('<', from) - from);
  }
  CHECK(said == "no window at this frame");
  CHECK(html.find("1.00 px") == std::string::npos);
}

TEST_CASE("Error maps read from results files: no GT tile, cropped to the defined pixels") {
  std::vector<EntryResult> results = TwoEntriesWithMaps("000000", 3, 3);
  for (EntryResult& entry : results) {
    entry.sequences[0].error_maps[0].gt_png.clear();
    entry.sequences[0].error_maps[0].face_box.reset();
  }
  results[1].sequences[0].error_maps[0].png = "not a png";
  const std::string html = HtmlReport(BuildLeaderboard(results));
  CHECK(Count(html, "GT render not recorded") == 1);
  // The placeholder's text, wrapped to the tile.
  CHECK(Count(html, ">image not available:</text>") == 1);
  CHECK(Count(html, ">error_maps/b/seq01_000000.png</text>") == 1);
  // The block [10, 30) x [5, 25) grown by ceil(0.06 * 20) = 2.
  CHECK(DataUriSize(html, "data-entry=\"a\" x=") == std::pair{24, 24});
  CHECK(html.find("Tiles cropped to the pixels defined in any map") != std::string::npos);
}

TEST_CASE("Error maps too large to embed are linked, one figure file per sequence") {
  // Noise does not compress: 4 sequences x 4 frames x 2 entries of 320 x 320 noise tiles are 32
  // times about 410 KB of base64, above kInlineMapBytes (8 MiB).
  std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, 1.0),
                                      SampleEntry("B", "b", "single-image", 1.0, 1.0)};
  std::vector<float> noise(320 * 320);
  uint32_t state = 12345;
  for (float& v : noise) {
    state = state * 1664525u + 1013904223u;
    v = static_cast<float>(state >> 8) / (1u << 24);
  }
  ErrorMap map;
  map.width = map.height = 320;
  map.mean_epe = noise;
  map.windows.assign(noise.size(), 1);
  const std::vector<uint8_t> noisy = EncodeErrorMapPng(map, 1.0);
  for (EntryResult& entry : results) {
    entry.sequences.resize(4, entry.sequences[0]);
    for (size_t s = 0; s < 4; ++s) {
      entry.sequences[s].id = "seq0" + std::to_string(s);
      for (int t = 0; t < 4; ++t) {
        ErrorMapImage image;
        image.frame_index = t;
        image.frame = "00000" + std::to_string(t);
        image.png.assign(noisy.begin(), noisy.end());
        image.vmax = 1;
        image.valid_pixels = 320 * 320;
        entry.sequences[s].error_maps.push_back(image);
      }
    }
  }
  const HtmlReportFiles report = BuildHtmlReport(BuildLeaderboard(results));
  CHECK(report.html.find("<svg class=\"map-grid\"") == std::string::npos);
  CHECK(Count(report.html, "<a class=\"map-link\" href=\"figures/maps/seq0") == 4);
  CHECK(report.html.size() < 200000);
  size_t grids = 0;
  for (const ReportFile& figure : report.figures) {
    if (figure.path.rfind("figures/maps/", 0) != 0) continue;
    ++grids;
    CHECK(figure.content.rfind("<?xml", 0) == 0);
    CHECK(Count(figure.content, "class=\"tile\" data-entry=") == 2 * 4);
  }
  CHECK(grids == 4);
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
  // The value, its mark, then its bootstrap interval (protocol 8.2) on a line of its own.
  CHECK(html.find("<strong>2.00†</strong><br><span class=\"ci\"") != std::string::npos);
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

TEST_CASE("A report rebuilt from results files equals the run's, GT renders included") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ssme_html_report_rebuild";
  fs::remove_all(dir);
  std::vector<EntryResult> results = TwoEntriesWithMaps("000000", 3, 3);
  for (EntryResult& entry : results) {
    ErrorMapImage& map = entry.sequences[0].error_maps[0];
    map.gt_png = EncodeGtRenderPng(std::vector<float>(40 * 30, 0.5f), 40, 30, map.face_box);
  }
  const OutputFiles run = WriteOutputs((dir / "run").string(), results, true);
  // One GT render per (sequence, frame), whatever the number of entries.
  CHECK(fs::is_regular_file(dir / "run" / "figures" / "gt" / "seq01_000000.png"));
  std::vector<EntryResult> read;
  for (const std::string& file : run.results) read.push_back(ReadResultsFile(file));
  REQUIRE(read[0].sequences[0].error_maps[0].face_box == PixelBox{12, 6, 28, 24});
  const OutputFiles rebuilt = WriteOutputs((dir / "rebuilt").string(), read, false);
  CHECK(ReadFileToString(rebuilt.html) == ReadFileToString(run.html));
  REQUIRE(rebuilt.figures.size() == run.figures.size());
  for (size_t i = 0; i < run.figures.size(); ++i) {
    CHECK(ReadFileToString(rebuilt.figures[i]) == ReadFileToString(run.figures[i]));
  }
  // Without the run's figures/gt/, the rebuilt grid has no GT tile.
  fs::remove_all(dir / "run" / "figures" / "gt");
  const EntryResult bare = ReadResultsFile(run.results[0]);
  CHECK(bare.sequences[0].error_maps[0].gt_png.empty());
  CHECK_FALSE(bare.sequences[0].error_maps[0].face_box);
  fs::remove_all(dir);
}

TEST_CASE("Leaderboard: the best value of each column within its category is bold") {
  // Single-image: B (face SSME 1, CD 2) beats A (2, 1) in SSME and loses in CD; the sequence
  // category's only entry C is its best in every column.
  const std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, 1.0),
                                            SampleEntry("B", "b", "single-image", 1.0, 2.0),
                                            SampleEntry("C", "c", "sequence", 4.0, 4.0, false)};
  const std::string html = HtmlReport(BuildLeaderboard(results));
  const size_t table = html.find("<table id=\"leaderboard\"");
  const std::string board = html.substr(table, html.find("</table>", table) - table);
  auto row_of = [&](const std::string& id) {
    const size_t at = board.find("<td data-v=\"" + id + "\">" + id + "</td>");
    const size_t from = board.rfind("<tr>", at);
    return board.substr(from, board.find("</tr>", at) - from);
  };
  // Per row: 5 SSME and 5 CD cells; B is bold in SSME, A in CD, C in its 4 + 4 non-null cells.
  CHECK(Count(row_of("a"), "<strong>") == 5);
  CHECK(Count(row_of("b"), "<strong>") == 5);
  CHECK(Count(row_of("c"), "<strong>") == 8);
  CHECK(row_of("b").find("<td class=\"best\" data-v=\"1.0\"><strong>1.00</strong>") !=
        std::string::npos);
  CHECK(row_of("a").find("<td class=\"best\" data-v=\"1.0\"><strong>1.00</strong>") !=
        std::string::npos);
  // Equal at two decimals is equal: both bold.
  std::vector<EntryResult> close = {SampleEntry("A", "a", "single-image", 1.001, 1.0),
                                    SampleEntry("B", "b", "single-image", 1.004, 1.0)};
  const std::string tie = HtmlReport(BuildLeaderboard(close));
  CHECK(Count(tie, "<strong>1.00</strong>") >= 4);  // face SSME and face CD of both
}

TEST_CASE("SSME_h curves: a method and its smoothed entry share a colour, panels a y range") {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 3.0, 1.0),
                                      SampleEntry("A", "a_smoothed", "sequence", 1.0, 1.0),
                                      SampleEntry("Z", "z", "sequence", 0.5, 1.0)};
  results[1].method.temporal_sigma = 1;
  const Leaderboard board = BuildLeaderboard(results);
  const std::map<std::string, EntryStyle> styles = EntryStyles(board);
  CHECK(styles.at("a").colour == styles.at("a_smoothed").colour);
  CHECK(styles.at("a").colour != styles.at("z").colour);
  CHECK_FALSE(styles.at("a").dashed);
  CHECK(styles.at("a_smoothed").dashed);
  const std::string html = HtmlReport(board);
  const std::string figure = Element(html, "<svg class=\"curve-figure\" data-region=\"face\"");
  REQUIRE_FALSE(figure.empty());
  const std::string raw =
      fmt::format("data-entry=\"a\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" points=",
                  styles.at("a").colour);
  const std::string smoothed = fmt::format(
      "data-entry=\"a_smoothed\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" "
      "stroke-dasharray=\"6 3\" points=",
      styles.at("a").colour);
  CHECK(Count(html, raw) == 5);
  CHECK(Count(html, smoothed) == 5);
  // Face SSME_h peaks at 1.5 x 3 = 4.5 (single image) and 1.5 (sequence): both panels run to 5,
  // where the sequence panel alone would stop at 1.5.
  const std::string single =
      Element(figure, "<svg class=\"curve\" data-region=\"face\" data-category=\"single-image\"");
  const std::string sequence =
      Element(figure, "<svg class=\"curve\" data-region=\"face\" data-category=\"sequence\"");
  CHECK(single.find("text-anchor=\"end\">5</text>") != std::string::npos);
  CHECK(sequence.find("text-anchor=\"end\">5</text>") != std::string::npos);
  CHECK(sequence.find(">1.5</text>") == std::string::npos);
  // The legend in the figure: every entry, the smoothed one dashed.
  CHECK(Count(figure, "class=\"legend-item\"") == 3);
  CHECK(figure.find(">A (smoothed)</text>") != std::string::npos);
}

TEST_CASE("The report's figures: Table 2, the curves per region, standalone SVG files") {
  const std::vector<EntryResult> results = {SampleEntry("A", "a", "single-image", 2.0, 1.0),
                                            SampleEntry("B", "b", "single-image", 1.0, 2.0)};
  const HtmlReportFiles report = BuildHtmlReport(BuildLeaderboard(results));
  std::vector<std::string> paths;
  for (const ReportFile& figure : report.figures) {
    paths.push_back(figure.path);
    CHECK(figure.content.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0) == 0);
    CHECK(figure.content.find("<style>") != std::string::npos);
    CHECK(figure.content.find("<script") == std::string::npos);
  }
  // Table 2's bold cells are the layout's (BestCells): B's 5 SSME and A's 5 CD values.
  const std::string& table2 = report.figures.front().content;
  size_t best = 0;
  for (const TableLayout::Row& row : BuildTableLayout(BuildLeaderboard(results)).rows) {
    best += std::count(row.best.begin(), row.best.end(), true);
  }
  CHECK(best == 10);
  CHECK(Count(table2, "class=\"best\"") == best);
  CHECK(Count(table2, "class=\"method\"") == 2);
  // No maps: no grid files.
  CHECK(paths == std::vector<std::string>{"figures/table2.svg", "figures/ssme_h_face.svg",
                                          "figures/ssme_h_mouth.svg", "figures/ssme_h_nose.svg",
                                          "figures/ssme_h_eyes.svg", "figures/ssme_h_ears.svg"});
  CHECK(report.html.find("No error maps (run with --heatmaps FRAMES).") != std::string::npos);
}

TEST_CASE("Nice ticks") {
  CHECK(NiceTicks(30, 6) == std::vector<double>{0, 5, 10, 15, 20, 25, 30});
  CHECK(NiceTicks(7.3, 5) == std::vector<double>{0, 2, 4, 6, 8});
  CHECK(NiceTicks(0, 5) == std::vector<double>{0, 1});
  CHECK(NiceTicks(0.9, 4).back() >= 0.9);
}
