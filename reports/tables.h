#pragma once

// Paper-style tables (the FlowFace paper's Table 2): one row per method (name and folder, so a
// single-image method and its "_smoothed" entry share a row), one block of columns per category
// (single-image first, then sequence), each block with CD (mm) and SSME (px) for the regions in
// the paper's order face, mouth, nose, eyes, ears (then any other region of the topology).
// Values have two decimals; null is "-"; the best (lowest) value of each column, compared at the
// displayed precision, is bold. Rows follow the leaderboard order (first appearance).

#include <optional>
#include <string>
#include <vector>

#include "reports/leaderboard.h"

namespace ssme {

// Regions in table order: face, mouth, nose, eyes, ears (those present), then the rest in the
// topology's order.
std::vector<std::string> TableRegionOrder(const std::vector<std::string>& regions);

// One cell per (block, metric, region) of the table, shared by both renderers.
struct TableLayout {
  struct Column {
    std::string category;
    bool is_cd = false;  // CD (mm) or SSME (px)
    std::string region;
  };
  struct Row {
    std::string method;
    std::vector<std::string> cells;  // "-" or the value with two decimals
    std::vector<bool> best;
    // The value averages fewer sequences than the entry has (protocol 4 leaves out those without
    // one: coverage below min_coverage, ...): the tables mark it, so that a rank won on an
    // easier subset shows.
    std::vector<bool> partial;
    // The value's 95% bootstrap interval "[lo, hi]" (protocol 8.2), "" without one; printed
    // with TableOptions::intervals only.
    std::vector<std::string> intervals;
  };
  std::vector<Column> columns;
  std::vector<Row> rows;
};

TableLayout BuildTableLayout(const Leaderboard& leaderboard);

// A value as the tables print it: two decimals.
std::string TableValue(double value);

// The bold rule of the tables (protocol 5.18), shared by every table that marks the best value
// (Markdown, LaTeX, the SVG Table 2 and the HTML leaderboard): per value of one column, whether it
// is the column's lowest, compared at the displayed precision (TableValue), so that every value
// that prints the same as the best is bold too; a null is never bold.
std::vector<bool> BestCells(const std::vector<std::optional<double>>& column);
bool AnyPartial(const TableLayout& layout);

// How many sequences a summary value averages: its CD's (cd) or its SSME's. The tables mark a
// value when this is below the entry's sequence count.
size_t SequencesAveraged(const RegionResult& region, bool cd);

// What the mark on a partial value means (Markdown and HTML; LaTeX writes $^\dagger$).
inline constexpr const char* kPartialMark = "†";
inline constexpr const char* kPartialNote =
    "averaged over fewer than all sequences: the summary (docs/protocol.md 4.2) leaves out the "
    "sequences without a value "
    "(coverage below min_coverage, no CD frame), so it may rest on easier ones; "
    "results/<entry>.json has the values per sequence.";

struct TableOptions {
  // --ci: each value followed by its bootstrap interval, "2.50 [2.41, 2.63]", and a note.
  bool intervals = false;
};

inline constexpr const char* kIntervalNote =
    "[lo, hi]: 95% bootstrap percentile interval of the value, resampling sequences (2000 "
    "resamples, fixed seed; docs/protocol.md 8.2).";

std::string MarkdownTable(const Leaderboard& leaderboard, const TableOptions& options = {});
std::string LatexTable(const Leaderboard& leaderboard, const TableOptions& options = {});

// The caption of a category block ("No temporal information sharing (single image)", ...).
std::string CategoryTitle(const std::string& category);

// LaTeX text escaping of & % $ # _ { } ~ ^ \ (and control characters dropped).
std::string LatexEscape(const std::string& text);
// Markdown table-cell escaping: | \ ` * _ [ ] < > and line breaks.
std::string MarkdownEscape(const std::string& text);

}  // namespace ssme
