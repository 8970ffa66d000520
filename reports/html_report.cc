#include "reports/html_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "benchmark/result_json.h"
#include "metrics/error_map.h"
#include "reports/tables.h"

namespace ssme {
namespace {

// Tableau 10: distinct, print-friendly colours.
constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string Num(double value, int decimals = 2) { return fmt::format("{:.{}f}", value, decimals); }

// Colour per entry id, by the id's position in sorted order.
std::map<std::string, std::string> EntryColours(const Leaderboard& board) {
  std::vector<std::string> ids;
  for (const LeaderboardRow& row : board.rows) ids.push_back(row.entry->method.id);
  std::sort(ids.begin(), ids.end());
  std::map<std::string, std::string> colours;
  for (size_t i = 0; i < ids.size(); ++i) colours[ids[i]] = kPalette[i % 10];
  return colours;
}

std::string Label(const EntryResult& entry) {
  return entry.method.temporal_sigma > 0 ? entry.method.name + " (smoothed)" : entry.method.name;
}

std::string NullCell(const std::string& reason) {
  return fmt::format("<td class=\"null\" title=\"{}\">-</td>", HtmlEscape(reason));
}

std::string NumberCell(double value, int decimals = 2) {
  // data-v carries the full value for sorting; the text is rounded for display.
  return fmt::format("<td data-v=\"{}\">{}</td>", FiniteNumber(value, "cell").dump(),
                     Num(value, decimals));
}

std::string LeaderboardTable(const Leaderboard& board) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  std::string out = "<table id=\"leaderboard\" class=\"sortable\">\n<thead><tr>";
  out +=
      "<th data-type=\"num\">Rank</th><th data-type=\"text\">Method</th>"
      "<th data-type=\"text\">Entry</th><th data-type=\"text\">Category</th>";
  for (const std::string& r : regions) {
    out += fmt::format("<th data-type=\"num\">SSME {} (px)</th>", HtmlEscape(r));
  }
  for (const std::string& r : regions) {
    out += fmt::format("<th data-type=\"num\">CD {} (mm)</th>", HtmlEscape(r));
  }
  out +=
      fmt::format("<th data-type=\"num\">Coverage {}</th><th data-type=\"num\">Missing frames</th>",
                  HtmlEscape(board.rank_region));
  out += "</tr></thead>\n<tbody>\n";
  for (const LeaderboardRow& row : board.rows) {
    const EntryResult& entry = *row.entry;
    out += "<tr>";
    out += row.rank ? fmt::format("<td data-v=\"{}\">{}</td>", *row.rank, *row.rank)
                    : NullCell("no SSME for " + board.rank_region);
    out += fmt::format(
        "<td data-v=\"{0}\">{0}</td><td data-v=\"{1}\">{1}</td>"
        "<td data-v=\"{2}\">{2}</td>",
        HtmlEscape(Label(entry)), HtmlEscape(entry.method.id), HtmlEscape(entry.method.category));
    const size_t sequences = entry.sequences.size();
    // A value over fewer than all sequences carries the tables' mark, with the count.
    auto partial_cell = [&](double value, const RegionResult& region, bool cd) {
      const size_t used = SequencesAveraged(region, cd);
      if (used >= sequences) return NumberCell(value);
      return fmt::format("<td data-v=\"{}\" title=\"{} of {} sequences: {}\">{}{}</td>",
                         FiniteNumber(value, "cell").dump(), used, sequences,
                         HtmlEscape(kPartialNote), Num(value), kPartialMark);
    };
    for (const std::string& name : regions) {
      const RegionResult* region = FindRegion(entry, name);
      out += region && region->ssme ? partial_cell(*region->ssme, *region, false)
                                    : NullCell(region ? region->ssme_reason : "no such region");
    }
    for (const std::string& name : regions) {
      const RegionResult* region = FindRegion(entry, name);
      out += region && region->cd ? partial_cell(region->cd->mean, *region, true)
                                  : NullCell(region ? region->cd_reason : "no such region");
    }
    const RegionResult* face = FindRegion(entry, board.rank_region);
    out += face ? NumberCell(face->coverage, 3) : NullCell("no such region");
    size_t missing = 0;
    for (const SequenceResult& sequence : entry.sequences)
      missing += sequence.missing_frames.size();
    out += fmt::format("<td data-v=\"{0}\">{0}</td>", missing);
    out += "</tr>\n";
  }
  out += "</tbody></table>\n";
  if (AnyPartial(BuildTableLayout(board))) {
    out += fmt::format("<p>{} {}</p>\n", kPartialMark, HtmlEscape(kPartialNote));
  }
  return out;
}

struct Frame {
  double width = 440, height = 290;
  double left = 58, right = 12, top = 30, bottom = 46;
  double x0() const { return left; }
  double x1() const { return width - right; }
  double y0() const { return height - bottom; }
  double y1() const { return top; }
};

std::string SvgText(double x, double y, const std::string& text, const std::string& attrs = "") {
  return fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" {}>{}</text>", x, y, attrs, HtmlEscape(text));
}

