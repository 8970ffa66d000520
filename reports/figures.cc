#include "reports/figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <set>

#include "benchmark/result_codec.h"
#include "io/error_export.h"
#include "io/file_io.h"
#include "reports/svg_plot.h"
#include "reports/tables.h"

namespace ssme {
namespace {

// Tableau 10: distinct, print-friendly colours.
constexpr const char* kFigurePalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                          "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string FigureNum(double value) { return fmt::format("{:.2f}", value); }

// The width of `text` in 11 px sans-serif, roughly: SVG has no text measurement before layout,
// and the figures must lay out without a browser.
double TextWidth(const std::string& text, double font_px = 11) {
  size_t glyphs = 0;
  for (unsigned char c : text) glyphs += (c & 0xc0) != 0x80;  // UTF-8 lead bytes
  return glyphs * font_px * 0.58;
}

// A legend drawn in SVG (standalone figures have no HTML around them): a short line sample per
// entry in its colour and dash, items flowing into rows of `width`. Returns the height used.
double SvgLegend(const std::vector<const EntryResult*>& entries,
                 const std::map<std::string, EntryStyle>& styles, double x0, double y0,
                 double width, std::string* out) {
  double x = x0, y = y0 + 12;
  for (const EntryResult* entry : entries) {
    const EntryStyle& style = styles.at(entry->method.id);
    const std::string label = EntryLabel(*entry);
    const double item = 30 + TextWidth(label) + 16;
    if (x > x0 && x + item > x0 + width) {
      x = x0;
      y += 16;
    }
    *out += fmt::format(
        "<g class=\"legend-item\" data-entry=\"{}\"><line x1=\"{:.1f}\" y1=\"{:.1f}\" "
        "x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"2\"{}/>",
        HtmlEscape(entry->method.id), x, y - 4, x + 24, y - 4, style.colour, DashAttribute(style));
    *out += SvgText(x + 30, y, label) + "</g>";
    x += item;
  }
  return y - y0 + 8;
}

// One panel of SSME_h over h (the entries of one category) inside a figure, at (x, y).
std::string CurvePanelSvg(const std::vector<const EntryResult*>& entries,
                          const std::string& category, const std::string& region, int num_windows,
                          const std::vector<double>& y_ticks,
                          const std::map<std::string, EntryStyle>& styles, double x, double y) {
  PlotFrame f;
  std::vector<double> x_ticks;
  // h is an integer: integer ticks only.
  const double x_step = std::max(1.0, std::round(NiceTicks(num_windows, 6)[1]));
  for (double h = x_step; h <= num_windows + 1e-9; h += x_step) x_ticks.push_back(h);
  if (x_ticks.empty() || x_ticks.front() != 1) x_ticks.insert(x_ticks.begin(), 1);
  std::string out = fmt::format(
      "<svg class=\"curve\" data-region=\"{}\" data-category=\"{}\" x=\"{:g}\" y=\"{:g}\" "
      "width=\"{:g}\" height=\"{:g}\" viewBox=\"0 0 {:g} {:g}\">",
      HtmlEscape(region), HtmlEscape(category), x, y, f.width, f.height, f.width, f.height);
  out += SvgAxes(f, x_ticks, num_windows, y_ticks, "frame horizon h", "SSME_h (px)",
                 fmt::format("{} — {}", region, CategoryTitle(category)));
  for (const EntryResult* entry : entries) {
    const EntryStyle& style = styles.at(entry->method.id);
    const RegionResult* r = FindRegion(*entry, region);
    if (!r) continue;
    // One polyline per run of defined values (a null breaks the curve).
    std::string points;
    auto flush = [&]() {
      if (!points.empty()) {
        out += fmt::format(
            "<polyline class=\"series\" data-entry=\"{}\" fill=\"none\" stroke=\"{}\" "
            "stroke-width=\"2\"{} points=\"{}\"/>",
            HtmlEscape(entry->method.id), style.colour, DashAttribute(style), points);
      }
      points.clear();
    };
    for (size_t h = 0; h < r->ssme_h.size(); ++h) {
      if (!r->ssme_h[h]) {
        flush();
        continue;
      }
      const double px = f.x0() + (f.x1() - f.x0()) * (h + 1) / num_windows;
      const double py = f.y0() - (f.y0() - f.y1()) * *r->ssme_h[h] / y_ticks.back();
      points += fmt::format("{}{:.1f},{:.1f}", points.empty() ? "" : " ", px, py);
      if (r->ssme_h.size() == 1) {
        out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>", px, py,
                           style.colour);
      }
    }
    flush();
  }
  return out + "</svg>";
}

// Splits `text` into lines of at most `width` characters at spaces.
std::vector<std::string> WrapWords(const std::string& text, size_t width) {
  std::vector<std::string> lines(1);
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(start, end - start);
    if (!lines.back().empty() && lines.back().size() + 1 + word.size() > width)
      lines.emplace_back();
    lines.back() += (lines.back().empty() ? "" : " ") + word;
    start = end + 1;
  }
  return lines;
}

