#pragma once

// Two runs compared entry by entry (`ssme_eval compare RUN_A RUN_B`, docs/cli.md "Comparing two
// runs"), as evo's results comparison does for trajectories: the entries of both runs matched by
// entry id, and per entry and region the summary SSME-bar, SSME_h (h = 1 .. the smaller N_H) and
// CD mean (protocol 4.1) of A and of B with the difference A - B (negative: A is lower). Where
// `compare A.json B.json` pairs two entries sequence by sequence with a test (protocol 8.3), this
// shows what changed between two runs: another tool version, other options, new predictions.
// Runs with different options are compared, not refused: the options that differ are listed.
//
// JSON ("ssme-run-comparison/1", schemas/run_comparison.schema.json):
//   {"schema", "difference": "a - b",
//    "a": {"run": label, "benchmark", "config", "entries": n}, "b": {...},
//    "config_differences": [{"field", "a", "b"}], "regions": [common regions, A's order],
//    "only_a": [ids], "only_b": [ids],
//    "entries": [{"id", "method", "category",
//                 "regions": {<region>: {"ssme": delta, "cd": delta,
//                                        "ssme_h": {"a": [..], "b": [..], "difference": [..]}}}}]}
//   delta = {"a": x|null, ["a_reason"], "b": x|null, ["b_reason"], "difference": x|null}
// Entries in A's order (its leaderboard order when read from an output folder).

#include <optional>
#include <string>
#include <vector>

#include "benchmark/result_codec.h"
#include "benchmark/results.h"
#include "reports/leaderboard.h"

namespace ssme {

inline constexpr const char* kRunComparisonSchema = "ssme-run-comparison/1";

struct ValueDelta {
  std::optional<double> a, b;
  std::string a_reason, b_reason;  // why a value is null
  std::optional<double> Difference() const {
    return a && b ? std::optional<double>(*a - *b) : std::nullopt;
  }
};

struct RegionDelta {
  std::string region;
  ValueDelta ssme, cd;
  std::vector<ValueDelta> ssme_h;  // h = 1 .. min(N_H of A, N_H of B)
};

struct EntryDelta {
  const EntryResult* a = nullptr;
  const EntryResult* b = nullptr;
  std::vector<RegionDelta> regions;  // RunComparison::regions
};

struct RunComparison {
  std::string label_a, label_b;          // the runs as given (folders or files)
  const EntryResult* first_a = nullptr;  // config and benchmark of each run (null: no entries)
  const EntryResult* first_b = nullptr;
  size_t entries_a = 0, entries_b = 0;
  std::vector<ConfigDifference> config_differences;  // ConfigDifferences(all) of the runs
  std::vector<std::string> regions;                  // in both runs, A's order
  std::vector<std::string> only_a, only_b;           // entry ids in one run only
  std::vector<EntryDelta> entries;                   // in both runs, A's order
};

// `a` and `b` must outlive the comparison. InputError when the entries of one run are not
// comparable with each other (protocol 5.16) or share an id, or when no entry is in both runs.
RunComparison CompareRuns(const std::vector<EntryResult>& a, const std::vector<EntryResult>& b,
                          const std::string& label_a, const std::string& label_b);

ordered_json RunComparisonJson(const RunComparison& comparison);
// Per entry and region: SSME-bar, the largest |difference| of SSME_h and CD mean, A, B and A - B,
// every line at most `width` columns.
std::string RunComparisonText(const RunComparison& comparison, size_t width = 100);
// The same as a Markdown table, with the h of the largest SSME_h difference.
std::string RunComparisonMarkdown(const RunComparison& comparison);

}  // namespace ssme