// Axes with ticks and labels; returns the y scale's top value.
std::string Axes(const Frame& f, const std::vector<double>& x_ticks, double x_max,
                 const std::vector<double>& y_ticks, const std::string& x_label,
                 const std::string& y_label, const std::string& title,
                 const std::vector<std::string>* x_names = nullptr) {
  std::string out;
  const double y_max = y_ticks.back();
  out +=
      fmt::format("<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>",
                  f.x0(), f.y0(), f.x1(), f.y0());
  out +=
      fmt::format("<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>",
                  f.x0(), f.y0(), f.x0(), f.y1());
  for (double y : y_ticks) {
    const double py = f.y0() - (f.y0() - f.y1()) * y / y_max;
    out += fmt::format(
        "<line class=\"grid\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>", f.x0(),
        py, f.x1(), py);
    out += SvgText(f.x0() - 5, py + 4, fmt::format("{:g}", y), "text-anchor=\"end\"");
  }
  for (size_t i = 0; i < x_ticks.size(); ++i) {
    const double px = f.x0() + (f.x1() - f.x0()) * x_ticks[i] / x_max;
    out += fmt::format(
        "<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>", px,
        f.y0(), px, f.y0() + 4);
    const std::string label = x_names ? (*x_names)[i] : fmt::format("{:g}", x_ticks[i]);
    out += SvgText(px, f.y0() + 16, label, "text-anchor=\"middle\"");
  }
  out += SvgText((f.x0() + f.x1()) / 2, f.height - 8, x_label, "text-anchor=\"middle\"");
  out += SvgText(14, (f.y0() + f.y1()) / 2, y_label,
                 fmt::format("text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1f})\"",
                             (f.y0() + f.y1()) / 2));
  out += SvgText((f.x0() + f.x1()) / 2, 18, title, "text-anchor=\"middle\" class=\"title\"");
  return out;
}

std::string Legend(const std::vector<std::pair<std::string, std::string>>& items) {
  std::string out = "<div class=\"legend\">";
  for (const auto& [label, colour] : items) {
    out += fmt::format("<span><i style=\"background:{}\"></i>{}</span>", colour, HtmlEscape(label));
  }
  return out + "</div>";
}