// --- Map grids ---

struct GridTile {
  const EntryResult* entry = nullptr;
  const ErrorMapImage* map = nullptr;
};

struct GridRow {
  int frame_index = 0;
  std::string frame;
  std::vector<GridTile> tiles;  // one per grid column of entries, map nullptr where none
  const ErrorMapImage* gt = nullptr;
  std::optional<PixelBox> box;  // the crop: the GT face's box, padded
  std::string box_source;       // what the box is, for the figure's note
};

// The GT render of a row and its crop: the GT face's box (protocol 2.11) grown by 6% of its
// longer side on every side, clipped to the image; without a recorded box (a results file read
// without figures/gt/), the box of the pixels defined in any of the row's maps, else the whole
// image. Every entry of a run has the same GT render and box: the first one recorded is taken.
void ChooseRowBox(GridRow* row) {
  std::optional<PngContent> image;
  std::optional<PixelBox> box;
  for (const GridTile& tile : row->tiles) {
    if (!tile.map) continue;
    if (!row->gt && !tile.map->gt_png.empty()) row->gt = tile.map;
    if (!box && tile.map->face_box) box = tile.map->face_box;
  }
  PixelBox defined{0, 0, 0, 0};
  for (const GridTile& tile : row->tiles) {
    if (!tile.map) continue;
    const std::optional<PngContent> content = InspectPng(tile.map->png);
    if (!content) continue;
    if (!image) image = content;
    if (content->non_black) {
      const PixelBox& b = *content->non_black;
      defined = defined.Empty() ? b
                                : PixelBox{std::min(defined.x0, b.x0), std::min(defined.y0, b.y0),
                                           std::max(defined.x1, b.x1), std::max(defined.y1, b.y1)};
    }
    if (box) break;  // the size is all that is needed
  }
  if (!image && row->gt) image = InspectPng(row->gt->gt_png);  // the GT's size will do
  if (!image) return;                                          // nothing decodes: the tiles say so
  row->box_source = "the GT face's box";
  if (!box) {
    box = defined.Empty() ? PixelBox{0, 0, image->width, image->height} : defined;
    row->box_source = defined.Empty() ? "the whole image"
                                      : "the pixels defined in any map (no GT render recorded)";
  }
  const int pad = static_cast<int>(std::ceil(0.06 * std::max(box->Width(), box->Height())));
  row->box =
      PixelBox{std::max(0, box->x0 - pad), std::max(0, box->y0 - pad),
               std::min(image->width, box->x1 + pad), std::min(image->height, box->y1 + pad)};
}

std::string TileImage(const std::string& png, const PixelBox& box, double x, double y, double w,
                      double h, const std::string& attrs) {
  const std::optional<std::string> tile = CropPngTile(png, box, kMapTileMaxSide);
  if (!tile) return "";
  return fmt::format(
      "<image {} x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
      "preserveAspectRatio=\"none\" xlink:href=\"data:image/png;base64,{}\"/>",
      attrs, x, y, w, h, Base64Encode(*tile));
}

