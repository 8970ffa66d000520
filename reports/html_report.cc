#include "reports/html_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "benchmark/result_codec.h"
#include "io/error_export.h"
#include "reports/figures.h"
#include "reports/statistics_json.h"
#include "reports/tables.h"

namespace ssme {
namespace {

std::string Num(double value, int decimals = 2) { return fmt::format("{:.{}f}", value, decimals); }

using Styles = std::map<std::string, EntryStyle>;

// A smoothed entry's bars share its method's colour, lighter (figures.h).
std::string LighterFill(const EntryStyle& style) {
  return style.dashed ? " fill-opacity=\"0.5\"" : "";
}

std::string NullCell(const std::string& reason) {
  return fmt::format("<td class=\"null\" title=\"{}\">-</td>", HtmlEscape(reason));
}

std::string NumberCell(double value, int decimals = 2) {
  // data-v carries the full value for sorting; the text is rounded for display.
  return fmt::format("<td data-v=\"{}\">{}</td>", FiniteNumber(value, "cell").dump(),
                     Num(value, decimals));
}

// The comparison with the next rank (protocol 8.3): mean paired difference, interval, p.
std::string VsNextCell(const LeaderboardRow& row) {
  if (!row.vs_next) {
    return NullCell(row.rank ? "the last ranked entry of its category" : "not ranked");
  }
  const PairedComparison& c = *row.vs_next;
  if (!c.mean_difference) return NullCell(c.reason);
  const bool significant = c.Significant();
  return fmt::format(
      "<td class=\"{}\" data-v=\"{}\" title=\"{}\">{:+.2f}{}<br>p = {:.3g}{}</td>",
      significant ? "sig" : "ns", FiniteNumber(c.test.p, "p").dump(),
      HtmlEscape(fmt::format("this entry minus {} over {} sequences, 95% bootstrap interval; p: "
                             "paired sign-flip test, {}",
                             row.next->method.id, c.pairs, PValueText(c.test))),
      *c.mean_difference, c.ci ? " <span class=\"ci\">" + IntervalText(*c.ci) + "</span>" : "",
      c.test.p, significant ? "" : " (n.s.)");
}

// best[row][column], columns the SSME regions and then the CD regions: whether the value is the
// best of its column within its category, by the tables' rule (BestCells, protocol 5.18).
std::vector<std::vector<bool>> BestInCategory(const Leaderboard& board,
                                              const std::vector<std::string>& regions) {
  std::vector<std::vector<bool>> best(board.rows.size(),
                                      std::vector<bool>(2 * regions.size(), false));
  for (const std::string& category : board.categories) {
    std::vector<size_t> members;
    for (size_t i = 0; i < board.rows.size(); ++i) {
      if (board.rows[i].entry->method.category == category) members.push_back(i);
    }
    for (size_t c = 0; c < 2 * regions.size(); ++c) {
      const bool cd = c >= regions.size();
      std::vector<std::optional<double>> column;
      for (size_t i : members) {
        const RegionResult* region = FindRegion(*board.rows[i].entry, regions[c % regions.size()]);
        std::optional<double> value;
        if (region)
          value = cd ? (region->cd ? std::optional<double>(region->cd->mean) : std::nullopt)
                     : region->ssme;
        column.push_back(value);
      }
      const std::vector<bool> marks = BestCells(column);
      for (size_t k = 0; k < members.size(); ++k) best[members[k]][c] = marks[k];
    }
  }
  return best;
}

std::string LeaderboardTable(const Leaderboard& board) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  const std::vector<std::vector<bool>> best = BestInCategory(board, regions);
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
  out += fmt::format("<th data-type=\"num\">vs. next rank: {} SSME (px)</th>",
                     HtmlEscape(board.rank_region));
  out += "</tr></thead>\n<tbody>\n";
  for (const LeaderboardRow& row : board.rows) {
    const EntryResult& entry = *row.entry;
    const std::vector<bool>& row_best = best[&row - board.rows.data()];
    out += "<tr>";
    // Adjacent ranks whose difference is not significant (protocol 8.3) carry a mark.
    if (row.rank && row.vs_next && !row.vs_next->Significant()) {
      out += fmt::format(
          "<td data-v=\"{}\">{} <span class=\"ns-mark\" title=\"{}\">&#8776;</span></td>",
          *row.rank, *row.rank,
          HtmlEscape(fmt::format("not significantly different from rank {} ({}): paired "
                                 "sign-flip p = {} at 5%",
                                 *row.rank + 1, row.next->method.id,
                                 PValueText(row.vs_next->test))));
    } else {
      out += row.rank ? fmt::format("<td data-v=\"{}\">{}</td>", *row.rank, *row.rank)
                      : NullCell("no SSME for " + board.rank_region);
    }
    out += fmt::format(
        "<td data-v=\"{0}\">{0}</td><td data-v=\"{1}\">{1}</td>"
        "<td data-v=\"{2}\">{2}</td>",
        HtmlEscape(EntryLabel(entry)), HtmlEscape(entry.method.id),
        HtmlEscape(entry.method.category));
    const size_t sequences = entry.sequences.size();
    // A value over fewer than all sequences carries the tables' mark, with the count; every value
    // its bootstrap interval (protocol 8.2) below it.
    auto partial_cell = [&](double value, const RegionResult& region, bool cd, bool is_best) {
      const size_t used = SequencesAveraged(region, cd);
      const size_t r = &region - entry.summary.data();
      std::string interval;
      if (r < row.statistics.regions.size()) {
        const RegionStatistics& stats = row.statistics.regions[r];
        const std::optional<Interval>& ci = cd ? stats.cd_ci : stats.ssme_ci;
        const std::string& reason = cd ? stats.cd_ci_reason : stats.ssme_ci_reason;
        interval = ci ? fmt::format(
                            "<br><span class=\"ci\" title=\"95% bootstrap interval over "
                            "sequences (docs/protocol.md 8.2)\">{}</span>",
                            IntervalText(*ci))
                      : fmt::format("<br><span class=\"ci\" title=\"{}\">no interval</span>",
                                    HtmlEscape(reason));
      }
      const std::string text = TableValue(value) + (used >= sequences ? "" : kPartialMark);
      const std::string shown = is_best ? "<strong>" + text + "</strong>" : text;
      const std::string cls = is_best ? " class=\"best\"" : "";
      if (used >= sequences) {
        return fmt::format("<td{} data-v=\"{}\">{}{}</td>", cls, FiniteNumber(value, "cell").dump(),
                           shown, interval);
      }
      return fmt::format("<td{} data-v=\"{}\" title=\"{} of {} sequences: {}\">{}{}</td>", cls,
                         FiniteNumber(value, "cell").dump(), used, sequences,
                         HtmlEscape(kPartialNote), shown, interval);
    };
    for (size_t c = 0; c < regions.size(); ++c) {
      const RegionResult* region = FindRegion(entry, regions[c]);
      out += region && region->ssme ? partial_cell(*region->ssme, *region, false, row_best[c])
                                    : NullCell(region ? region->ssme_reason : "no such region");
    }
    for (size_t c = 0; c < regions.size(); ++c) {
      const RegionResult* region = FindRegion(entry, regions[c]);
      out += region && region->cd
                 ? partial_cell(region->cd->mean, *region, true, row_best[regions.size() + c])
                 : NullCell(region ? region->cd_reason : "no such region");
    }
    const RegionResult* face = FindRegion(entry, board.rank_region);
    out += face ? NumberCell(face->coverage, 3) : NullCell("no such region");
    size_t missing = 0;
    for (const SequenceResult& sequence : entry.sequences)
      missing += sequence.missing_frames.size();
    out += fmt::format("<td data-v=\"{0}\">{0}</td>", missing);
    out += VsNextCell(row);
    out += "</tr>\n";
  }
  out += "</tbody></table>\n";
  out += fmt::format(
      "<p><span class=\"ci\">[lo, hi]</span>: 95% bootstrap percentile interval of the value, "
      "resampling the entry's sequences ({} resamples, fixed seed; docs/protocol.md 8.2). "
      "&#8776; beside a rank: its difference from the next rank of the category (paired over "
      "the sequences, {} SSME-bar) is not significant at 5% (sign-flip test, docs/protocol.md "
      "8.3). Bold: the best value of its column within its category, compared at the two "
      "decimals shown (as in leaderboard.md and figures/table2.svg).</p>\n",
      kBootstrapResamples, HtmlEscape(board.rank_region));
  if (AnyPartial(BuildTableLayout(board))) {
    out += fmt::format("<p>{} {}</p>\n", kPartialMark, HtmlEscape(kPartialNote));
  }
  return out;
}

// An HTML legend: a swatch per entry in its colour; a smoothed entry's is lighter with a dashed
// border, as its bars are lighter and its lines dashed.
std::string Legend(const std::vector<std::pair<std::string, EntryStyle>>& items) {
  std::string out = "<div class=\"legend\">";
  for (const auto& [label, style] : items) {
    out += style.dashed
               ? fmt::format(
                     "<span><i class=\"dashed\" style=\"border-color:{0};background:{0}80\">"
                     "</i>{1}</span>",
                     style.colour, HtmlEscape(label))
               : fmt::format("<span><i class=\"solid\" style=\"background:{}\"></i>{}</span>",
                             style.colour, HtmlEscape(label));
  }
  return out + "</div>";
}

// Grouped bars: one group per region, one bar per entry; cd selects CD (mm) over SSME-bar (px).
std::string BarChart(const Leaderboard& board, bool cd, const Styles& styles) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  PlotFrame f;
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
  out += SvgAxes(f, x_ticks, std::max<double>(regions.size(), 1), y_ticks, "region",
                 cd ? "CD mean (mm)" : "SSME (px)",
                 cd ? "CD per region" : "SSME (mean over h) per region", &regions);
  const double bar = (group - 12) / std::max<size_t>(board.rows.size(), 1);
  std::vector<std::pair<std::string, EntryStyle>> legend;
  for (size_t e = 0; e < board.rows.size(); ++e) {
    const EntryResult& entry = *board.rows[e].entry;
    const EntryStyle& style = styles.at(entry.method.id);
    const std::string& colour = style.colour;
    legend.emplace_back(EntryLabel(entry) + " [" + entry.method.category + "]", style);
    for (size_t g = 0; g < regions.size(); ++g) {
      const RegionResult* r = FindRegion(entry, regions[g]);
      std::optional<double> value;
      if (r) value = cd ? (r->cd ? std::optional<double>(r->cd->mean) : std::nullopt) : r->ssme;
      if (!value) continue;
      const double height = (f.y0() - f.y1()) * *value / y_ticks.back();
      out += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\"{}>"
          "<title>{}: {}</title></rect>",
          f.x0() + g * group + 6 + e * bar, f.y0() - height, std::max(bar - 1, 1.0), height, colour,
          LighterFill(style), HtmlEscape(EntryLabel(entry) + " " + regions[g]), Num(*value));
    }
  }
  out += "</svg>";
  return "<figure class=\"panel wide\">" + out + Legend(legend) + "</figure>";
}

