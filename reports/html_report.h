#pragma once

// The HTML report (protocol 5.18): report.html, self-contained (inline CSS, SVG, a few lines of
// inline JS, PNGs as data: URIs; no network access), and the standalone SVG figures beside it
// (reports/figures.h):
//   * the leaderboard table, sortable by clicking a header (numeric cells carry data-v; nulls sort
//     last in either direction), null cells "-" with the reason as a tooltip, the best value of
//     each column within its category in bold by the tables' rule (tables.h, BestCells);
//   * SSME_h over h = 1..N_H per region, one panel per category on one y range (the paper's
//     Fig. 4), a method and its smoothed entry in one colour, the smoothed entry dashed;
//   * per-region comparison: grouped bar charts of SSME-bar and CD per region;
//   * the statistics of protocol 8: each summary value's bootstrap interval in the leaderboard,
//     a mark on adjacent ranks whose paired difference is not significant, box plots of the
//     per-sequence values, the adjacent-rank comparisons, and the rank region's SSME-bar by view
//     yaw, view pitch and segment;
//   * coverage per entry and region, missing frames and unmatched files per sequence;
//   * the error-map grids of the frames chosen with --heatmaps (the paper's Fig. 5): embedded
//     while all of them together take at most kInlineMapBytes, else one link per sequence to its
//     figures/maps/<sequence>.svg, so that the report of a full benchmark stays small.
// Every string from input files (method names, ids, frame names, file names, reasons) is escaped.

#include <cstddef>
#include <string>
#include <vector>

#include "reports/leaderboard.h"
#include "reports/svg_plot.h"

namespace ssme {

inline constexpr size_t kInlineMapBytes = size_t{8} << 20;

// A file of the report other than report.html; `path` relative to the output folder.
struct ReportFile {
  std::string path;
  std::string content;
};

struct HtmlReportFiles {
  std::string html;  // report.html
  // figures/table2.svg, figures/ssme_h_*.svg, figures/gt/*.png, figures/maps/*.svg
  std::vector<ReportFile> figures;
};

HtmlReportFiles BuildHtmlReport(const Leaderboard& leaderboard);

// BuildHtmlReport's report.html alone.
std::string HtmlReport(const Leaderboard& leaderboard);

}  // namespace ssme