// `text` centred on a tile, wrapped to its width.
std::string TileText(double x, double y, double w, double h, const std::string& text,
                     const std::string& cls) {
  std::string out;
  const std::vector<std::string> lines = WrapWords(text, static_cast<size_t>(std::max(w / 6, 8.0)));
  for (size_t i = 0; i < lines.size(); ++i) {
    out += SvgText(x + w / 2, y + h / 2 + 13 * (i - (lines.size() - 1) / 2.0), lines[i],
                   "text-anchor=\"middle\" class=\"" + cls + "\"");
  }
  return out;
}

std::string TilePlaceholder(double x, double y, double w, double h, const std::string& text) {
  return fmt::format(
             "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"#eee\" "
             "stroke=\"#ccc\"/>",
             x, y, w, h) +
         TileText(x, y, w, h, text, "placeholder");
}

// The TURBO scale as a 256 x 1 PNG strip, drawn by the same code as the maps.
std::string ColourStripBase64() {
  ErrorMap strip;
  strip.width = 256;
  strip.height = 1;
  for (int i = 0; i < strip.width; ++i) strip.mean_epe.push_back(static_cast<float>(i / 255.0));
  strip.windows.assign(strip.width, 1);
  const std::vector<uint8_t> png = EncodeErrorMapPng(strip, 1.0);
  return Base64Encode(std::string(png.begin(), png.end()));
}