// Box plots of the per-sequence values (protocol 8.1), one group per region and one box per entry
// (whiskers min-max, box q1-q3, median line), with the summary value and its bootstrap interval
// (8.2) as a dot and a bar beside each box. cd selects the CD mean over SSME-bar.
std::string BoxChart(const Leaderboard& board, bool cd, const Styles& styles) {
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  PlotFrame f;
  f.width = std::max(440.0, 60.0 + regions.size() * (board.rows.size() * 18.0 + 24));
  double y_max = 0;
  for (const LeaderboardRow& row : board.rows) {
    for (size_t r = 0; r < row.statistics.regions.size(); ++r) {
      const RegionStatistics& stats = row.statistics.regions[r];
      const std::optional<Spread>& spread = cd ? stats.cd_spread : stats.ssme_spread;
      const std::optional<Interval>& ci = cd ? stats.cd_ci : stats.ssme_ci;
      if (spread) y_max = std::max(y_max, spread->max);
      if (ci) y_max = std::max(y_max, ci->hi);
    }
  }
  const char* what = cd ? "CD mean per sequence" : "SSME-bar per sequence";
  if (!(y_max > 0)) {
    return fmt::format("<figure class=\"panel\"><p>{}: no entry has a value.</p></figure>", what);
  }
  const std::vector<double> y_ticks = NiceTicks(y_max, 5);
  const double group = (f.x1() - f.x0()) / std::max<size_t>(regions.size(), 1);
  std::vector<double> x_ticks;
  for (size_t g = 0; g < regions.size(); ++g) x_ticks.push_back(g + 0.5);
  std::string out = fmt::format(
      "<svg class=\"box\" data-metric=\"{}\" width=\"{:g}\" height=\"{:g}\" viewBox=\"0 0 {:g} "
      "{:g}\" xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
      cd ? "cd" : "ssme", f.width, f.height, f.width, f.height);
  out += SvgAxes(f, x_ticks, std::max<double>(regions.size(), 1), y_ticks, "region",
                 cd ? "CD mean (mm)" : "SSME (px)", fmt::format("{}, by region", what), &regions);
  auto y_of = [&](double v) { return f.y0() - (f.y0() - f.y1()) * v / y_ticks.back(); };
  const double slot = (group - 12) / std::max<size_t>(board.rows.size(), 1);
  std::vector<std::pair<std::string, EntryStyle>> legend;
  for (size_t e = 0; e < board.rows.size(); ++e) {
    const LeaderboardRow& row = board.rows[e];
    const EntryResult& entry = *row.entry;
    const EntryStyle& style = styles.at(entry.method.id);
    const std::string& colour = style.colour;
    legend.emplace_back(EntryLabel(entry) + " [" + entry.method.category + "]", style);
    for (size_t g = 0; g < regions.size(); ++g) {
      const RegionResult* region = FindRegion(entry, regions[g]);
      if (!region) continue;
      const size_t r = region - entry.summary.data();
      if (r >= row.statistics.regions.size()) continue;
      const RegionStatistics& stats = row.statistics.regions[r];
      const std::optional<Spread>& spread = cd ? stats.cd_spread : stats.ssme_spread;
      if (!spread) continue;
      const std::optional<Interval>& ci = cd ? stats.cd_ci : stats.ssme_ci;
      const bool has_value = cd ? region->cd.has_value() : region->ssme.has_value();
      const double value_v = !has_value ? 0.0 : cd ? region->cd->mean : *region->ssme;
      const double x = f.x0() + g * group + 6 + e * slot;
      const double box = std::max(slot * 0.5, 2.0), cx = x + box / 2, mx = x + box + 3;
      std::string title =
          fmt::format("{} {}: {} sequences, min {}, q1 {}, median {}, q3 {}, max {}",
                      EntryLabel(entry), regions[g], spread->count, Num(spread->min),
                      Num(spread->q1), Num(spread->median), Num(spread->q3), Num(spread->max));
      if (has_value) {
        title += fmt::format("; summary {}{}", Num(value_v), ci ? " " + IntervalText(*ci) : "");
      }
      out +=
          fmt::format("<g class=\"boxplot\" data-entry=\"{}\" data-region=\"{}\"><title>{}</title>",
                      HtmlEscape(entry.method.id), HtmlEscape(regions[g]), HtmlEscape(title));
      out += fmt::format(
          "<line class=\"whisker\" x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" "
          "stroke=\"{3}\"{4}/>",
          cx, y_of(spread->min), y_of(spread->max), colour, DashAttribute(style));
      out += fmt::format(
          "<rect class=\"iqr\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
          "fill=\"{}\" fill-opacity=\"0.35\" stroke=\"{}\"{}/>",
          x, y_of(spread->q3), box, std::max(y_of(spread->q1) - y_of(spread->q3), 0.5), colour,
          colour, DashAttribute(style));
      out += fmt::format(
          "<line class=\"median\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" "
          "stroke=\"#000\" stroke-width=\"2\"/>",
          x, y_of(spread->median), x + box, y_of(spread->median));
      if (ci) {
        out += fmt::format(
            "<line class=\"ci\" x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" "
            "stroke=\"#000\" stroke-width=\"3\"/>",
            mx, y_of(ci->lo), y_of(ci->hi));
      }
      if (has_value) {
        out += fmt::format(
            "<circle class=\"estimate\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"#fff\" "
            "stroke=\"#000\"/>",
            mx, y_of(value_v));
      }
      out += "</g>";
    }
  }
  out += "</svg>";
  return "<figure class=\"panel wide\">" + out + Legend(legend) + "</figure>";
}