// SSME_h over h for the entries of one category and one region (Fig. 4).
std::string CurvePanel(const Leaderboard& board, const std::string& category,
                       const std::string& region,
                       const std::map<std::string, std::string>& colours) {
  Frame f;
  int num_windows = 1;
  double y_max = 0;
  std::vector<const EntryResult*> entries;
  for (const LeaderboardRow& row : board.rows) {
    if (row.entry->method.category != category) continue;
    entries.push_back(row.entry);
    num_windows = std::max(num_windows, row.entry->config.num_windows);
    if (const RegionResult* r = FindRegion(*row.entry, region)) {
      for (const std::optional<double>& v : r->ssme_h) {
        if (v) y_max = std::max(y_max, *v);
      }
    }
  }
  const std::vector<double> y_ticks = NiceTicks(y_max, 5);
  std::vector<double> x_ticks;
  // h is an integer: integer ticks only.
  const double x_step = std::max(1.0, std::round(NiceTicks(num_windows, 6)[1]));
  for (double x = x_step; x <= num_windows + 1e-9; x += x_step) x_ticks.push_back(x);
  if (x_ticks.empty() || x_ticks.front() != 1) x_ticks.insert(x_ticks.begin(), 1);
  std::string out = fmt::format(
      "<svg class=\"curve\" data-region=\"{}\" data-category=\"{}\" width=\"{:g}\" height=\"{:g}\" "
      "viewBox=\"0 0 {:g} {:g}\" xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
      HtmlEscape(region), HtmlEscape(category), f.width, f.height, f.width, f.height);
  out += Axes(f, x_ticks, num_windows, y_ticks, "frame horizon h", "SSME_h (px)",
              fmt::format("{} — {}", region, CategoryTitle(category)));
  std::vector<std::pair<std::string, std::string>> legend;
  for (const EntryResult* entry : entries) {
    const std::string& colour = colours.at(entry->method.id);
    legend.emplace_back(Label(*entry), colour);
    const RegionResult* r = FindRegion(*entry, region);
    if (!r) continue;
    // One polyline per run of defined values (a null breaks the curve).
    std::string points;
    auto flush = [&]() {
      if (!points.empty()) {
        out += fmt::format(
            "<polyline class=\"series\" data-entry=\"{}\" fill=\"none\" "
            "stroke=\"{}\" stroke-width=\"2\" points=\"{}\"/>",
            HtmlEscape(entry->method.id), colour, points);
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
                           colour);
      }
    }
    flush();
  }
  out += "</svg>";
  return "<figure class=\"panel\">" + out + Legend(legend) + "</figure>";
}

// Grouped bars: one group per region, one bar per entry; cd selects CD (mm) over SSME-bar (px).
std::string BarChart(const Leaderboard& board, bool cd,
                     const std::map<std::string, std::string>& colours) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  Frame f;
  f.width = std::max(440.0, 60.0 + regions.size() * (board.rows.size() * 14.0 + 24));
  double y_max = 0;
  for (const LeaderboardRow& row : board.rows) {
    for (const RegionResult& r : row.entry->summary) {
      if (cd && r.cd) y_max = std::max(y_max, r.cd->mean);
      if (!cd && r.ssme) y_max = std::max(y_max, *r.ssme);
    }
  }
  if (!(y_max > 0)) {  // axes without bars would read as a failure to draw
    return fmt::format(
        "<figure class=\"panel\"><p>{}: no entry has a value (the reasons are in the "
        "leaderboard's \"-\" cells{}).</p></figure>",
        cd ? "CD per region" : "SSME per region",
        cd && !board.rows.empty() && board.rows.front().entry->config.cd_every == 0
            ? "; CD was not evaluated, --cd-every 0"
            : "");
  }
  const std::vector<double> y_ticks = NiceTicks(y_max, 5);
  const double group = (f.x1() - f.x0()) / std::max<size_t>(regions.size(), 1);
  std::vector<double> x_ticks;
  for (size_t g = 0; g < regions.size(); ++g) x_ticks.push_back(g + 0.5);
  std::string out = fmt::format(
      "<svg class=\"bars\" width=\"{:g}\" height=\"{:g}\" viewBox=\"0 0 {:g} {:g}\" "
      "xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
      f.width, f.height, f.width, f.height);
  out += Axes(f, x_ticks, std::max<double>(regions.size(), 1), y_ticks, "region",
              cd ? "CD mean (mm)" : "SSME (px)",
              cd ? "CD per region" : "SSME (mean over h) per region", &regions);
  const double bar = (group - 12) / std::max<size_t>(board.rows.size(), 1);
  std::vector<std::pair<std::string, std::string>> legend;
  for (size_t e = 0; e < board.rows.size(); ++e) {
    const EntryResult& entry = *board.rows[e].entry;
    const std::string& colour = colours.at(entry.method.id);
    legend.emplace_back(Label(entry) + " [" + entry.method.category + "]", colour);
    for (size_t g = 0; g < regions.size(); ++g) {
      const RegionResult* r = FindRegion(entry, regions[g]);
      std::optional<double> value;
      if (r) value = cd ? (r->cd ? std::optional<double>(r->cd->mean) : std::nullopt) : r->ssme;
      if (!value) continue;
      const double height = (f.y0() - f.y1()) * *value / y_ticks.back();
      out += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\">"
          "<title>{}: {}</title></rect>",
          f.x0() + g * group + 6 + e * bar, f.y0() - height, std::max(bar - 1, 1.0), height, colour,
          HtmlEscape(Label(entry) + " " + regions[g]), Num(*value));
    }
  }
  out += "</svg>";
  return "<figure class=\"panel wide\">" + out + Legend(legend) + "</figure>";
}

