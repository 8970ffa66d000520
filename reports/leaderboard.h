#pragma once

// The leaderboard (SPEC 5, "ssme-leaderboard/1") and the ranking every report shares: entries are
// grouped by category ("single-image" first, then "sequence", then any other in name order) and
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
//                 "results": "results/<id>.json"}]}

#include <optional>
#include <string>
#include <vector>

#include "benchmark/result_json.h"
#include "benchmark/results.h"

namespace ssme {

inline constexpr const char* kLeaderboardSchema = "ssme-leaderboard/1";

struct LeaderboardRow {
  const EntryResult* entry = nullptr;
  std::optional<int> rank;  // within the category; null when the rank value is null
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

// Category display order: single-image, sequence, then the rest by name.
int CategoryOrder(const std::string& category);

}  // namespace ssme