// Adjacent ranks per category (protocol 8.3).
std::string AdjacentRanks(const Leaderboard& board) {
  std::string rows;
  size_t min_pairs = 0;
  bool any = false;
  for (const LeaderboardRow& row : board.rows) {
    if (!row.vs_next) continue;
    const PairedComparison& c = *row.vs_next;
    if (!any || c.pairs < min_pairs) min_pairs = c.pairs;
    any = true;
    rows += fmt::format(
        "<tr class=\"{}\"><td>{}</td><td>{} {}</td><td>{} {}</td><td>{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td></tr>\n",
        c.Significant() ? "sig" : "ns", HtmlEscape(CategoryTitle(row.entry->method.category)),
        *row.rank, HtmlEscape(EntryLabel(*row.entry)), *row.rank + 1,
        HtmlEscape(EntryLabel(*row.next)), c.pairs,
        c.mean_difference ? fmt::format("{:+.3f}", *c.mean_difference) : "-",
        c.ci ? IntervalText(*c.ci, 3) : HtmlEscape(c.ci_reason), HtmlEscape(PValueText(c.test)),
        c.Significant() ? "yes" : "no");
  }
  if (!any) return "<p id=\"adjacent\">No category has two ranked entries.</p>\n";
  std::string out = fmt::format(
      "<p>Per-sequence {} SSME-bar of each ranked entry minus that of the next rank in its "
      "category, on the sequences both have: mean, 95% bootstrap interval and the two-sided paired "
      "sign-flip p (exact for up to {} pairs). <code>ssme_eval compare A.json B.json</code> gives "
      "the same for every region and CD.</p>\n",
      HtmlEscape(board.rank_region), kExactSignFlipMaxPairs);
  if (min_pairs < 6) {
    out += fmt::format(
        "<p class=\"note\">With n pairs the smallest possible p is 2/2^n: {} pair{} cannot show a "
        "significant difference at 5% (n &gt;= 6 can). The ranking of these entries is not "
        "established by this benchmark's sequences.</p>\n",
        min_pairs, min_pairs == 1 ? "" : "s");
  }
  out +=
      "<table id=\"adjacent\"><thead><tr><th>Category</th><th>Rank</th><th>Next rank</th>"
      "<th>Pairs</th><th>Mean difference (px)</th><th>95% interval</th><th>p</th>"
      "<th>Significant at 5%</th></tr></thead><tbody>\n" +
      rows + "</tbody></table>\n";
  return out;
}