std::string CoverageTable(const Leaderboard& board) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  std::string out =
      "<table class=\"sortable\" id=\"coverage\"><thead><tr><th data-type=\"text\">"
      "Entry</th>";
  for (const std::string& r : regions) out += "<th data-type=\"num\">" + HtmlEscape(r) + "</th>";
  out += "</tr></thead><tbody>\n";
  for (const LeaderboardRow& row : board.rows) {
    out += "<tr><td>" + HtmlEscape(row.entry->method.id) + "</td>";
    for (const std::string& name : regions) {
      const RegionResult* r = FindRegion(*row.entry, name);
      out += r ? NumberCell(r->coverage, 3) : NullCell("no such region");
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string MissingFrames(const Leaderboard& board) {
  std::string out =
      "<table id=\"missing\"><thead><tr><th>Entry</th><th>Sequence</th><th>Frames"
      "</th><th>Missing</th><th>Missing frames</th><th>Unmatched files</th></tr>"
      "</thead><tbody>\n";
  auto list = [](const std::vector<std::string>& names) {
    std::string text;
    for (size_t i = 0; i < names.size() && i < 50; ++i) text += (i ? ", " : "") + names[i];
    if (names.size() > 50) text += fmt::format(", ... ({} more)", names.size() - 50);
    return HtmlEscape(text);
  };
  for (const LeaderboardRow& row : board.rows) {
    for (const SequenceResult& sequence : row.entry->sequences) {
      out += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "</tr>\n",
          HtmlEscape(row.entry->method.id), HtmlEscape(sequence.id), sequence.num_frames,
          sequence.missing_frames.size(), list(sequence.missing_frames),
          list(sequence.unmatched_files));
    }
  }
  return out + "</tbody></table>\n";
}

// The adapter sanity warnings of every (entry, sequence), so a suspicious input (a likely y-flip,
// unit or crop mistake; docs/adapters.md) is seen next to the numbers it produced.
std::string AdapterWarnings(const Leaderboard& board) {
  std::string rows;
  size_t count = 0;
  for (const LeaderboardRow& row : board.rows) {
    for (const SequenceResult& sequence : row.entry->sequences) {
      for (const std::string& warning : sequence.warnings) {
        rows += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                            HtmlEscape(row.entry->method.id), HtmlEscape(sequence.id),
                            HtmlEscape(warning));
        ++count;
      }
    }
  }
  if (count == 0) {
    return "<p id=\"warnings\">No adapter sanity warnings.</p>\n";
  }
  return fmt::format(
      "<p>{} warning{} from the adapters' sanity checks (docs/adapters.md): the numbers above "
      "were computed, but check these inputs.</p>\n<table id=\"warnings\"><thead><tr>"
      "<th>Entry</th><th>Sequence</th><th>Warning</th></tr></thead><tbody>\n{}</tbody></table>\n",
      count, count == 1 ? "" : "s", rows);
}

// The TURBO scale of the maps as a data-URI PNG strip, drawn by the same code as the maps.
std::string ColourBarUri() {
  ErrorMap strip;
  strip.width = 256;
  strip.height = 1;
  for (int i = 0; i < strip.width; ++i) strip.mean_epe.push_back(static_cast<float>(i / 255.0));
  strip.windows.assign(strip.width, 1);
  const std::vector<uint8_t> png = EncodeErrorMapPng(strip, 1.0);
  return "data:image/png;base64," + Base64Encode(std::string(png.begin(), png.end()));
}

