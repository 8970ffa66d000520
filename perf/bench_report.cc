// The report at full-benchmark scale (protocol 5.18): a synthetic results set of 86 sequences x
// 15 entries (8 methods, 7 of them with a smoothed entry), each pair with error maps of 2 frames
// at Multiface's 1334 x 2048 pixels and its GT render, goes through the report writer as
// ssme_eval runs it (WriteOutputs: leaderboard, tables, report.html, figures/). Prints the time
// to write it, the size of report.html and of the figures, and, when Chromium is installed, how
// long headless Chromium takes to load and lay out report.html (the whole process, and the page's
// own time from navigation to the load event). Targets: report.html <= 25 MB, Chromium <= 5 s.
//
//   bench_report [--sequences 86] [--entries 15] [--map-width 1334] [--map-height 2048]
//                [--frames 2] [--out DIR] [--keep]

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "benchmark/aggregate.h"
#include "core/thread_policy.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "reports/outputs.h"

namespace fs = std::filesystem;
using namespace ssme;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

const std::vector<std::string> kRegions = {"face", "eyes", "nose", "mouth", "ears"};

// A face-shaped error map: defined inside an ellipse of about a third of the image, values that
// vary smoothly with a ripple, as a tracker's map does, plus the entry's offset.
struct SyntheticFrame {
  std::string map_png, gt_png;
  PixelBox face_box;
};

SyntheticFrame MakeFrame(int width, int height, int seed) {
  ErrorMap map;
  map.width = width;
  map.height = height;
  map.mean_epe.assign(static_cast<size_t>(width) * height, std::numeric_limits<float>::quiet_NaN());
  map.windows.assign(map.mean_epe.size(), 0);
  std::vector<float> shade(map.mean_epe.size(), std::numeric_limits<float>::quiet_NaN());
  const double cx = width * (0.5 + 0.02 * (seed % 5)), cy = height * 0.48;
  const double rx = width * 0.22, ry = height * 0.2;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double u = (x - cx) / rx, v = (y - cy) / ry, r2 = u * u + v * v;
      if (r2 > 1) continue;
      const size_t i = static_cast<size_t>(y) * width + x;
      map.mean_epe[i] = static_cast<float>(4 + 3 * std::sin(0.03 * x + seed) * std::cos(0.02 * y) +
                                           2 * r2 + 0.3 * ((x * 7 + y * 13) % 5));
      map.windows[i] = 30;
      shade[i] = static_cast<float>(0.2 + 0.8 * std::sqrt(1 - r2));
    }
  }
  SyntheticFrame frame;
  const std::vector<uint8_t> png = EncodeErrorMapPng(map, 8.0);
  frame.map_png.assign(png.begin(), png.end());
  const std::vector<uint8_t> gt = EncodeShadingPng(shade, width, height);
  frame.gt_png.assign(gt.begin(), gt.end());
  frame.face_box = PixelBox{static_cast<int>(cx - rx), static_cast<int>(cy - ry),
                            static_cast<int>(cx + rx) + 1, static_cast<int>(cy + ry) + 1};
  return frame;
}

std::vector<EntryResult> MakeResults(int sequences, int entries, int frames, int width,
                                     int height) {
  // One map per (sequence, frame), shared by the entries: the writer crops every tile anyway,
  // and 86 x 2 distinct images are as many as a real run's GT has.
  std::vector<std::vector<SyntheticFrame>> maps(sequences);
  for (int s = 0; s < sequences; ++s) {
    for (int f = 0; f < frames; ++f) maps[s].push_back(MakeFrame(width, height, s * 7 + f));
  }
  std::vector<EntryResult> results;
  for (int e = 0; e < entries; ++e) {
    EntryResult entry;
    entry.benchmark = "multiface-scale";
    const int method = e / 2;
    const bool smoothed = e % 2 == 1;
    const std::string folder = fmt::format("method{:02d}", method);
    entry.method = MethodInfo{fmt::format("Method {:02d}", method),
                              method < 4 ? "single-image" : "sequence",
                              "perspective",
                              folder,
                              smoothed ? folder + "_smoothed" : folder,
                              smoothed ? 1.0 : 0.0};
    if (smoothed) entry.method.category = "sequence";
    entry.config.num_windows = 30;
    entry.config.cd_every = 10;
    entry.config.heatmap_max = 8;
    for (int f = 0; f < frames; ++f) entry.config.heatmap_frames.push_back(30 * f);
    entry.config.tool_version = "bench";
    entry.region_names = kRegions;
    for (int s = 0; s < sequences; ++s) {
      SequenceResult sequence;
      sequence.id =
          fmt::format("m--2019{:04d}--GHS--E{:03d}_expression--4000{:02d}", s / 6, s % 30, s % 40);
      sequence.num_frames = 150;
      sequence.segment = fmt::format("E{:03d}", s % 30);
      sequence.view = SequenceView{-60.0 + 120.0 * (s % 9) / 8, -20.0 + 10.0 * (s % 5)};
      for (size_t r = 0; r < kRegions.size(); ++r) {
        RegionResult region;
        region.name = kRegions[r];
        const double base = 1.5 + 0.2 * e + 0.1 * r + 0.05 * (s % 11);
        for (int h = 1; h <= 30; ++h) region.ssme_h.push_back(base * (0.4 + 0.03 * h));
        region.ssme = base;
        region.windows_used = 30;
        region.counts_per_h.assign(30, 120);
        region.coverage = 0.95;
        region.cd = CdStats{0.5 + 0.05 * e, 0.45, 0.2, 7306 * 15};
        sequence.regions.push_back(std::move(region));
      }
      for (int f = 0; f < frames; ++f) {
        ErrorMapImage image;
        image.frame_index = 30 * f;
        image.frame = fmt::format("{:06d}", 100 + 30 * f);
        image.png = maps[s][f].map_png;
        image.gt_png = maps[s][f].gt_png;
        image.face_box = maps[s][f].face_box;
        image.vmax = 8;
        image.valid_pixels = 1;
        image.file =
            fmt::format("error_maps/{}/{}_{}.png", entry.method.id, sequence.id, image.frame);
        sequence.error_maps.push_back(std::move(image));
      }
      entry.sequences.push_back(std::move(sequence));
    }
    entry.summary = AggregateSequences(entry.sequences, entry.region_names, 30);
    results.push_back(std::move(entry));
  }
  return results;
}

