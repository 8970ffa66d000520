#pragma once

// The HTML report (issue 7.2): one self-contained file (inline CSS, SVG, a few lines of inline JS,
// PNGs as data: URIs; no network access):
//   * the leaderboard table, sortable by clicking a header (numeric cells carry data-v; nulls sort
//     last in either direction), null cells "-" with the reason as a tooltip;
//   * SSME_h over h = 1..N_H per region, one panel per category (the paper's Fig. 4), inline SVG
//     with axes, ticks, labels and a legend, one colour per entry;
//   * per-region comparison: grouped bar charts of SSME-bar and CD per region;
//   * coverage per entry and region, missing frames and unmatched files per sequence;
//   * the error-map images of the frames chosen with --heatmaps (the paper's Fig. 5).
// Every string from input files (method names, ids, frame names, file names, reasons) is escaped.

#include <string>

#include "reports/leaderboard.h"

namespace ssme {

// Escapes & < > " ' for text and attribute values.
std::string HtmlEscape(const std::string& text);

std::string HtmlReport(const Leaderboard& leaderboard);

// Tick values for an axis over [0, max_value]: multiples of 1, 2 or 5 times a power of ten, about
// `target` of them, the last >= max_value. max_value <= 0 gives {0, 1}.
std::vector<double> NiceTicks(double max_value, int target);

}  // namespace ssme