MapGrid BuildMapGrid(const std::string& sequence, std::vector<GridRow> rows,
                     const std::vector<const EntryResult*>& columns, const std::string& strip) {
  MapGrid grid;
  grid.sequence = sequence;
  std::set<double> scales;
  bool fixed_scale = true;
  for (GridRow& row : rows) {
    ChooseRowBox(&row);
    for (const GridTile& tile : row.tiles) {
      if (!tile.map) continue;
      ++grid.maps;
      if (tile.map->valid_pixels != 0) scales.insert(tile.map->vmax);  // else a placeholder
      fixed_scale = fixed_scale && tile.entry->config.heatmap_max > 0;
    }
  }
  const bool shared = scales.size() <= 1;
  // Tile size: at most 150 x 200 display px, the crop's aspect kept; a column is as wide as its
  // widest tile.
  const double kTileH = 150, kTileW = 200, kGap = 6, kLeft = 118, kTop = 52;
  const double label_height = shared ? 0 : 14;
  double column_width = 60;
  std::vector<std::pair<double, double>> sizes;
  for (const GridRow& row : rows) {
    double w = 110, h = kTileH;
    if (row.box) {
      const double s = std::min(kTileH / row.box->Height(), kTileW / row.box->Width());
      w = row.box->Width() * s;
      h = row.box->Height() * s;
    }
    sizes.emplace_back(w, h);
    column_width = std::max(column_width, w);
  }
  for (const EntryResult* entry : columns) {
    column_width = std::max(column_width, std::min(TextWidth(EntryLabel(*entry)), 160.0));
  }
  const double width = kLeft + (columns.size() + 1) * (column_width + kGap) + 8;
  double height = kTop;
  for (const auto& size : sizes) height += size.second + label_height + kGap;
  const double bar_y = height + 8;
  height = bar_y + 44;
  std::string& out = grid.svg;
  out = fmt::format(
      "<svg class=\"map-grid\" data-sequence=\"{}\" width=\"{:.0f}\" height=\"{:.0f}\" "
      "viewBox=\"0 0 {:.0f} {:.0f}\" xmlns=\"http://www.w3.org/2000/svg\" "
      "xmlns:xlink=\"http://www.w3.org/1999/xlink\" role=\"img\">",
      HtmlEscape(sequence), width, height, width, height);
  out += fmt::format("<rect width=\"{:.0f}\" height=\"{:.0f}\" fill=\"#fff\"/>", width, height);
  out += SvgText(8, 16, sequence, "class=\"title\"");
  // Column labels: "GT", then the entries (a smoothed entry's "(smoothed)" on a second line).
  auto column_x = [&](size_t c) { return kLeft + c * (column_width + kGap); };
  out += SvgText(column_x(0) + column_width / 2, kTop - 8, "GT",
                 "text-anchor=\"middle\" class=\"col-label\"");
  for (size_t c = 0; c < columns.size(); ++c) {
    const double cx = column_x(c + 1) + column_width / 2;
    const bool smoothed = columns[c]->method.temporal_sigma > 0;
    out += SvgText(cx, kTop - (smoothed ? 21 : 8), columns[c]->method.name,
                   fmt::format("text-anchor=\"middle\" class=\"col-label\" data-entry=\"{}\"",
                               HtmlEscape(columns[c]->method.id)));
    if (smoothed) {
      out += SvgText(cx, kTop - 8, "(smoothed)", "text-anchor=\"middle\" class=\"col-label\"");
    }
  }
  double y = kTop;
  for (size_t r = 0; r < rows.size(); ++r) {
    const GridRow& row = rows[r];
    const auto [w, h] = sizes[r];
    out += SvgText(8, y + h / 2 - 4, "frame " + row.frame, "class=\"row-label\"");
    out +=
        SvgText(8, y + h / 2 + 10, fmt::format("t = {}", row.frame_index), "class=\"row-label\"");
    auto tile_x = [&](size_t c) { return column_x(c) + (column_width - w) / 2; };
    std::string gt_image;
    if (row.gt && row.box) {
      gt_image = TileImage(row.gt->gt_png, *row.box, tile_x(0), y, w, h, "class=\"tile gt\"");
    }
    out += !gt_image.empty() ? gt_image
                             : TilePlaceholder(tile_x(0), y, w, h,
                                               "GT render not recorded (results files carry none)");
    for (size_t c = 0; c < row.tiles.size(); ++c) {
      const GridTile& tile = row.tiles[c];
      const double x = tile_x(c + 1);
      if (!tile.map) {
        out += TilePlaceholder(x, y, w, h, "no map");
        continue;
      }
      const std::string image = row.box ? TileImage(tile.map->png, *row.box, x, y, w, h,
                                                    fmt::format("class=\"tile\" data-entry=\"{}\"",
                                                                HtmlEscape(tile.entry->method.id)))
                                        : "";
      if (image.empty()) {
        out += TilePlaceholder(x, y, w, h, "image not available: " + tile.map->file);
        continue;
      }
      out += image;
      if (tile.map->valid_pixels == 0) {
        out += TileText(x, y, w, h, "no window at this frame", "on-black");
      }
      if (!shared) {
        out += SvgText(
            x + w / 2, y + h + 11,
            tile.map->valid_pixels == 0 ? "all black" : "0 to " + FigureNum(tile.map->vmax) + " px",
            "text-anchor=\"middle\" class=\"tile-scale\"");
      }
    }
    y += h + label_height + kGap;
  }
  // The colour bar and what the tiles show.
  out += fmt::format(
      "<image class=\"colourbar\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"256\" height=\"12\" "
      "preserveAspectRatio=\"none\" xlink:href=\"data:image/png;base64,{}\"/>",
      kLeft, bar_y, strip);
  out += SvgText(kLeft - 4, bar_y + 10, "0", "text-anchor=\"end\"");
  out += SvgText(kLeft + 260, bar_y + 10,
                 scales.empty() ? "-"
                 : shared       ? FigureNum(*scales.begin()) + " px" +
                                (fixed_scale ? " (--heatmap-max; larger saturate)" : "")
                          : "each map's own top (under it)");
  std::string box_note;
  for (const GridRow& row : rows) {
    if (!row.box_source.empty() && box_note.find(row.box_source) == std::string::npos) {
      box_note += (box_note.empty() ? "" : "; ") + row.box_source;
    }
  }
  out += SvgText(8, bar_y + 28,
                 fmt::format("TURBO: mean over h of |f - f'| per pixel; black: not in the valid "
                             "set. Tiles cropped to {}.{}",
                             box_note.empty() ? "nothing (no map decodes)" : box_note,
                             shared ? ""
                                    : " These maps do not share one colour scale: run ssme_eval "
                                      "with --heatmap-max PX for one scale."),
                 "class=\"note\"");
  out += "</svg>";
  return grid;
}

}  // namespace