// The rank region's SSME-bar over categories (view bins or segments), one series per entry:
// points joined by lines for ordered bins, grouped bars for segments (protocol 8.4).
std::string BreakdownChart(const Leaderboard& board, const std::string& kind,
                           const Styles& styles) {
  const bool segments = kind == "segment";
  auto bins_of = [&](const EntryStatistics& stats) -> const std::vector<BreakdownBin>& {
    return kind == "yaw" ? stats.yaw : kind == "pitch" ? stats.pitch : stats.segments;
  };
  auto bin_label = [](int k) { return k == 0 ? "0" : fmt::format("{:+g}", kViewBinDegrees * k); };
  auto key_of = [&](const BreakdownBin& bin) {
    return segments ? bin.segment : bin_label(bin.bin);
  };
  // Categories: the union over entries, in bin order (segments: first appearance).
  std::vector<std::string> categories;
  std::map<int, std::string> by_bin;
  for (const LeaderboardRow& row : board.rows) {
    for (const BreakdownBin& bin : bins_of(row.statistics)) {
      if (segments) {
        if (std::find(categories.begin(), categories.end(), bin.segment) == categories.end()) {
          categories.push_back(bin.segment);
        }
      } else {
        by_bin[bin.bin] = key_of(bin);
      }
    }
  }
  // View bins: every bin from the lowest to the highest occupied one, so that the axis is linear
  // in the angle and an empty bin shows as a gap.
  if (!by_bin.empty()) {
    for (int k = by_bin.begin()->first; k <= by_bin.rbegin()->first; ++k) {
      categories.push_back(bin_label(k));
    }
  }
  const std::string title =
      segments ? fmt::format("{} SSME by segment", board.rank_region)
               : fmt::format("{} SSME by view {} (15&#176; bins)", board.rank_region, kind);
  if (categories.empty()) {
    return fmt::format(
        "<figure class=\"panel\"><p class=\"breakdown-empty\">{}: no sequence has a {} (results "
        "written without it, or a GT topology without keypoints7).</p></figure>",
        title, segments ? "segment" : "view");
  }
  PlotFrame f;
  f.width =
      std::max(440.0, 80.0 + categories.size() * (segments ? board.rows.size() * 14.0 + 24 : 60.0));
  double y_max = 0;
  for (const LeaderboardRow& row : board.rows) {
    const RegionResult* region = FindRegion(*row.entry, board.rank_region);
    if (!region) continue;
    const size_t r = region - row.entry->summary.data();
    for (const BreakdownBin& bin : bins_of(row.statistics)) {
      if (r < bin.ssme.size() && bin.ssme[r]) y_max = std::max(y_max, *bin.ssme[r]);
    }
  }
  const std::vector<double> y_ticks = NiceTicks(y_max, 5);
  std::vector<double> x_ticks;
  for (size_t i = 0; i < categories.size(); ++i) x_ticks.push_back(i + 0.5);
  std::vector<std::string> labels = categories;
  if (!segments) {
    for (std::string& label : labels) label += "°";
  }
  std::string out = fmt::format(
      "<svg class=\"breakdown\" data-kind=\"{}\" width=\"{:g}\" height=\"{:g}\" viewBox=\"0 0 {:g} "
      "{:g}\" xmlns=\"http://www.w3.org/2000/svg\" role=\"img\">",
      kind, f.width, f.height, f.width, f.height);
  out += SvgAxes(
      f, x_ticks, categories.size(), y_ticks,
      segments ? "segment" : fmt::format("camera {} relative to the head (bin centre)", kind),
      "SSME (px)", segments ? title : fmt::format("{} SSME by view {}", board.rank_region, kind),
      &labels);
  auto y_of = [&](double v) { return f.y0() - (f.y0() - f.y1()) * v / y_ticks.back(); };
  const double group = (f.x1() - f.x0()) / categories.size();
  const double bar = (group - 12) / std::max<size_t>(board.rows.size(), 1);
  std::vector<std::pair<std::string, EntryStyle>> legend;
  for (size_t e = 0; e < board.rows.size(); ++e) {
    const LeaderboardRow& row = board.rows[e];
    const EntryStyle& style = styles.at(row.entry->method.id);
    const std::string& colour = style.colour;
    legend.emplace_back(EntryLabel(*row.entry) + " [" + row.entry->method.category + "]", style);
    const RegionResult* region = FindRegion(*row.entry, board.rank_region);
    if (!region) continue;
    const size_t r = region - row.entry->summary.data();
    std::string points;
    auto flush = [&]() {
      if (points.find(' ') != std::string::npos) {
        out += fmt::format(
            "<polyline class=\"series\" data-entry=\"{}\" fill=\"none\" stroke=\"{}\" "
            "stroke-width=\"1.5\"{} points=\"{}\"/>",
            HtmlEscape(row.entry->method.id), colour, DashAttribute(style), points);
      }
      points.clear();
    };
    size_t last = categories.size();
    for (const BreakdownBin& bin : bins_of(row.statistics)) {
      const size_t i =
          std::find(categories.begin(), categories.end(), key_of(bin)) - categories.begin();
      if (r >= bin.ssme.size() || !bin.ssme[r]) {
        flush();
        continue;
      }
      const double value = *bin.ssme[r];
      const std::string tip = fmt::format(
          "{} — {} {}: {} px ({} sequence{})", EntryLabel(*row.entry), segments ? "segment" : kind,
          segments ? bin.segment : fmt::format("[{:g}°, {:g}°)", bin.from, bin.to), Num(value),
          bin.sequences, bin.sequences == 1 ? "" : "s");
      if (segments) {
        const double height = f.y0() - y_of(value);
        out += fmt::format(
            "<rect class=\"bin-bar\" data-entry=\"{}\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" "
            "height=\"{:.1f}\" fill=\"{}\"{}><title>{}</title></rect>",
            HtmlEscape(row.entry->method.id), f.x0() + i * group + 6 + e * bar, y_of(value),
            std::max(bar - 1, 1.0), height, colour, LighterFill(style), HtmlEscape(tip));
        continue;
      }
      if (last != categories.size() && i != last + 1) flush();  // an empty bin breaks the line
      last = i;
      const double px = f.x0() + (i + 0.5) * group, py = y_of(value);
      points += fmt::format("{}{:.1f},{:.1f}", points.empty() ? "" : " ", px, py);
      out += fmt::format(
          "<circle class=\"bin-point\" data-entry=\"{}\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" "
          "fill=\"{}\"><title>{}</title></circle>",
          HtmlEscape(row.entry->method.id), px, py, std::min(3.0 + bin.sequences, 8.0), colour,
          HtmlEscape(tip));
    }
    flush();
  }
  out += "</svg>";
  return "<figure class=\"panel wide\">" + out + Legend(legend) + "</figure>";
}

