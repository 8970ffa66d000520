// The HTML report in a real browser: headless Chromium loads the self-contained file
// (no network), the test checks the rendered DOM (table rows, SVG curves, escaped hostile names,
// header-click sorting run by the report's own script) and that a screenshot is not blank; and
// the statistics of protocol 8 as the browser lays them out (box plots with a height, breakdown
// points on the page, intervals under the values, the marks on adjacent ranks that are not
// significantly different); and a report of the full benchmark's shape (86 sequences x 15
// entries with tiny maps): every map tile drawn, bold best values, the figure files rendering on
// their own. Exits 77 (ctest SKIP_RETURN_CODE) when no chromium is installed.

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "benchmark/aggregate.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "reports/html_report.h"
#include "reports/sample_results.h"

namespace fs = std::filesystem;
using namespace ssme;

namespace {

std::string FindChromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string command = fmt::format("command -v {} > /dev/null 2>&1", name);
    if (std::system(command.c_str()) == 0) return name;
  }
  return "";
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

std::string Chromium(const std::string& browser, const fs::path& profile, const std::string& args) {
  const std::string flags =
      "--headless --no-sandbox --disable-gpu --disable-background-networking --no-first-run "
      "--disable-component-update --disable-sync --disable-dev-shm-usage --hide-scrollbars";
  return fmt::format("timeout 120 {} {} --user-data-dir={} {}", browser, flags, profile.string(),
                     args);
}

// The shape of the full benchmark: `sequences` sequences x `entries` entries (method k's smoothed
// entry follows it), maps of frames 0 and 30 of 12 x 16 pixels with the GT render and face box.
std::vector<EntryResult> ManySequences(int sequences, int entries) {
  ErrorMap map;
  map.width = 12;
  map.height = 16;
  std::vector<float> shade;
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 12; ++x) {
      const bool inside = x >= 2 && x < 10 && y >= 3 && y < 14;
      map.mean_epe.push_back(inside ? 0.5f * x : std::numeric_limits<float>::quiet_NaN());
      map.windows.push_back(inside ? 1 : 0);
      shade.push_back(inside ? 0.3f + 0.05f * y : std::numeric_limits<float>::quiet_NaN());
    }
  }
  const std::vector<uint8_t> png = EncodeErrorMapPng(map, 6);
  const std::vector<uint8_t> gt = EncodeShadingPng(shade, 12, 16);
  std::vector<EntryResult> results;
  for (int e = 0; e < entries; ++e) {
    const bool smoothed = e % 2 == 1;
    const std::string folder = fmt::format("m{:02d}", e / 2);
    EntryResult entry;
    entry.benchmark = "full-shape";
    entry.method = MethodInfo{fmt::format("M{:02d}", e / 2),
                              e / 2 < 4 && !smoothed ? "single-image" : "sequence",
                              "perspective",
                              folder,
                              smoothed ? folder + "_smoothed" : folder,
                              smoothed ? 1.0 : 0.0};
    entry.config.num_windows = 3;
    entry.config.heatmap_max = 6;
    entry.config.tool_version = "test";
    entry.region_names = {"face", "eyes", "nose", "mouth", "ears"};
    for (int s = 0; s < sequences; ++s) {
      SequenceResult sequence;
      sequence.id = fmt::format("seq{:03d}", s);
      sequence.num_frames = 40;
      sequence.segment = fmt::format("E{:03d}", s % 4);
      sequence.view = SequenceView{-45.0 + 10.0 * (s % 10), 0.0};
      for (const std::string& name : entry.region_names) {
        RegionResult region;
        region.name = name;
        const double value = 1.0 + 0.1 * e + 0.01 * s;
        region.ssme = value;
        region.ssme_h = {value * 0.5, value, value * 1.5};
        region.windows_used = 3;
        region.counts_per_h = {30, 30, 30};
        region.coverage = 0.9;
        region.cd = CdStats{0.5 + 0.01 * e, 0.5, 0.1, 100};
        sequence.regions.push_back(std::move(region));
      }
      for (int t : {0, 30}) {
        ErrorMapImage image;
        image.frame_index = t;
        image.frame = fmt::format("{:06d}", t);
        image.png.assign(png.begin(), png.end());
        image.gt_png.assign(gt.begin(), gt.end());
        image.face_box = PixelBox{2, 3, 10, 14};
        image.vmax = 6;
        image.valid_pixels = 88;
        image.file = fmt::format("error_maps/{}/{}_{}.png", entry.method.id, sequence.id, t);
        sequence.error_maps.push_back(std::move(image));
      }
      entry.sequences.push_back(std::move(sequence));
    }
    entry.summary = AggregateSequences(entry.sequences, entry.region_names, 3);
    results.push_back(std::move(entry));
  }
  return results;
}

}  // namespace