const char* const kFigureStyle =
    "svg{font-family:sans-serif}svg text{font-size:11px;fill:#222}svg .title{font-size:12px;"
    "font-weight:bold}.axis{stroke:#333}.grid{stroke:#e4e4e4}.rule{stroke:#333}"
    ".sep{stroke:#bbb}text.best{font-weight:bold}text.note,text.tile-scale{font-size:10px;"
    "fill:#555}text.on-black{fill:#fff;font-size:10px}text.placeholder{font-size:10px;fill:#666}"
    "text.col-label,text.row-label{font-size:11px}";

std::map<std::string, EntryStyle> EntryStyles(const Leaderboard& board) {
  std::set<std::string> names;
  for (const LeaderboardRow& row : board.rows) names.insert(row.entry->method.name);
  std::map<std::string, EntryStyle> styles;
  for (const LeaderboardRow& row : board.rows) {
    const size_t index = std::distance(names.begin(), names.find(row.entry->method.name));
    styles[row.entry->method.id] = {kFigurePalette[index % 10],
                                    row.entry->method.temporal_sigma > 0};
  }
  return styles;
}

std::string EntryLabel(const EntryResult& entry) {
  return entry.method.temporal_sigma > 0 ? entry.method.name + " (smoothed)" : entry.method.name;
}

std::string DashAttribute(const EntryStyle& style) {
  return style.dashed ? " stroke-dasharray=\"6 3\"" : "";
}

std::string CurveFigureSvg(const Leaderboard& board, const std::string& region,
                           const std::map<std::string, EntryStyle>& styles) {
  // One y range for the region's panels, so that the categories compare at a glance.
  int num_windows = 1;
  double y_max = 0;
  std::vector<const EntryResult*> all;
  for (const LeaderboardRow& row : board.rows) {
    all.push_back(row.entry);
    num_windows = std::max(num_windows, row.entry->config.num_windows);
    if (const RegionResult* r = FindRegion(*row.entry, region)) {
      for (const std::optional<double>& v : r->ssme_h) {
        if (v) y_max = std::max(y_max, *v);
      }
    }
  }
  const std::vector<double> y_ticks = NiceTicks(y_max, 5);
  const PlotFrame panel;
  const double width = std::max<double>(1, board.categories.size()) * panel.width;
  std::string body;
  for (size_t c = 0; c < board.categories.size(); ++c) {
    std::vector<const EntryResult*> entries;
    for (const EntryResult* entry : all) {
      if (entry->method.category == board.categories[c]) entries.push_back(entry);
    }
    body += CurvePanelSvg(entries, board.categories[c], region, num_windows, y_ticks, styles,
                          c * panel.width, 0);
  }
  const double legend = SvgLegend(all, styles, 10, panel.height, width - 20, &body);
  const double height = panel.height + legend + 4;
  return fmt::format(
             "<svg class=\"curve-figure\" data-region=\"{}\" width=\"{:g}\" height=\"{:.0f}\" "
             "viewBox=\"0 0 {:g} {:.0f}\" xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
             HtmlEscape(region), width, height, width, height) +
         fmt::format("<rect width=\"{:g}\" height=\"{:.0f}\" fill=\"#fff\"/>", width, height) +
         body + "</svg>";
}

