#include "reports/tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>

#include "core/error.h"
#include "reports/statistics_json.h"

namespace ssme {

std::vector<std::string> TableRegionOrder(const std::vector<std::string>& regions) {
  std::vector<std::string> order;
  for (const char* name : {"face", "mouth", "nose", "eyes", "ears"}) {
    if (std::find(regions.begin(), regions.end(), name) != regions.end()) order.push_back(name);
  }
  for (const std::string& name : regions) {
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }
  return order;
}

std::string CategoryTitle(const std::string& category) {
  if (category == "single-image") return "No temporal information sharing (single image)";
  if (category == "sequence") return "With temporal information sharing (sequence)";
  return category;
}

TableLayout BuildTableLayout(const Leaderboard& board) {
  TableLayout layout;
  const std::vector<std::string> regions = TableRegionOrder(board.regions);
  for (const std::string& category : board.categories) {
    for (bool is_cd : {true, false}) {
      for (const std::string& region : regions) layout.columns.push_back({category, is_cd, region});
    }
  }
  // Rows keyed by method name (one row per method, its single-image and sequence entries side by
  // side as in the paper's Table 2), in order of first appearance. A smoothed entry takes its
  // method's row unless that row's sequence cell holds an entry of its own (a sequence method
  // with temporal_sigma, protocol 5): then it gets the row "<name> (smoothed)". BuildLeaderboard
  // keeps (name, category, smoothed) unique, so no cell is claimed twice.
  std::vector<std::string> keys;
  std::map<std::string, std::map<std::string, const EntryResult*>> cells;
  auto place = [&](const std::string& key, const EntryResult* entry) {
    if (!cells.count(key)) keys.push_back(key);
    const auto [it, inserted] = cells[key].emplace(entry->method.category, entry);
    if (!inserted) {  // e.g. a method that is itself named "<name> (smoothed)"
      throw InputError(
          fmt::format("entries \"{}\" and \"{}\" would share the table row \"{}\" in "
                      "category \"{}\"; rename one method",
                      it->second->method.id, entry->method.id, key, entry->method.category));
    }
  };
  for (bool smoothed : {false, true}) {
    for (const LeaderboardRow& row : board.rows) {
      const MethodInfo& method = row.entry->method;
      if ((method.temporal_sigma > 0) != smoothed) continue;
      const bool taken = cells.count(method.name) && cells[method.name].count(method.category);
      place(taken ? method.name + " (smoothed)" : method.name, row.entry);
    }
  }
  std::vector<std::vector<std::optional<double>>> values;
  for (const std::string& key : keys) {
    TableLayout::Row row;
    row.method = key;
    std::vector<std::optional<double>> row_values;
    for (const TableLayout::Column& column : layout.columns) {
      std::optional<double> value;
      std::optional<Interval> interval;
      bool partial = false;
      auto it = cells[key].find(column.category);
      if (it != cells[key].end()) {
        if (const RegionResult* region = FindRegion(*it->second, column.region)) {
          if (column.is_cd) {
            if (region->cd) value = region->cd->mean;
          } else {
            value = region->ssme;
          }
          partial =
              value && SequencesAveraged(*region, column.is_cd) < it->second->sequences.size();
          const LeaderboardRow* board_row = FindRow(board, it->second);
          const size_t r = region - it->second->summary.data();
          if (value && board_row && r < board_row->statistics.regions.size()) {
            const RegionStatistics& stats = board_row->statistics.regions[r];
            interval = column.is_cd ? stats.cd_ci : stats.ssme_ci;
          }
        }
      }
      row.cells.push_back(value ? TableValue(*value) : "-");
      row.partial.push_back(partial);
      row.intervals.push_back(interval ? IntervalText(*interval) : "");
      row_values.push_back(value);
    }
    layout.rows.push_back(std::move(row));
    values.push_back(std::move(row_values));
  }
  for (size_t c = 0; c < layout.columns.size(); ++c) {
    std::vector<std::optional<double>> column;
    for (const std::vector<std::optional<double>>& row_values : values) {
      column.push_back(row_values[c]);
    }
    const std::vector<bool> best = BestCells(column);
    for (size_t r = 0; r < layout.rows.size(); ++r) layout.rows[r].best.push_back(best[r]);
  }
  return layout;
}

std::string TableValue(double value) { return fmt::format("{:.2f}", value); }

std::vector<bool> BestCells(const std::vector<std::optional<double>>& column) {
  std::vector<std::optional<double>> shown;
  std::optional<double> best;
  for (const std::optional<double>& value : column) {
    shown.push_back(value ? std::optional<double>(std::strtod(TableValue(*value).c_str(), nullptr))
                          : std::nullopt);
    if (shown.back() && (!best || *shown.back() < *best)) best = shown.back();
  }
  std::vector<bool> out;
  for (const std::optional<double>& value : shown) out.push_back(value && *value == *best);
  return out;
}

size_t SequencesAveraged(const RegionResult& region, bool cd) {
  if (cd) return region.cd ? region.cd->count : 0;
  return region.ssme ? static_cast<size_t>(region.sequences_used) : 0;
}

bool AnyPartial(const TableLayout& layout) {
  for (const TableLayout::Row& row : layout.rows) {
    for (bool partial : row.partial) {
      if (partial) return true;
    }
  }
  return false;
}

std::string MarkdownEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      out += ' ';
    } else if (std::string("|\\`*_[]<>").find(c) != std::string::npos) {
      out += '\\';
      out += c;
    } else {
      out += c;
    }
  }
  return out;
}