TEST_CASE("The HTML report renders in headless Chromium") {
  const std::string browser = FindChromium();
  if (browser.empty()) {
    std::cerr << "SKIP: chromium is not installed (apt-get install chromium)\n";
    std::exit(77);
  }
  const fs::path work = fs::current_path() / "e2e_html_browser_work";
  fs::remove_all(work);
  fs::create_directories(work);

  std::vector<EntryResult> results = {
      test::SampleEntry("<script>alert(1)</script>", "evil", "single-image", 3.0, 1.0),
      test::SampleEntry("Alpha", "alpha", "single-image", 2.0, 1.1, false),
      test::SampleEntry("Beta", "beta", "sequence", 1.0, 1.2)};
  // A real PNG error map: a gradient.
  cv::Mat image(32, 48, CV_8UC3);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 5, y * 7, 128);
  }
  std::vector<uchar> png;
  REQUIRE(cv::imencode(".png", image, png));
  ErrorMapImage map;
  map.frame = "000000";
  map.png.assign(png.begin(), png.end());
  map.vmax = 2;
  results[1].sequences[0].error_maps = {map};
  const std::string html = HtmlReport(BuildLeaderboard(results));

  // Plain report: DOM after scripts ran.
  const fs::path page = work / "report.html";
  WriteFileAtomic(page.string(), html);
  const fs::path dom_file = work / "dom.html";
  const std::string dump = Chromium(browser, work / "profile1",
                                    fmt::format("--dump-dom file://{} > {} 2> {}", page.string(),
                                                dom_file.string(), (work / "log1.txt").string()));
  REQUIRE(std::system(dump.c_str()) == 0);
  const std::string dom = ReadFileToString(dom_file.string());
  REQUIRE(dom.find("id=\"leaderboard\"") != std::string::npos);
  const size_t table = dom.find("<table id=\"leaderboard\"");
  const std::string leaderboard = dom.substr(table, dom.find("</table>", table) - table);
  CHECK(Count(leaderboard, "<tr>") == 4);  // header + 3 entries
  CHECK(Count(dom, "<svg class=\"curve\"") == 10);
  CHECK(Count(dom, "<polyline") >= 10);
  CHECK(dom.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
  CHECK(dom.find("<script>alert(1)</script>") == std::string::npos);
  CHECK(dom.find("data:image/png;base64,") != std::string::npos);

  // Sorting: click the "Method" header (second column) from a script appended for the test.
  std::string clicked = html;
  clicked.insert(clicked.rfind("</body>"),
                 "<script>document.querySelectorAll('#leaderboard th')[1].click();</script>");
  const fs::path page2 = work / "clicked.html";
  WriteFileAtomic(page2.string(), clicked);
  const fs::path dom2_file = work / "dom2.html";
  const std::string dump2 = Chromium(browser, work / "profile2",
                                     fmt::format("--dump-dom file://{} > {} 2> {}", page2.string(),
                                                 dom2_file.string(), (work / "log2.txt").string()));
  REQUIRE(std::system(dump2.c_str()) == 0);
  const std::string dom2 = ReadFileToString(dom2_file.string());
  const size_t t2 = dom2.find("<table id=\"leaderboard\"");
  const std::string sorted = dom2.substr(t2, dom2.find("</table>", t2) - t2);
  const size_t a = sorted.find(">Alpha<"), b = sorted.find(">Beta<"),
               e = sorted.find("&lt;script&gt;");
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  // Ascending by name: "<script>..." < "Alpha" < "Beta" (localeCompare puts '<' first).
  CHECK(e < a);
  CHECK(a < b);
  // Unsorted (ranked) order was Alpha, <script>, Beta.
  const size_t a0 = leaderboard.find(">Alpha<"), e0 = leaderboard.find("&lt;script&gt;");
  CHECK(a0 < e0);

  // Screenshot: not blank.
  const fs::path shot = work / "shot.png";
  const std::string screenshot =
      Chromium(browser, work / "profile3",
               fmt::format("--window-size=1280,1600 --screenshot={} file://{} > {} 2>&1",
                           shot.string(), page.string(), (work / "log3.txt").string()));
  REQUIRE(std::system(screenshot.c_str()) == 0);
  const cv::Mat pixels = cv::imread(shot.string(), cv::IMREAD_COLOR);
  REQUIRE_FALSE(pixels.empty());
  CHECK(pixels.cols == 1280);
  cv::Scalar mean, stddev;
  cv::meanStdDev(pixels, mean, stddev);
  INFO("mean " << mean[0] << " stddev " << stddev[0]);
  CHECK(stddev[0] > 10);  // text, tables and charts on white; a blank page has 0
  CHECK(mean[0] > 128);   // mostly white background
}

