#include "reports/terminal_table.h"

#include <fmt/format.h>

#include <algorithm>

#include "reports/tables.h"

namespace ssme {
namespace {

std::string TableValue(const std::optional<double>& value, bool partial) {
  if (!value) return "-";
  return fmt::format("{:.3f}{}", *value, partial ? "*" : "");
}

}  // namespace

size_t TerminalWidth(const std::string& text) {
  return static_cast<size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  }));
}

std::string FitTerminalWidth(const std::string& text, size_t width) {
  if (TerminalWidth(text) <= width) return text;
  if (width == 0) return "";
  std::string out;
  size_t points = 0;
  for (char c : text) {
    const bool starts = (static_cast<unsigned char>(c) & 0xC0) != 0x80;
    if (starts && ++points > width - 1) break;
    out += c;
  }
  return out + "~";
}

std::string PadTerminalWidth(const std::string& text, size_t width, bool right) {
  const size_t fill = width > TerminalWidth(text) ? width - TerminalWidth(text) : 0;
  return right ? std::string(fill, ' ') + text : text + std::string(fill, ' ');
}

std::string TerminalTable(const Leaderboard& board, size_t width) {
  const std::string& region = board.rank_region;
  const std::vector<std::string> header = {"entry",
                                           "category",
                                           "rank",
                                           fmt::format("SSME {} px", region),
                                           fmt::format("CD {} mm", region),
                                           fmt::format("cov {}", region),
                                           "missing"};
  std::vector<std::vector<std::string>> rows;
  bool any_partial = false;
  for (const LeaderboardRow& row : board.rows) {
    const EntryResult& entry = *row.entry;
    const RegionResult* r = FindRegion(entry, region);
    size_t missing = 0;
    for (const SequenceResult& sequence : entry.sequences)
      missing += sequence.missing_frames.size();
    const size_t all = entry.sequences.size();
    const bool ssme_partial = r && r->ssme && SequencesAveraged(*r, false) < all;
    const bool cd_partial = r && r->cd && SequencesAveraged(*r, true) < all;
    any_partial = any_partial || ssme_partial || cd_partial;
    rows.push_back(
        {entry.method.id, entry.method.category, row.rank ? std::to_string(*row.rank) : "-",
         TableValue(r ? r->ssme : std::nullopt, ssme_partial),
         TableValue(r && r->cd ? std::optional<double>(r->cd->mean) : std::nullopt, cd_partial),
         r ? fmt::format("{:.3f}", r->coverage) : "-", std::to_string(missing)});
  }
  // Column widths: the widest cell; the entry column takes what the others leave.
  std::vector<size_t> widths(header.size());
  for (size_t c = 0; c < header.size(); ++c) {
    widths[c] = TerminalWidth(header[c]);
    for (const auto& row : rows) widths[c] = std::max(widths[c], TerminalWidth(row[c]));
  }
  widths[1] = std::min<size_t>(widths[1], 12);
  const size_t separators = 2 * (header.size() - 1);
  size_t others = separators;
  for (size_t c = 1; c < widths.size(); ++c) others += widths[c];
  const size_t room = width > others ? width - others : 0;
  widths[0] = std::clamp<size_t>(std::min(widths[0], room), 5, std::max<size_t>(widths[0], 5));
  auto line = [&](const std::vector<std::string>& cells) {
    std::string out;
    for (size_t c = 0; c < cells.size(); ++c) {
      out += (c ? "  " : "") +
             PadTerminalWidth(FitTerminalWidth(cells[c], widths[c]), widths[c], c >= 2);
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out + "\n";
  };
  std::string out = line(header);
  for (const auto& row : rows) out += line(row);
  if (any_partial) {
    out += FitTerminalWidth("* averages fewer than all sequences (docs/protocol.md 4.2)", width) +
           "\n";
  }
  return out;
}

}  // namespace ssme