std::string LatexEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "\\&";
        break;
      case '%':
        out += "\\%";
        break;
      case '$':
        out += "\\$";
        break;
      case '#':
        out += "\\#";
        break;
      case '_':
        out += "\\_";
        break;
      case '{':
        out += "\\{";
        break;
      case '}':
        out += "\\}";
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      case '\\':
        out += "\\textbackslash{}";
        break;
      case '<':
        out += "\\textless{}";
        break;
      case '>':
        out += "\\textgreater{}";
        break;
      // Typed as is, LaTeX's default OT1 fonts print these as an em dash and a closing quote.
      case '|':
        out += "\\textbar{}";
        break;
      case '"':
        out += "\\textquotedbl{}";
        break;
      default:
        if (static_cast<unsigned char>(c) >= 0x20) out += c;
    }
  }
  return out;
}

namespace {

// " [lo, hi]" after the (bold or plain) value when asked for and present, else "".
std::string IntervalSuffix(const TableLayout::Row& row, size_t c, const TableOptions& options) {
  if (!options.intervals || row.intervals[c].empty()) return "";
  return " " + row.intervals[c];
}

bool AnyInterval(const TableLayout& layout) {
  for (const TableLayout::Row& row : layout.rows) {
    for (const std::string& interval : row.intervals) {
      if (!interval.empty()) return true;
    }
  }
  return false;
}

}  // namespace

std::string MarkdownTable(const Leaderboard& board, const TableOptions& options) {
  const TableLayout layout = BuildTableLayout(board);
  std::string out = fmt::format(
      "Benchmark: {}. CD in mm, SSME (mean over h = 1..N_H) in pixels; "
      "lower is better, best in bold, \"-\" = not available.\n\n",
      MarkdownEscape(board.benchmark));
  std::string header = "| Method |", rule = "|---|";
  for (const TableLayout::Column& column : layout.columns) {
    header += fmt::format(" {} {} {} |", column.category, column.is_cd ? "CD (mm)" : "SSME (px)",
                          column.region);
    rule += "---:|";
  }
  out += header + "\n" + rule + "\n";
  for (const TableLayout::Row& row : layout.rows) {
    out += "| " + MarkdownEscape(row.method) + " |";
    for (size_t c = 0; c < row.cells.size(); ++c) {
      const std::string cell = row.cells[c] + (row.partial[c] ? kPartialMark : "");
      const std::string interval = IntervalSuffix(row, c, options);
      out += row.best[c] ? fmt::format(" **{}**{} |", cell, interval)
                         : fmt::format(" {}{} |", cell, interval);
    }
    out += "\n";
  }
  if (AnyPartial(layout))
    out += fmt::format("\n{} {}\n", kPartialMark, MarkdownEscape(kPartialNote));
  if (options.intervals && AnyInterval(layout)) {
    out += fmt::format("\n{}\n", MarkdownEscape(kIntervalNote));
  }
  return out;
}

std::string LatexTable(const Leaderboard& board, const TableOptions& options) {
  const TableLayout layout = BuildTableLayout(board);
  const size_t per_block = TableRegionOrder(board.regions).size();
  std::string definition = "l";
  for (size_t b = 0; b < board.categories.size() * 2; ++b)
    definition += "|" + std::string(per_block, 'c');
  std::string out;
  out += "% Generated by ssme_eval: " + LatexEscape(board.benchmark) + "\n";
  out += "\\begin{tabular}{" + definition + "}\n\\hline\n";
  std::string blocks = " ", metrics = " ", regions = "Method";
  for (size_t b = 0; b < board.categories.size(); ++b) {
    const bool last = b + 1 == board.categories.size();
    blocks += fmt::format(" & \\multicolumn{{{}}}{{c{}}}{{{}}}", 2 * per_block, last ? "" : "|",
                          LatexEscape(CategoryTitle(board.categories[b])));
    metrics += fmt::format(" & \\multicolumn{{{}}}{{c|}}{{CD (mm) $\\downarrow$}}", per_block);
    metrics += fmt::format(" & \\multicolumn{{{}}}{{c{}}}{{SSME (px) $\\downarrow$}}", per_block,
                           last ? "" : "|");
  }
  for (const TableLayout::Column& column : layout.columns) {
    regions += " & " + LatexEscape(column.region);
  }
  out += blocks + " \\\\\n" + metrics + " \\\\\n" + regions + " \\\\\n\\hline\n";
  for (const TableLayout::Row& row : layout.rows) {
    out += LatexEscape(row.method);
    for (size_t c = 0; c < row.cells.size(); ++c) {
      const std::string cell = row.cells[c] + (row.partial[c] ? "$^\\dagger$" : "");
      out += row.best[c] ? " & \\textbf{" + cell + "}" : " & " + cell;
      if (options.intervals && !row.intervals[c].empty()) {
        out += " {\\scriptsize " + row.intervals[c] + "}";
      }
    }
    out += " \\\\\n";
  }
  out += "\\hline\n\\end{tabular}\n";
  if (AnyPartial(layout))
    out += "\\par{\\footnotesize $^\\dagger$ " + LatexEscape(kPartialNote) + "}\n";
  if (options.intervals && AnyInterval(layout)) {
    out += "\\par{\\footnotesize " + LatexEscape(kIntervalNote) + "}\n";
  }
  return out;
}

}  // namespace ssme
