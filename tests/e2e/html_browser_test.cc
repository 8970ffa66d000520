// The HTML report in a real browser (issue 7.5): headless Chromium loads the self-contained file
// (no network), the test checks the rendered DOM (table rows, SVG curves, escaped hostile names,
// header-click sorting run by the report's own script) and that a screenshot is not blank.
// Exits 77 (ctest SKIP_RETURN_CODE) when no chromium is installed.

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "benchmark/atomic_write.h"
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
  const std::string dom = ReadWholeFile(dom_file.string());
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
  const std::string dom2 = ReadWholeFile(dom2_file.string());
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
