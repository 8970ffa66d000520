#include "reports/leaderboard.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "reports/results_file.h"
#include "sample_results.h"

using namespace ssme;
using test::SampleEntry;

TEST_CASE("Ranking: by face SSME within category, single-image first, nulls last") {
  std::vector<EntryResult> results = {
      SampleEntry("B", "b", "sequence", 2.0, 1.0),
      SampleEntry("A", "a", "single-image", 5.0, 1.5),
      SampleEntry("Null", "n", "single-image", std::nullopt, 1.0),
      SampleEntry("C", "c", "single-image", 3.0, 1.2),
      SampleEntry("A", "a_smoothed", "sequence", 4.0, 1.5),
  };
  const Leaderboard board = BuildLeaderboard(results);
  REQUIRE(board.rows.size() == 5);
  CHECK(board.rank_region == "face");
  CHECK(board.categories == std::vector<std::string>{"single-image", "sequence"});
  std::vector<std::string> ids;
  for (const LeaderboardRow& row : board.rows) ids.push_back(row.entry->method.id);
  CHECK(ids == std::vector<std::string>{"c", "a", "n", "b", "a_smoothed"});
  CHECK(board.rows[0].rank == 1);
  CHECK(board.rows[1].rank == 2);
  CHECK_FALSE(board.rows[2].rank.has_value());
  CHECK(board.rows[3].rank == 1);
  CHECK(board.rows[4].rank == 2);

  const ordered_json json = LeaderboardJson(board);
  CHECK(json["schema"] == "ssme-leaderboard/1");
  CHECK(json["benchmark"] == "demo");
  const ordered_json& entries = json["entries"];
  REQUIRE(entries.size() == 5);
  for (const char* key : {"rank", "method", "category", "ssme", "cd", "ssme_h"}) {
    CHECK(entries[0].contains(key));
  }
  CHECK(entries[0]["method"] == "C");
  CHECK(entries[0]["ssme"]["face"] == 3.0);
  CHECK(entries[0]["cd"]["face"] == 1.2);
  CHECK(entries[0]["ssme_h"]["face"].size() == 3);
  CHECK(entries[2]["rank"].is_null());
  CHECK(entries[2]["ssme"]["face"].is_null());
  CHECK(entries[2]["ssme_reason"]["face"] == "not modelled by the prediction");
  CHECK(entries[2]["coverage"]["face"].is_number());
  CHECK(entries[0]["missing_frames"] == 1);
  CHECK(json.dump().find("NaN") == std::string::npos);
}

TEST_CASE("Ties are broken by name, then id") {
  std::vector<EntryResult> results = {SampleEntry("Z", "z", "sequence", 1.0, 1.0),
                                      SampleEntry("Y", "y", "sequence", 1.0, 1.0)};
  const Leaderboard board = BuildLeaderboard(results);
  CHECK(board.rows[0].entry->method.id == "y");
  CHECK(board.rows[1].rank == 2);
}

TEST_CASE("Results that are not comparable are rejected") {
  std::vector<EntryResult> results = {SampleEntry("A", "a", "sequence", 1.0, 1.0),
                                      SampleEntry("B", "b", "sequence", 1.0, 1.0)};
  results[1].config.num_windows = 30;
  CHECK_THROWS_AS(BuildLeaderboard(results), InputError);
  results[1] = SampleEntry("A2", "a", "sequence", 1.0, 1.0);
  CHECK_THROWS_AS(BuildLeaderboard(results), InputError);  // duplicate id
}

TEST_CASE("Two results of one name in one category are rejected (ambiguous table rows)") {
  // e.g. `ssme_eval leaderboard` over results of two runs; the tables would drop one of them.
  std::vector<EntryResult> results = {SampleEntry("Same", "a", "sequence", 1.0, 1.0),
                                      SampleEntry("Same", "b", "sequence", 2.0, 1.0)};
  CHECK_THROWS_WITH(BuildLeaderboard(results), Catch::Contains("\"a\" and \"b\""));
  results[1].method.category = "single-image";  // one row, two blocks: fine
  CHECK(BuildLeaderboard(results).rows.size() == 2);
  results[1].method.category = "sequence";
  results[1].method.temporal_sigma = 2;  // a method and its smoothed entry: fine
  CHECK(BuildLeaderboard(results).rows.size() == 2);
  results.push_back(SampleEntry("Same", "c", "sequence", 3.0, 1.0));
  results[2].method.temporal_sigma = 1;  // two smoothed entries of one name: ambiguous
  CHECK_THROWS_AS(BuildLeaderboard(results), InputError);
}