std::string Table2Svg(const Leaderboard& board) {
  const TableLayout layout = BuildTableLayout(board);
  const size_t per_block = TableRegionOrder(board.regions).size();
  double method_width = TextWidth("Method") + 16;
  for (const TableLayout::Row& row : layout.rows) {
    method_width = std::max(method_width, TextWidth(row.method) + 16);
  }
  const double kCell = 52, kRow = 18, kHeader = 3 * kRow + 6;
  const double table_width = method_width + layout.columns.size() * kCell;
  std::vector<std::string> notes;
  if (AnyPartial(layout)) {
    for (const std::string& line : WrapWords(std::string(kPartialMark) + " " + kPartialNote,
                                             static_cast<size_t>(table_width / 6.2))) {
      notes.push_back(line);
    }
  }
  const double width = table_width + 16;
  const double rows_bottom = 8 + kHeader + layout.rows.size() * kRow + 6;
  const double height = rows_bottom + 8 + notes.size() * 14 + 4;
  std::string out = fmt::format(
      "<svg class=\"table2\" width=\"{:.0f}\" height=\"{:.0f}\" viewBox=\"0 0 {:.0f} {:.0f}\" "
      "xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
      width, height, width, height);
  out += fmt::format("<rect width=\"{:.0f}\" height=\"{:.0f}\" fill=\"#fff\"/>", width, height);
  const double x0 = 8, y0 = 8;
  auto column_x = [&](size_t c) { return x0 + method_width + c * kCell; };
  auto rule = [&](double y, const char* cls) {
    return fmt::format(
        "<line class=\"{}\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>", cls, x0, y,
        x0 + table_width, y);
  };
  out += rule(y0, "rule");
  // Header: the category blocks, CD / SSME within each, the regions.
  for (size_t b = 0; b < board.categories.size(); ++b) {
    const double bx = column_x(b * 2 * per_block);
    out += SvgText(bx + per_block * kCell, y0 + kRow - 5, CategoryTitle(board.categories[b]),
                   "text-anchor=\"middle\"");
    out += SvgText(bx + per_block * kCell / 2, y0 + 2 * kRow - 5, "CD (mm) ↓",
                   "text-anchor=\"middle\"");
    out += SvgText(bx + per_block * kCell * 1.5, y0 + 2 * kRow - 5, "SSME (px) ↓",
                   "text-anchor=\"middle\"");
  }
  for (size_t c = 0; c < layout.columns.size(); ++c) {
    out += SvgText(column_x(c) + kCell / 2, y0 + 3 * kRow - 5, layout.columns[c].region,
                   "text-anchor=\"middle\"");
    if (c % per_block == 0) {
      const bool block = c % (2 * per_block) == 0;
      out += fmt::format(
          "<line class=\"sep\" x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\"/>",
          column_x(c), y0 + (block ? 0 : kRow), rows_bottom);
    }
  }
  out += SvgText(x0 + 4, y0 + 3 * kRow - 5, "Method");
  out += rule(y0 + kHeader, "rule");
  for (size_t r = 0; r < layout.rows.size(); ++r) {
    const TableLayout::Row& row = layout.rows[r];
    const double y = y0 + kHeader + (r + 1) * kRow - 5;
    out += SvgText(x0 + 4, y, row.method, "class=\"method\"");
    for (size_t c = 0; c < row.cells.size(); ++c) {
      const std::string cell = row.cells[c] + (row.partial[c] ? kPartialMark : "");
      out += SvgText(column_x(c) + kCell - 6, y, cell,
                     row.best[c] ? "text-anchor=\"end\" class=\"best\"" : "text-anchor=\"end\"");
    }
  }
  out += rule(rows_bottom, "rule");
  for (size_t i = 0; i < notes.size(); ++i) {
    out += SvgText(x0, rows_bottom + 16 + i * 14, notes[i], "class=\"note\"");
  }
  return out + "</svg>";
}