TEST_CASE("The statistics of the report render in headless Chromium") {
  const std::string browser = FindChromium();
  if (browser.empty()) {
    std::cerr << "SKIP: chromium is not installed (apt-get install chromium)\n";
    std::exit(77);
  }
  const fs::path work = fs::current_path() / "e2e_html_browser_statistics";
  fs::remove_all(work);
  fs::create_directories(work);
  // A beats B on all 8 sequences (significant); B and C differ by noise (not significant).
  const std::vector<EntryResult> results = {
      test::MultiSequenceEntry("A", "a", "single-image",
                               {1.0, 1.2, 0.9, 1.1, 1.3, 1.0, 0.95, 1.05}),
      test::MultiSequenceEntry("B", "b", "single-image", {2.0, 2.1, 1.8, 2.3, 2.2, 1.9, 2.0, 2.1}),
      test::MultiSequenceEntry("C", "c", "single-image", {2.3, 1.9, 2.0, 2.2, 2.4, 1.8, 2.1, 2.2})};
  std::string html = HtmlReport(BuildLeaderboard(results));
  // After layout, record what the browser drew: the boxes' heights, the breakdown points with a
  // size on the page, and the marks' text.
  html.insert(html.rfind("</body>"), R"(<script>
var h=[];document.querySelectorAll('svg.box g.boxplot rect.iqr').forEach(function(e){
h.push(e.getBBox().height>0?1:0);});document.body.dataset.boxes=h.length;
document.body.dataset.drawnBoxes=h.filter(function(x){return x;}).length;
var n=0;document.querySelectorAll('svg.breakdown circle.bin-point').forEach(function(c){
var b=c.getBoundingClientRect();if(b.width>0&&b.height>0)n++;});document.body.dataset.points=n;
var c=0;document.querySelectorAll('#leaderboard span.ci').forEach(function(s){
if(/^\[\d+\.\d\d, \d+\.\d\d\]$/.test(s.textContent))c++;});document.body.dataset.intervals=c;
document.body.dataset.marks=document.querySelectorAll('#leaderboard span.ns-mark').length;
document.body.dataset.adjacent=document.querySelectorAll('#adjacent tbody tr').length;
document.body.dataset.adjacentNs=document.querySelectorAll('#adjacent tbody tr.ns').length;
</script>)");
  const fs::path page = work / "report.html";
  WriteFileAtomic(page.string(), html);
  const fs::path dom_file = work / "dom.html";
  const std::string dump = Chromium(browser, work / "profile",
                                    fmt::format("--dump-dom file://{} > {} 2> {}", page.string(),
                                                dom_file.string(), (work / "log.txt").string()));
  REQUIRE(std::system(dump.c_str()) == 0);
  const std::string dom = ReadFileToString(dom_file.string());
  // 3 entries x 5 regions x (SSME, CD) boxes, every one drawn with a height.
  CHECK(dom.find("data-boxes=\"30\"") != std::string::npos);
  CHECK(dom.find("data-drawn-boxes=\"30\"") != std::string::npos);
  // 8 yaw bins + 3 pitch bins per entry.
  CHECK(dom.find("data-points=\"33\"") != std::string::npos);
  // Every summary value of the leaderboard with its interval [lo, hi].
  CHECK(dom.find("data-intervals=\"30\"") != std::string::npos);
  // Two adjacent pairs; B-C (ranks 2 and 3) is not significant: one mark, one "ns" row.
  CHECK(dom.find("data-marks=\"1\"") != std::string::npos);
  CHECK(dom.find("data-adjacent=\"2\"") != std::string::npos);
  CHECK(dom.find("data-adjacent-ns=\"1\"") != std::string::npos);
  CHECK(Count(dom, "<svg class=\"breakdown\"") == 3);
  CHECK(Count(dom, "class=\"bin-bar\"") == 2 * 3);  // 2 segments x 3 entries

  // Screenshot of the statistics sections alone: not blank.
  const size_t from = html.find("<h2>Spread over sequences</h2>");
  const size_t to = html.find("<h2>Coverage</h2>");
  REQUIRE(from != std::string::npos);
  REQUIRE(to != std::string::npos);
  const std::string section =
      html.substr(0, html.find("<h1>")) + html.substr(from, to - from) + "</body></html>\n";
  const fs::path section_page = work / "statistics.html";
  WriteFileAtomic(section_page.string(), section);
  const fs::path shot = work / "statistics.png";
  const std::string screenshot =
      Chromium(browser, work / "profile2",
               fmt::format("--window-size=1280,1600 --screenshot={} file://{} > {} 2>&1",
                           shot.string(), section_page.string(), (work / "log2.txt").string()));
  REQUIRE(std::system(screenshot.c_str()) == 0);
  const cv::Mat pixels = cv::imread(shot.string(), cv::IMREAD_COLOR);
  REQUIRE_FALSE(pixels.empty());
  cv::Scalar mean, stddev;
  cv::meanStdDev(pixels, mean, stddev);
  INFO("mean " << mean[0] << " stddev " << stddev[0]);
  CHECK(stddev[0] > 10);
}

