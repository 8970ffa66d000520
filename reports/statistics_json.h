#pragma once

// JSON of the statistics of protocol 8 (benchmark/statistics.h) in the results (5.15), the
// leaderboard (5.16) and the comparison file of `ssme_eval compare` ("ssme-comparison/1", 8.3),
// and the comparison's text table.
//   spread:     {"sequences", "min", "q1", "median", "q3", "max"} | null
//   interval:   [lo, hi] | null
//   paired:     {"pairs", "mean_difference" | null, ["reason"], "ci": interval, ["ci_reason"],
//                "p", "p_method": "exact" | "monte-carlo", "p_count", "p_total", "significant"}
//   statistics: the fixed choices of protocol 8 (quantile rule, resamples, confidence, seed,
//               stream, sign-flip rule, view bin width)

#include <string>

#include "benchmark/result_codec.h"
#include "benchmark/statistics.h"

namespace ssme {

inline constexpr const char* kComparisonSchema = "ssme-comparison/1";

ordered_json StatisticsMethodJson();
ordered_json SpreadJson(const std::optional<Spread>& spread, const std::string& what);
ordered_json IntervalJson(const std::optional<Interval>& interval, const std::string& what);
ordered_json PairedJson(const PairedComparison& comparison, const std::string& what);

// Appends "ssme_spread", "ssme_ci", "cd_spread", "cd_ci" (with a "<field>_reason" beside each
// null) to a summary region object of the results.
void AppendRegionStatistics(const RegionStatistics& statistics, ordered_json* region);

// {"yaw": [bins], "pitch": [bins], "segment": [bins], "sequences_without_view",
//  "sequences_without_segment"}; a bin: {"bin", "from", "to"} or {"segment"}, then "sequences",
// "ssme": {<region>: x|null}, "ssme_reason": {<region>: why} (nulls only).
ordered_json BreakdownsJson(const EntryStatistics& statistics,
                            const std::vector<std::string>& region_names);

// The comparison of a and b (protocol 8.3) and its text table. `file_a`, `file_b`: the results
// files as given on the command line.
ordered_json ComparisonJson(const EntryResult& a, const EntryResult& b,
                            const EntryComparison& comparison, const std::string& file_a,
                            const std::string& file_b);
std::string ComparisonTable(const EntryResult& a, const EntryResult& b,
                            const EntryComparison& comparison);

// "[lo, hi]" with two decimals, the tables' and report's form of an interval.
std::string IntervalText(const Interval& interval, int decimals = 2);
// "0.25 (2/8, exact)" or "0.0012 (Monte Carlo, 9999 sign patterns)".
std::string PValueText(const SignFlipTest& test);

}  // namespace ssme