std::vector<MapGrid> MapGrids(const Leaderboard& board) {
  // Sequences and their frames in order of first appearance; entries in leaderboard order.
  std::vector<std::string> sequences;
  std::map<std::string, std::vector<std::pair<int, std::string>>> frames;
  std::map<std::string, std::vector<const EntryResult*>> columns;
  std::map<std::tuple<std::string, int, const EntryResult*>, const ErrorMapImage*> maps;
  for (const LeaderboardRow& row : board.rows) {
    for (const SequenceResult& sequence : row.entry->sequences) {
      for (const ErrorMapImage& map : sequence.error_maps) {
        if (!frames.count(sequence.id)) sequences.push_back(sequence.id);
        std::vector<std::pair<int, std::string>>& list = frames[sequence.id];
        if (std::none_of(list.begin(), list.end(),
                         [&](const auto& f) { return f.first == map.frame_index; })) {
          list.emplace_back(map.frame_index, map.frame);
        }
        std::vector<const EntryResult*>& entries = columns[sequence.id];
        if (entries.empty() || entries.back() != row.entry) entries.push_back(row.entry);
        maps[{sequence.id, map.frame_index, row.entry}] = &map;
      }
    }
  }
  std::vector<MapGrid> grids(sequences.size());
  if (sequences.empty()) return grids;
  const std::string strip = ColourStripBase64();
  // Grids are independent: one per thread (decoding and cropping the maps is most of a full
  // benchmark's report time, bench_report). Each lands in its own slot, so the output does not
  // depend on the thread count.
  std::vector<std::exception_ptr> errors(sequences.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (size_t i = 0; i < sequences.size(); ++i) {
    try {
      const std::string& sequence = sequences[i];
      std::vector<GridRow> rows;
      for (const auto& [t, name] : frames.at(sequence)) {
        GridRow row;
        row.frame_index = t;
        row.frame = name;
        for (const EntryResult* entry : columns.at(sequence)) {
          const auto it = maps.find({sequence, t, entry});
          row.tiles.push_back({entry, it == maps.end() ? nullptr : it->second});
        }
        rows.push_back(std::move(row));
      }
      grids[i] = BuildMapGrid(sequence, std::move(rows), columns.at(sequence), strip);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  }
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
  return grids;
}

std::string StandaloneSvg(const std::string& svg) {
  // The style goes in as the root's first child, so the file renders as it does in the report.
  const size_t open_end = svg.find('>');
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + svg.substr(0, open_end + 1) + "<style>" +
         kFigureStyle + "</style>" + svg.substr(open_end + 1) + "\n";
}

std::string CurveFigureFile(const std::string& region, size_t index) {
  return UnsafeFileNameReason(region).empty() ? "figures/ssme_h_" + region + ".svg"
                                              : fmt::format("figures/ssme_h_region{}.svg", index);
}

std::string MapGridFile(const std::string& sequence, size_t index) {
  return UnsafeFileNameReason(sequence).empty() ? "figures/maps/" + sequence + ".svg"
                                                : fmt::format("figures/maps/sequence{}.svg", index);
}

std::string GtRenderFile(const std::string& sequence, const std::string& frame) {
  return "figures/gt/" + sequence + "_" + frame + ".png";
}

std::vector<std::pair<std::string, std::string>> GtRenderFiles(const Leaderboard& board) {
  std::vector<std::pair<std::string, std::string>> files;
  std::set<std::string> seen;
  for (const LeaderboardRow& row : board.rows) {
    for (const SequenceResult& sequence : row.entry->sequences) {
      for (const ErrorMapImage& map : sequence.error_maps) {
        // Sequence ids and frame names are safe names (protocol 5.3), so the path stays inside.
        if (map.gt_png.empty() || !UnsafeFileNameReason(sequence.id).empty() ||
            !UnsafeFileNameReason(map.frame).empty()) {
          continue;
        }
        const std::string path = GtRenderFile(sequence.id, map.frame);
        if (seen.insert(path).second) files.emplace_back(path, map.gt_png);
      }
    }
  }
  return files;
}

}  // namespace ssme