std::string FindChromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (std::system(fmt::format("command -v {} > /dev/null 2>&1", name).c_str()) == 0) return name;
  }
  return "";
}

size_t FolderBytes(const fs::path& dir) {
  size_t bytes = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) bytes += entry.file_size();
  }
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  UsePassiveOpenMpWaitPolicy(argv);  // as ssme_eval: the map grids are built on OpenMP threads
  CLI::App app{"The report at full-benchmark scale: write time, sizes, Chromium load time"};
  int sequences = 86, entries = 15, width = 1334, height = 2048, frames = 2;
  std::string out = (fs::temp_directory_path() / "ssme_bench_report").string();
  bool keep = false;
  app.add_option("--sequences", sequences)->check(CLI::Range(1, 1000));
  app.add_option("--entries", entries)->check(CLI::Range(1, 100));
  app.add_option("--map-width", width)->check(CLI::Range(16, 16384));
  app.add_option("--map-height", height)->check(CLI::Range(16, 16384));
  app.add_option("--frames", frames)->check(CLI::Range(1, 10));
  app.add_option("--out", out, "output folder (emptied first)");
  app.add_flag("--keep", keep, "keep the output folder");
  CLI11_PARSE(app, argc, argv);

  auto clock = Clock::now();
  const std::vector<EntryResult> results = MakeResults(sequences, entries, frames, width, height);
  fmt::print(
      "synthetic results: {} sequences x {} entries, {} map frames of {} x {} px: {:.1f} s\n",
      sequences, entries, frames, width, height, SecondsSince(clock));
  fs::remove_all(out);
  clock = Clock::now();
  const OutputFiles files = WriteOutputs(out, results, /*write_results=*/false);
  const double write_seconds = SecondsSince(clock);
  const size_t html_bytes = fs::file_size(files.html);
  fmt::print("write leaderboard, tables, report.html and figures/: {:.1f} s\n", write_seconds);
  fmt::print("report.html: {:.2f} MB (target <= 25 MB)\n", html_bytes / 1e6);
  fmt::print("figures/: {} files, {:.1f} MB (maps/: {:.1f} MB)\n", files.figures.size(),
             FolderBytes(fs::path(out) / "figures") / 1e6,
             FolderBytes(fs::path(out) / "figures" / "maps") / 1e6);

  const std::string browser = FindChromium();
  if (browser.empty()) {
    fmt::print("chromium: not installed, no load time (apt-get install chromium)\n");
  } else {
    // The page records its own time from navigation start to the end of the load event.
    std::string html = ReadFileToString(files.html);
    html.insert(html.rfind("</body>"),
                "<script>window.addEventListener('load',function(){setTimeout(function(){"
                "var t=performance.getEntriesByType('navigation')[0];"
                "document.body.dataset.loadMs=Math.round(t.loadEventEnd||performance.now());"
                "},0);});</script>");
    const fs::path timed = fs::path(out) / "report_timed.html";
    WriteFileAtomic(timed.string(), html);
    const fs::path dom = fs::path(out) / "dom.html";
    const std::string command = fmt::format(
        "timeout 120 {} --headless --no-sandbox --disable-gpu --disable-background-networking "
        "--no-first-run --disable-component-update --disable-sync --disable-dev-shm-usage "
        "--user-data-dir={} --window-size=1280,1600 --dump-dom file://{} > {} 2> /dev/null",
        browser, (fs::path(out) / "profile").string(), timed.string(), dom.string());
    for (int run = 0; run < 3; ++run) {
      clock = Clock::now();
      const int status = std::system(command.c_str());
      const double seconds = SecondsSince(clock);
      const std::string text = ReadFileToString(dom.string());
      const size_t at = text.find("data-load-ms=\"");
      const std::string page =
          at == std::string::npos ? "?" : text.substr(at + 14, text.find('"', at + 14) - at - 14);
      fmt::print(
          "chromium --headless --dump-dom run {}: {:.2f} s wall (exit {}), page load {} ms "
          "(target <= 5 s)\n",
          run + 1, seconds, status, page);
    }
  }
  if (!keep) fs::remove_all(out);
  return 0;
}
