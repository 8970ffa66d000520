#pragma once

// The report's figures as SVG (protocol 5.18): shown inside report.html and written beside it as
// standalone files for papers (each with its own style and fonts, no script, images as data URIs):
//   figures/table2.svg              the paper's Table 2 (tables.h's layout and bold rule)
//   figures/ssme_h_<region>.svg     SSME_h over h, one panel per category on one y range (Fig. 4)
//   figures/maps/<sequence>.svg     the error-map grid of a sequence (Fig. 5): a row per map frame,
//                                   the GT render first, then the entries in leaderboard order,
//                                   every tile cropped to the GT face's box, row and column labels
//                                   and the colour bar of the TURBO scale
// Entries are drawn in one colour per method name, so a method and its smoothed entry share it;
// the smoothed entry's lines are dashed and its fills lighter.

#include <map>
#include <string>
#include <vector>

#include "reports/leaderboard.h"

namespace ssme {

struct EntryStyle {
  std::string colour;   // "#rrggbb"
  bool dashed = false;  // a smoothed entry (temporal_sigma > 0)
};

// Per entry id: Tableau 10 colours by the sorted order of the method names.
std::map<std::string, EntryStyle> EntryStyles(const Leaderboard& leaderboard);

// The entry's display name: the method name, "<name> (smoothed)" for a smoothed entry.
std::string EntryLabel(const EntryResult& entry);

// stroke-dasharray attribute (with a leading space) for a dashed style, "" otherwise.
std::string DashAttribute(const EntryStyle& style);

// The CSS rules of the figures' classes (axis, grid, title, ...): inside report.html's style and
// in every standalone file.
extern const char* const kFigureStyle;

// SSME_h over h for `region`: one panel (<svg class="curve">) per category side by side, on the
// y range of the region's largest SSME_h over both, and a legend (line styles) below.
std::string CurveFigureSvg(const Leaderboard& leaderboard, const std::string& region,
                           const std::map<std::string, EntryStyle>& styles);

// Table 2 as SVG text: the columns, cells, bold and marks of BuildTableLayout, the note on marked
// values.
std::string Table2Svg(const Leaderboard& leaderboard);

// Tiles of a map grid: the crop of every map and GT render, at most this many pixels along the
// longer side (area-averaged below it; error_maps/ keeps the full maps).
inline constexpr int kMapTileMaxSide = 320;

struct MapGrid {
  std::string sequence;
  size_t maps = 0;  // error-map tiles (without the GT's)
  std::string svg;
};

// One grid per sequence with error maps, in order of first appearance in the leaderboard.
std::vector<MapGrid> MapGrids(const Leaderboard& leaderboard);

// The file of a standalone figure: an XML declaration, then the SVG with kFigureStyle inside.
std::string StandaloneSvg(const std::string& svg);

// File names under figures/ for a region's curves and a sequence's map grid: the name itself when
// it is a safe file name (io/file_io.h), else its index.
std::string CurveFigureFile(const std::string& region, size_t index);
std::string MapGridFile(const std::string& sequence, size_t index);

// figures/gt/<sequence id>_<frame>.png: the GT render of a map frame with its face box
// (io/error_export.h, EncodeGtRenderPng), kept beside the report so that a report rebuilt from
// results files (ssme_eval leaderboard) draws and crops its grids as the run's report did.
std::string GtRenderFile(const std::string& sequence, const std::string& frame);

// One file per (sequence, frame) whose maps carry a GT render (the first entry's, in leaderboard
// order; every entry of a run has the same).
std::vector<std::pair<std::string, std::string>> GtRenderFiles(const Leaderboard& leaderboard);

}  // namespace ssme