TEST_CASE("A report of the full benchmark's shape renders in headless Chromium") {
  const std::string browser = FindChromium();
  if (browser.empty()) {
    std::cerr << "SKIP: chromium is not installed (apt-get install chromium)\n";
    std::exit(77);
  }
  const fs::path work = fs::current_path() / "e2e_html_browser_full";
  fs::remove_all(work);
  fs::create_directories(work);
  const std::vector<EntryResult> results = ManySequences(86, 15);
  const HtmlReportFiles report = BuildHtmlReport(BuildLeaderboard(results));
  for (const ReportFile& figure : report.figures) {
    WriteFileAtomic((work / figure.path).string(), figure.content);
  }
  // Tiny maps: every grid fits in the report.
  REQUIRE(report.html.find("id=\"map-links\"") == std::string::npos);
  std::string html = report.html;
  // After layout: the map tiles with a size on the page, the grids, the bold cells, the dashed
  // curves.
  html.insert(html.rfind("</body>"), R"(<script>
var n=0;document.querySelectorAll('svg.map-grid image.tile').forEach(function(e){
var b=e.getBoundingClientRect();if(b.width>0&&b.height>0)n++;});document.body.dataset.tiles=n;
document.body.dataset.grids=document.querySelectorAll('svg.map-grid').length;
document.body.dataset.gt=document.querySelectorAll('svg.map-grid image.gt').length;
document.body.dataset.bold=document.querySelectorAll('#leaderboard td.best strong').length;
document.body.dataset.dashed=document.querySelectorAll(
'svg.curve polyline[stroke-dasharray]').length;
document.body.dataset.rows=document.querySelectorAll('#missing tbody tr').length;
</script>)");
  const fs::path page = work / "report.html";
  WriteFileAtomic(page.string(), html);
  const fs::path dom_file = work / "dom.html";
  const std::string dump = Chromium(browser, work / "profile",
                                    fmt::format("--dump-dom file://{} > {} 2> {}", page.string(),
                                                dom_file.string(), (work / "log.txt").string()));
  REQUIRE(std::system(dump.c_str()) == 0);
  const std::string dom = ReadFileToString(dom_file.string());
  CHECK(dom.find("data-grids=\"86\"") != std::string::npos);
  // 86 sequences x 2 frames x (15 entries + the GT).
  CHECK(dom.find("data-tiles=\"2752\"") != std::string::npos);
  CHECK(dom.find("data-gt=\"172\"") != std::string::npos);
  // Per category, the lowest entry is best in all 5 SSME and 5 CD columns: single-image (4
  // entries) and sequence (11) each have one.
  CHECK(dom.find("data-bold=\"20\"") != std::string::npos);
  // 7 smoothed entries x 5 regions.
  CHECK(dom.find("data-dashed=\"35\"") != std::string::npos);
  CHECK(dom.find("data-rows=\"1290\"") != std::string::npos);

  // A map grid file on its own: the browser draws it (a screenshot with the GT's grey and the
  // maps' colours, not a blank page).
  const fs::path grid = work / "figures" / "maps" / "seq000.svg";
  REQUIRE(fs::exists(grid));
  const fs::path shot = work / "grid.png";
  const std::string screenshot =
      Chromium(browser, work / "profile2",
               fmt::format("--window-size=1600,700 --screenshot={} file://{} > {} 2>&1",
                           shot.string(), grid.string(), (work / "log2.txt").string()));
  REQUIRE(std::system(screenshot.c_str()) == 0);
  const cv::Mat pixels = cv::imread(shot.string(), cv::IMREAD_COLOR);
  REQUIRE_FALSE(pixels.empty());
  cv::Scalar mean, stddev;
  cv::meanStdDev(pixels, mean, stddev);
  INFO("mean " << mean[0] << " stddev " << stddev[0]);
  CHECK(stddev[0] > 10);
}