TEST_CASE("Results files: schema fields, nulls with reasons, round trip") {
  const EntryResult entry = SampleEntry("A", "a", "single-image", 2.0, 1.0, false);
  const ordered_json json = ResultsJson(entry);
  CHECK(json["schema"] == "ssme-results/1");
  for (const char* key : {"name", "category", "adapter", "folder", "temporal_sigma"}) {
    CHECK(json["method"].contains(key));
  }
  for (const char* key : {"windows", "stride", "min_coverage", "cd_alignment", "tool_version"}) {
    CHECK(json["config"].contains(key));
  }
  const ordered_json& ears = json["summary"]["ears"];
  CHECK(ears["ssme"].is_null());
  CHECK(ears["ssme_reason"] == "not modelled by the prediction");
  CHECK(ears["ssme_h"].size() == 3);
  CHECK(ears["ssme_h"][0].is_null());
  CHECK(ears["coverage"].is_number());
  CHECK(ears["cd"].is_null());
  CHECK(ears["cd_reason"].is_string());
  const ordered_json& face = json["summary"]["face"];
  CHECK(face["cd"]["mean"] == 1.0);
  CHECK(face.contains("windows_used"));
  const ordered_json& seq = json["sequences"][0];
  CHECK(seq["id"] == "seq01");
  CHECK(seq["frames"] == 4);
  CHECK(seq["missing_frames"] == ordered_json::array({"000003"}));
  CHECK(seq["regions"]["face"]["ssme"] == 2.0);

  const EntryResult back = ParseResultsJson(ordered_json::parse(json.dump()), "x.json");
  CHECK(ResultsJson(back).dump() == json.dump());
  ordered_json bad = json;
  bad["schema"] = "ssme-results/0";
  CHECK_THROWS_AS(ParseResultsJson(bad, "x.json"), InputError);
  bad = json;
  bad["summary"].erase("nose");
  CHECK_THROWS_AS(ParseResultsJson(bad, "x.json"), InputError);
}

TEST_CASE("Results files: the error maps' fixed colour scale (--heatmap-max)") {
  EntryResult entry = SampleEntry("A", "a", "single-image", 2.0, 1.0);
  ordered_json json = ResultsJson(entry);
  CHECK(json["config"]["heatmap_max"].is_null());  // each map's own scale
  entry.config.heatmap_max = 2.5;
  json = ResultsJson(entry);
  CHECK(json["config"]["heatmap_max"] == 2.5);
  CHECK(ParseResultsJson(ordered_json::parse(json.dump()), "x.json").config.heatmap_max == 2.5);
  // Results written before the option existed have no field: each map's own scale.
  json["config"].erase("heatmap_max");
  CHECK(ParseResultsJson(json, "x.json").config.heatmap_max == 0);
  for (const ordered_json& bad : {ordered_json(-1.0), ordered_json(0.0), ordered_json("2")}) {
    json["config"]["heatmap_max"] = bad;
    CHECK_THROWS_AS(ParseResultsJson(json, "x.json"), InputError);
  }
  // An error map's count of pixels with a window round-trips; older files have none (-1).
  ErrorMapImage map;
  map.frame = "000000";
  map.vmax = 1;
  map.valid_pixels = 0;
  entry.sequences[0].error_maps = {map};
  json = ResultsJson(entry);
  CHECK(json["sequences"][0]["error_maps"][0]["valid_pixels"] == 0);
  CHECK(ParseResultsJson(json, "x.json").sequences[0].error_maps[0].valid_pixels == 0);
  json["sequences"][0]["error_maps"][0].erase("valid_pixels");
  CHECK(ParseResultsJson(json, "x.json").sequences[0].error_maps[0].valid_pixels == -1);
  json["sequences"][0]["error_maps"][0]["valid_pixels"] = -3;
  CHECK_THROWS_AS(ParseResultsJson(json, "x.json"), InputError);
  json["sequences"][0]["error_maps"][0]["valid_pixels"] = 0;
  // The colour scale changes pictures, not numbers: such results stay comparable.
  std::vector<EntryResult> results = {entry, SampleEntry("B", "b", "single-image", 1.0, 1.0)};
  CHECK(BuildLeaderboard(results).rows.size() == 2);
}