// The breakdowns' section text: how many sequences stand behind each bin.
std::string BreakdownNote(const Leaderboard& board) {
  if (board.rows.empty()) return "";
  const EntryStatistics& stats = board.rows.front().statistics;
  size_t largest = 0;
  for (const std::vector<BreakdownBin>* bins : {&stats.yaw, &stats.pitch, &stats.segments}) {
    for (const BreakdownBin& bin : *bins) largest = std::max(largest, bin.sequences);
  }
  std::string out = fmt::format(
      "<p>The summary {} SSME-bar (docs/protocol.md 4.1) over the sequences of each bin: the view "
      "of the sequence's camera relative to the head at its first frame (yaw: positive towards "
      "the subject's left; pitch: positive from above; 15&#176; bins centred on multiples of "
      "15&#176;) and the benchmark's segments (docs/protocol.md 8.4). A dot's size grows with "
      "the number of sequences in its bin (tooltips give it).",
      HtmlEscape(board.rank_region));
  if (stats.sequences_without_view > 0) {
    out += fmt::format(" {} sequence{} of {} have no view.", stats.sequences_without_view,
                       stats.sequences_without_view == 1 ? "" : "s",
                       board.rows.front().entry->sequences.size());
  }
  out += "</p>\n";
  if (largest <= 2) {
    out += fmt::format(
        "<p class=\"note\">No bin holds more than {} sequence{}: these plots show how single "
        "views fared, not a trend over the view; a benchmark with more sequences per view is "
        "needed for that.</p>\n",
        largest, largest == 1 ? "" : "s");
  }
  return out;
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

// The error-map grids (the paper's Fig. 5, figures.h), one per sequence: inline while all of them
// together stay within kInlineMapBytes, else a link per sequence to its figure file, so that the
// report of a full benchmark stays small and quick to open (protocol 5.18).
std::string ErrorMapSection(const std::vector<MapGrid>& grids) {
  if (grids.empty()) return "<p>No error maps (run with --heatmaps FRAMES).</p>\n";
  size_t total = 0;
  for (const MapGrid& grid : grids) total += grid.svg.size();
  const bool inline_grids = total <= kInlineMapBytes;
  std::string out = fmt::format(
      "<p>Per sequence, a row per map frame: the GT (shaded render of the GT mesh), then the "
      "entries in leaderboard order, each tile cropped to the GT face's box (padded by 6%). "
      "TURBO colours of the mean over h of |f - f'| per pixel, black where the pixel is not in "
      "the valid set (docs/protocol.md 2.11). Full-resolution maps: error_maps/; the grids as "
      "standalone SVG files: figures/maps/.{}</p>\n",
      inline_grids ? ""
                   : fmt::format(" The {} grids ({:.1f} MB) are too large to embed: each sequence "
                                 "links to its grid.",
                                 grids.size(), total / 1e6));
  if (!inline_grids) out += "<ul id=\"map-links\">\n";
  for (size_t i = 0; i < grids.size(); ++i) {
    const MapGrid& grid = grids[i];
    const std::string file = MapGridFile(grid.sequence, i);
    if (inline_grids) {
      out += fmt::format(
          "<h3>{}</h3>\n<figure class=\"map-grid\">{}<figcaption><a href=\"{}\">{}"
          "</a></figcaption></figure>\n",
          HtmlEscape(grid.sequence), grid.svg, HtmlEscape(file), HtmlEscape(file));
    } else {
      out += fmt::format("<li><a class=\"map-link\" href=\"{}\">{}</a> ({} maps, {:.1f} MB)</li>\n",
                         HtmlEscape(file), HtmlEscape(grid.sequence), grid.maps,
                         grid.svg.size() / 1e6);
    }
  }
  if (!inline_grids) out += "</ul>\n";
  return out;
}

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #ccc;padding:3px 7px;
text-align:right}th{background:#f0f0f0;cursor:pointer;user-select:none}td:nth-child(-n+4){
text-align:left}td.null{color:#999;text-align:center}figure.panel{display:inline-block;
margin:0 1em 1em 0;vertical-align:top}.legend span{margin-right:1em;
font-size:12px;white-space:nowrap}.legend i{display:inline-block;width:12px;height:12px;
margin-right:4px;vertical-align:middle;box-sizing:border-box}.legend i.dashed{border:2px dashed}
figure.map-grid{margin:0 0 1.5em 0}figure.map-grid svg{max-width:100%;height:auto}
figcaption{font-size:12px}
span.ci{font-size:10px;color:#666;white-space:nowrap}span.ns-mark{color:#b35900;font-weight:bold}
td.ns{color:#b35900}tr.ns td{background:#fff4e5}p.note{color:#b35900})";

// Sort by a clicked header: numbers by data-v, text otherwise; empty (null) cells always last.
constexpr const char* kScript = R"(document.querySelectorAll('table.sortable').forEach(function(t){
t.querySelectorAll('th').forEach(function(th,i){th.addEventListener('click',function(){
var asc=th.dataset.dir!=='asc';th.dataset.dir=asc?'asc':'desc';var num=th.dataset.type==='num';
var b=t.tBodies[0];var rows=Array.from(b.rows);rows.sort(function(x,y){
var a=x.cells[i].dataset.v,c=y.cells[i].dataset.v;if(a===undefined&&c===undefined)return 0;
if(a===undefined)return 1;if(c===undefined)return -1;var r=num?(parseFloat(a)-parseFloat(c)):
a.localeCompare(c);return asc?r:-r;});rows.forEach(function(r){b.appendChild(r);});});});});)";

}  // namespace

