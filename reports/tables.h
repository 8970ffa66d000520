#pragma once

// Paper-style tables (the FlowFace paper's Table 2): one row per method (name and folder, so a
// single-image method and its "_smoothed" entry share a row), one block of columns per category
// (single-image first, then sequence), each block with CD (mm) and SSME (px) for the regions in
// the paper's order face, mouth, nose, eyes, ears (then any other region of the topology).
// Values have two decimals; null is "-"; the best (lowest) value of each column, compared at the
// displayed precision, is bold. Rows follow the leaderboard order (first appearance).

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
    // The value averages fewer sequences than the entry has (SPEC 4 leaves out those without
    // one: coverage below min_coverage, ...): the tables mark it, so that a rank won on an
    // easier subset shows.
    std::vector<bool> partial;
  };
  std::vector<Column> columns;
  std::vector<Row> rows;
};

TableLayout BuildTableLayout(const Leaderboard& leaderboard);
bool AnyPartial(const TableLayout& layout);

// How many sequences a summary value averages: its CD's (cd) or its SSME's. The tables mark a
// value when this is below the entry's sequence count.
size_t SequencesAveraged(const RegionResult& region, bool cd);

// What the mark on a partial value means (Markdown and HTML; LaTeX writes $^\dagger$).
inline constexpr const char* kPartialMark = "†";
inline constexpr const char* kPartialNote =
    "averaged over fewer than all sequences: SPEC 4 leaves out the sequences without a value "
    "(coverage below min_coverage, no CD frame), so it may rest on easier ones; "
    "results/<entry>.json has the values per sequence.";

std::string MarkdownTable(const Leaderboard& leaderboard);
std::string LatexTable(const Leaderboard& leaderboard);

// The caption of a category block ("No temporal information sharing (single image)", ...).
std::string CategoryTitle(const std::string& category);

// LaTeX text escaping of & % $ # _ { } ~ ^ \ (and control characters dropped).
std::string LatexEscape(const std::string& text);
// Markdown table-cell escaping: | \ ` * _ [ ] < > and line breaks.
std::string MarkdownEscape(const std::string& text);

}  // namespace ssme