// One block per (sequence, frame), the entries side by side in leaderboard order (the paper's
// Fig. 5), with the colour bar of the block's scale.
std::string ErrorMaps(const Leaderboard& board) {
  struct Shown {
    const EntryResult* entry;
    const ErrorMapImage* map;
  };
  std::vector<std::pair<std::string, int>> order;  // (sequence, t) in order of appearance
  std::map<std::pair<std::string, int>, std::vector<Shown>> frames;
  for (const LeaderboardRow& row : board.rows) {
    for (const SequenceResult& sequence : row.entry->sequences) {
      for (const ErrorMapImage& map : sequence.error_maps) {
        const std::pair<std::string, int> key{sequence.id, map.frame_index};
        if (frames.find(key) == frames.end()) order.push_back(key);
        frames[key].push_back({row.entry, &map});
      }
    }
  }
  if (order.empty()) return "<p>No error maps (run with --heatmaps FRAMES).</p>\n";
  const std::string bar = ColourBarUri();
  std::string out;
  for (const auto& key : order) {
    const std::vector<Shown>& shown = frames[key];
    std::set<double> scales;
    for (const Shown& s : shown) {
      if (s.map->valid_pixels != 0) scales.insert(s.map->vmax);  // an empty map's is a placeholder
    }
    const bool shared = scales.size() <= 1;
    out += fmt::format("<h3>{} — frame {} (t = {})</h3>\n", HtmlEscape(key.first),
                       HtmlEscape(shown.front().map->frame), key.second);
    // Maps on different scales look alike when they are not: say so where it happens.
    out += fmt::format(
        "<p class=\"scale\"><span>0</span><img class=\"colourbar\" alt=\"TURBO colour scale\" "
        "src=\"{}\"><span>{}</span> TURBO: mean over h of |f - f'| per pixel; black: not in the "
        "valid set{}</p>\n",
        bar,
        scales.empty() ? "-"
        : shared       ? Num(*scales.begin()) + " px"
                       : "each map's own top (caption)",
        shared ? ""
               : ". These maps do not share one colour scale, so equal colours are not equal "
                 "errors: run ssme_eval with --heatmap-max PX for one scale");
    out += "<div>";
    for (const Shown& s : shown) {
      const std::string caption =
          s.map->valid_pixels == 0
              ? fmt::format(
                    "{} — all black: no pixel has a window at this frame (the last frame, or a "
                    "missing predicted frame)",
                    Label(*s.entry))
              : fmt::format("{} — 0 to {} px ({})", Label(*s.entry), Num(s.map->vmax),
                            s.entry->config.heatmap_max > 0 ? "--heatmap-max; larger saturate"
                                                            : "the map's largest value");
      const std::string alt = fmt::format("{} — {} — frame {}", caption, key.first, s.map->frame);
      if (s.map->png.empty()) {
        out += "<figure class=\"map\"><p>(image not available: " + HtmlEscape(s.map->file) +
               ")</p><figcaption>" + HtmlEscape(caption) + "</figcaption></figure>\n";
        continue;
      }
      out += fmt::format(
          "<figure class=\"map\"><img alt=\"{}\" src=\"data:image/png;base64,{}\">"
          "<figcaption>{}</figcaption></figure>\n",
          HtmlEscape(alt), Base64Encode(s.map->png), HtmlEscape(caption));
    }
    out += "</div>\n";
  }
  return out;
}

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #ccc;padding:3px 7px;
text-align:right}th{background:#f0f0f0;cursor:pointer;user-select:none}td:nth-child(-n+4){
text-align:left}td.null{color:#999;text-align:center}figure.panel{display:inline-block;
margin:0 1em 1em 0;vertical-align:top}svg text{font-size:11px}svg .title{font-size:12px;
font-weight:bold}.axis{stroke:#333}.grid{stroke:#e4e4e4}.legend span{margin-right:1em;
font-size:12px;white-space:nowrap}.legend i{display:inline-block;width:12px;height:12px;
margin-right:4px;vertical-align:middle}figure.map{display:inline-block;margin:0 1em 1em 0}
figure.map img{max-width:300px;image-rendering:pixelated;border:1px solid #ccc}
figcaption{font-size:12px;max-width:300px}p.scale{font-size:12px}p.scale span{margin:0 4px}
img.colourbar{width:256px;height:12px;vertical-align:middle;border:1px solid #ccc})";

// Sort by a clicked header: numbers by data-v, text otherwise; empty (null) cells always last.
constexpr const char* kScript = R"(document.querySelectorAll('table.sortable').forEach(function(t){
t.querySelectorAll('th').forEach(function(th,i){th.addEventListener('click',function(){
var asc=th.dataset.dir!=='asc';th.dataset.dir=asc?'asc':'desc';var num=th.dataset.type==='num';
var b=t.tBodies[0];var rows=Array.from(b.rows);rows.sort(function(x,y){
var a=x.cells[i].dataset.v,c=y.cells[i].dataset.v;if(a===undefined&&c===undefined)return 0;
if(a===undefined)return 1;if(c===undefined)return -1;var r=num?(parseFloat(a)-parseFloat(c)):
a.localeCompare(c);return asc?r:-r;});rows.forEach(function(r){b.appendChild(r);});});});});)";

}  // namespace

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<double> NiceTicks(double max_value, int target) {
  if (!(max_value > 0) || !std::isfinite(max_value)) return {0, 1};
  const double raw = max_value / std::max(target, 1);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (int k = 0;; ++k) {
    const double tick = k * step;
    ticks.push_back(tick);
    if (tick >= max_value * (1 - 1e-12)) break;
  }
  return ticks;
}