HtmlReportFiles BuildHtmlReport(const Leaderboard& board) {
  const Styles styles = EntryStyles(board);
  HtmlReportFiles files;
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  files.figures.push_back({"figures/table2.svg", StandaloneSvg(Table2Svg(board))});
  std::vector<std::string> curves;
  for (size_t r = 0; r < regions.size(); ++r) {
    curves.push_back(CurveFigureSvg(board, regions[r], styles));
    files.figures.push_back({CurveFigureFile(regions[r], r), StandaloneSvg(curves.back())});
  }
  for (auto& [path, png] : GtRenderFiles(board)) files.figures.push_back({path, std::move(png)});
  const std::vector<MapGrid> grids = MapGrids(board);
  for (size_t i = 0; i < grids.size(); ++i) {
    files.figures.push_back({MapGridFile(grids[i].sequence, i), StandaloneSvg(grids[i].svg)});
  }

  std::string& out = files.html;
  out = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  out +=
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
      "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  out += "<title>SSME benchmark: " + HtmlEscape(board.benchmark) + "</title>\n<style>" +
         std::string(kStyle) + kFigureStyle + "</style></head><body>\n";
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
  out +=
      "<p>The figures for papers, as standalone SVG files beside this report: "
      "<a href=\"figures/table2.svg\">figures/table2.svg</a> (Table 2), figures/ssme_h_*.svg "
      "(the SSME<sub>h</sub> curves), figures/maps/*.svg (the error-map grids).</p>\n";
  out += "<h2>Leaderboard</h2>\n<p>Click a column header to sort.</p>\n" + LeaderboardTable(board);
  out +=
      "<h2>SSME<sub>h</sub> over the frame horizon h</h2>\n<p>Per region, one panel per "
      "category on one y range; a method and its smoothed entry share a colour, the smoothed "
      "entry dashed.</p>\n";
  for (size_t r = 0; r < regions.size(); ++r) {
    out += "<h3>" + HtmlEscape(regions[r]) + "</h3>\n<figure class=\"panel\">" + curves[r] +
           "</figure>\n";
  }
  out += "<h2>Per-region comparison</h2>\n<div>" + BarChart(board, false, styles) +
         BarChart(board, true, styles) + "</div>\n";
  out += fmt::format(
      "<h2>Spread over sequences</h2>\n<p>Box plots of the per-sequence values (docs/protocol.md "
      "8.1: box from the first to the third quartile, a line at the median, whiskers to the "
      "minimum and maximum; type 7 quartiles). Beside each box: the summary value (circle) and its "
      "95% bootstrap interval (bar; {} resamples of the sequences, docs/protocol.md 8.2).</p>\n",
      kBootstrapResamples);
  out += "<div>" + BoxChart(board, false, styles) + BoxChart(board, true, styles) + "</div>\n";
  out += "<h2>Adjacent ranks</h2>\n" + AdjacentRanks(board);
  out += "<h2>Breakdowns</h2>\n" + BreakdownNote(board) + "<div>";
  for (const char* kind : {"yaw", "pitch", "segment"}) out += BreakdownChart(board, kind, styles);
  out += "</div>\n";
  out +=
      "<h2>Coverage</h2>\n<p>Fraction of GT-covered pixels (over all frames) that the "
      "prediction also covers; a missing frame counts as uncovered.</p>\n" +
      CoverageTable(board);
  out += "<h2>Missing frames</h2>\n" + MissingFrames(board);
  out += "<h2>Adapter warnings</h2>\n" + AdapterWarnings(board);
  out += "<h2>Error maps</h2>\n<div>" + ErrorMapSection(grids) + "</div>\n";
  out += "<script>" + std::string(kScript) + "</script>\n</body></html>\n";
  return files;
}

std::string HtmlReport(const Leaderboard& board) { return BuildHtmlReport(board).html; }

}  // namespace ssme
