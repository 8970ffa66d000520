#pragma once

// The numbers of a run in a terminal: after an evaluation, a merge or a leaderboard rebuild,
// ssme_eval prints this table on stderr (unless --quiet), so that a run shows its figures without
// opening leaderboard.md (whose 21 columns do not fit a terminal). One line per leaderboard entry,
// in leaderboard order, every line at most `width` columns (code points):
//
//   entry            category      rank  SSME face px  CD face mm  cov face  missing
//   flowface_like    sequence         1         0.412       1.234     0.961        0
//
// SSME-bar and CD mean (protocol 4.1) and coverage of the rank region with three decimals, "-"
// for null (and for an unranked entry's rank); "*" after a value that averages fewer than all the
// entry's sequences (protocol 4.2), explained under the table; missing: the entry's missing
// predicted frames over all sequences. Entry ids longer than their column are cut, ending in "~".

#include <string>

#include "reports/leaderboard.h"

namespace ssme {

std::string TerminalTable(const Leaderboard& leaderboard, size_t width = 100);

// The width of UTF-8 text in a terminal, counted in code points.
size_t TerminalWidth(const std::string& text);
// `text` cut to `width` code points (width >= 1), the last one "~" when cut.
std::string FitTerminalWidth(const std::string& text, size_t width);
// `text` padded with spaces to `width` code points, on the left when `right` (numbers).
std::string PadTerminalWidth(const std::string& text, size_t width, bool right);

}  // namespace ssme