std::string HtmlReport(const Leaderboard& board) {
  const std::map<std::string, std::string> colours = EntryColours(board);
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  out +=
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
      "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  out += "<title>SSME benchmark: " + HtmlEscape(board.benchmark) + "</title>\n<style>" +
         std::string(kStyle) + "</style></head><body>\n";
  out += "<h1>SSME benchmark: " + HtmlEscape(board.benchmark) + "</h1>\n";
  if (!board.rows.empty()) {
    const EvalConfig& c = board.rows.front().entry->config;
    out += fmt::format(
        "<p>N_H = {} windows, pixel stride {}, min coverage {}, CD alignment {}, CD "
        "every {} frame(s){}; ssme_eval {}. Ranked by {} SSME within each category; "
        "lower is better. SSME in pixels, CD in mm.</p>\n",
        c.num_windows, c.stride, c.min_coverage, HtmlEscape(c.cd_alignment), c.cd_every,
        c.strict ? ", strict" : "", HtmlEscape(c.tool_version), HtmlEscape(board.rank_region));
  }
  out += "<h2>Leaderboard</h2>\n<p>Click a column header to sort.</p>\n" + LeaderboardTable(board);
  out += "<h2>SSME<sub>h</sub> over the frame horizon h</h2>\n";
  for (const std::string& region : TableRegionOrder(board.regions)) {
    out += "<h3>" + HtmlEscape(region) + "</h3>\n<div>";
    for (const std::string& category : board.categories) {
      out += CurvePanel(board, category, region, colours);
    }
    out += "</div>\n";
  }
  out += "<h2>Per-region comparison</h2>\n<div>" + BarChart(board, false, colours) +
         BarChart(board, true, colours) + "</div>\n";
  out +=
      "<h2>Coverage</h2>\n<p>Fraction of GT-covered pixels (over all frames) that the "
      "prediction also covers; a missing frame counts as uncovered.</p>\n" +
      CoverageTable(board);
  out += "<h2>Missing frames</h2>\n" + MissingFrames(board);
  out += "<h2>Adapter warnings</h2>\n" + AdapterWarnings(board);
  out += "<h2>Error maps</h2>\n<div>" + ErrorMaps(board) + "</div>\n";
  out += "<script>" + std::string(kScript) + "</script>\n</body></html>\n";
  return out;
}

}  // namespace ssme
