#pragma once

// The leaderboard (protocol 5, "ssme-leaderboard/1") and the ranking every report shares: entries
// are grouped by category ("single-image" first, then "sequence", then any other in name order) and
// ranked within their category by the summary SSME-bar of the rank region ("face"; the first
// region if the topology has none), ascending; entries whose value is null come last with rank
// null. Ties (and nulls) are ordered by method name, then entry id, so the order is total and
// reproducible.
//   {"schema": "ssme-leaderboard/1", "benchmark", "rank_region", "regions": [...], "config",
//    "entries": [{"rank", "id", "method", "category", "adapter", "folder", "temporal_sigma",
//                 "ssme": {<region>: x|null}, "ssme_reason": {<region>: why} (nulls only),
//                 "cd": {<region>: mean|null}, "cd_reason": {...}, "coverage": {<region>: x},
//                 "ssme_h": {<region>: [N_H values|null]}, "sequences" (count),
//                 "ssme_sequences", "cd_sequences": {<region>: sequences the value averages},
//                 "missing_frames": total,
//                 "results": "results/<id>.json", then the statistics of protocol 8:
//                 "ssme_spread", "cd_spread": {<region>: spread|null}, "ssme_ci", "cd_ci":
//                 {<region>: [lo, hi]|null}, "ssme_ci_reason", "cd_ci_reason" (nulls only),
//                 "vs_next": paired|null}], "statistics": {the fixed choices of protocol 8}}

#include <optional>
#include <string>
#include <vector>

#include "benchmark/result_codec.h"
#include "benchmark/results.h"
#include "benchmark/statistics.h"

namespace ssme {

inline constexpr const char* kLeaderboardSchema = "ssme-leaderboard/1";

struct LeaderboardRow {
  const EntryResult* entry = nullptr;
  std::optional<int> rank;  // within the category; null when the rank value is null
  // Spread, intervals and breakdowns of the entry (protocol 8).
  EntryStatistics statistics;
  // The paired comparison of the rank region's per-sequence SSME-bar with the next ranked entry of
  // the category, this entry minus that one (protocol 8.3); null for the last ranked entry.
  std::optional<PairedComparison> vs_next;
  const EntryResult* next = nullptr;
};

struct Leaderboard {
  std::string benchmark;
  std::string rank_region;
  std::vector<std::string> regions;
  std::vector<std::string> categories;  // in display order, only those present
  std::vector<LeaderboardRow> rows;     // category blocks in display order, ranked within
};

// The summary region of `entry` named `region`, or nullptr.
const RegionResult* FindRegion(const EntryResult& entry, const std::string& region);

// `results` must outlive the leaderboard. InputError if entries disagree on the benchmark, the
// regions or an option that changes numbers (windows, stride, min_coverage, cd_alignment,
// cd_every), or two entries share an id.
Leaderboard BuildLeaderboard(const std::vector<EntryResult>& results);

ordered_json LeaderboardJson(const Leaderboard& leaderboard);

// A field on which two results differ, with both values as text.
struct ConfigDifference {
  std::string field, a, b;
};

// The benchmark, the regions and the options that change numbers (windows, stride, min_coverage,
// cd_alignment, cd_every, sequence_filter) where `a` and `b` differ, in that order; with `all`
// also strict, heatmap_frames, heatmap_max and tool_version.
std::vector<ConfigDifference> ConfigDifferences(const EntryResult& a, const EntryResult& b,
                                                bool all);

// InputError unless `a` and `b` can be ranked or compared together: the same benchmark, regions
// and options windows, stride, min_coverage, cd_alignment, cd_every and sequence_filter (protocol
// 5.16). The message names every difference with both values and both results files
// (EntryResult::source, else the entry id).
void CheckComparable(const EntryResult& a, const EntryResult& b);

// The row of `entry`, or nullptr.
const LeaderboardRow* FindRow(const Leaderboard& leaderboard, const EntryResult* entry);

// Category display order: single-image, sequence, then the rest by name.
int CategoryOrder(const std::string& category);

}  // namespace ssme
