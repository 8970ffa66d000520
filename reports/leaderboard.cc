#include "reports/leaderboard.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "reports/statistics_json.h"

namespace ssme {

const RegionResult* FindRegion(const EntryResult& entry, const std::string& region) {
  for (const RegionResult& r : entry.summary) {
    if (r.name == region) return &r;
  }
  return nullptr;
}

int CategoryOrder(const std::string& category) {
  if (category == "single-image") return 0;
  if (category == "sequence") return 1;
  return 2;
}

namespace {

std::string JoinedList(const std::vector<std::string>& items) {
  std::string out = "[";
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out + "]";
}

std::string FrameList(const std::vector<int>& frames) {
  std::vector<std::string> items;
  for (int frame : frames) items.push_back(std::to_string(frame));
  return JoinedList(items);
}

// Where a result comes from, for messages: its file, else its entry id.
std::string ResultLabel(const EntryResult& entry) {
  return entry.source.empty() ? fmt::format("entry \"{}\"", entry.method.id) : entry.source;
}

}  // namespace

std::vector<ConfigDifference> ConfigDifferences(const EntryResult& first, const EntryResult& entry,
                                                bool all) {
  const EvalConfig& a = first.config;
  const EvalConfig& b = entry.config;
  std::vector<ConfigDifference> differences;
  auto add = [&](const char* field, const std::string& x, const std::string& y) {
    if (x != y) differences.push_back({field, x, y});
  };
  add("benchmark", "\"" + first.benchmark + "\"", "\"" + entry.benchmark + "\"");
  add("regions", JoinedList(first.region_names), JoinedList(entry.region_names));
  add("windows", std::to_string(a.num_windows), std::to_string(b.num_windows));
  add("stride", std::to_string(a.stride), std::to_string(b.stride));
  add("min_coverage", fmt::format("{}", a.min_coverage), fmt::format("{}", b.min_coverage));
  add("cd_alignment", a.cd_alignment, b.cd_alignment);
  add("cd_every", std::to_string(a.cd_every), std::to_string(b.cd_every));
  add("sequence_filter", JoinedList(a.sequence_filter), JoinedList(b.sequence_filter));
  if (all) {
    add("strict", a.strict ? "true" : "false", b.strict ? "true" : "false");
    add("heatmap_frames", FrameList(a.heatmap_frames), FrameList(b.heatmap_frames));
    add("heatmap_max", a.heatmap_max > 0 ? fmt::format("{}", a.heatmap_max) : "null",
        b.heatmap_max > 0 ? fmt::format("{}", b.heatmap_max) : "null");
    add("tool_version", a.tool_version, b.tool_version);
  }
  return differences;
}

void CheckComparable(const EntryResult& first, const EntryResult& entry) {
  const std::vector<ConfigDifference> differences = ConfigDifferences(first, entry, false);
  if (differences.empty()) return;
  const std::string a = ResultLabel(first), b = ResultLabel(entry);
  std::string what;
  for (const ConfigDifference& d : differences) {
    what += fmt::format("{}{} is {} in {} but {} in {}", what.empty() ? "" : "; ", d.field, d.a, a,
                        d.b, b);
  }
  throw InputError(fmt::format(
      "results of \"{}\" and \"{}\" are not comparable (protocol 5.16: they must share the "
      "benchmark, the regions and the options that change numbers): {}",
      first.method.id, entry.method.id, what));
}

const LeaderboardRow* FindRow(const Leaderboard& board, const EntryResult* entry) {
  for (const LeaderboardRow& row : board.rows) {
    if (row.entry == entry) return &row;
  }
  return nullptr;
}

Leaderboard BuildLeaderboard(const std::vector<EntryResult>& results) {
  Leaderboard board;
  std::set<std::string> ids;
  // One table cell per (name, category, smoothed) (BuildTableLayout); results from several runs
  // (ssme_eval leaderboard) can break what the runner checks within one run.
  std::map<std::tuple<std::string, std::string, bool>, std::string> cell_owner;
  for (const EntryResult& entry : results) {
    if (!ids.insert(entry.method.id).second) {
      throw InputError(fmt::format("two results have the entry id \"{}\"", entry.method.id));
    }
    const MethodInfo& m = entry.method;
    const auto [it, inserted] =
        cell_owner.emplace(std::make_tuple(m.name, m.category, m.temporal_sigma > 0), m.id);
    if (!inserted) {
      throw InputError(fmt::format(
          "results \"{}\" and \"{}\" are both{} entries named \"{}\" in category \"{}\": one "
          "leaderboard row each would be ambiguous; rename one method",
          it->second, m.id, m.temporal_sigma > 0 ? " smoothed" : "", m.name, m.category));
    }
  }
  if (!results.empty()) {
    const EntryResult& first = results.front();
    board.benchmark = first.benchmark;
    board.regions = first.region_names;
    for (const EntryResult& entry : results) CheckComparable(first, entry);
  }
  board.rank_region = board.regions.empty() ? "face" : board.regions.front();
  if (std::find(board.regions.begin(), board.regions.end(), "face") != board.regions.end()) {
    board.rank_region = "face";
  }

  std::vector<const EntryResult*> order;
  for (const EntryResult& entry : results) order.push_back(&entry);
  auto value = [&](const EntryResult* e) -> std::optional<double> {
    const RegionResult* r = FindRegion(*e, board.rank_region);
    return r ? r->ssme : std::nullopt;
  };
  std::sort(order.begin(), order.end(), [&](const EntryResult* a, const EntryResult* b) {
    const int ca = CategoryOrder(a->method.category), cb = CategoryOrder(b->method.category);
    if (ca != cb) return ca < cb;
    if (a->method.category != b->method.category) return a->method.category < b->method.category;
    const std::optional<double> va = value(a), vb = value(b);
    if (va.has_value() != vb.has_value()) return va.has_value();
    if (va && vb && *va != *vb) return *va < *vb;
    return std::tie(a->method.name, a->method.id) < std::tie(b->method.name, b->method.id);
  });
  int rank = 0;
  std::string category;
  for (const EntryResult* entry : order) {
    if (board.categories.empty() || entry->method.category != category) {
      category = entry->method.category;
      board.categories.push_back(category);
      rank = 0;
    }
    LeaderboardRow row;
    row.entry = entry;
    if (value(entry)) row.rank = ++rank;
    row.statistics = ComputeEntryStatistics(*entry);
    board.rows.push_back(std::move(row));
  }
  // Adjacent ranks of a category (protocol 8.3): ranked rows are consecutive, nulls come last.
  for (size_t i = 0; i + 1 < board.rows.size(); ++i) {
    LeaderboardRow& row = board.rows[i];
    const LeaderboardRow& next = board.rows[i + 1];
    if (!row.rank || !next.rank || next.entry->method.category != row.entry->method.category) {
      continue;
    }
    row.next = next.entry;
    row.vs_next = CompareEntriesOn(*row.entry, *next.entry, board.rank_region, false);
  }
  return board;
}

ordered_json LeaderboardJson(const Leaderboard& board) {
  ordered_json json = ordered_json::object();
  json["schema"] = kLeaderboardSchema;
  json["benchmark"] = board.benchmark;
  json["rank_region"] = board.rank_region;
  json["regions"] = board.regions;
  json["config"] =
      board.rows.empty() ? ordered_json::object() : ConfigToJson(board.rows.front().entry->config);
  ordered_json entries = ordered_json::array();
  for (const LeaderboardRow& row : board.rows) {
    const EntryResult& entry = *row.entry;
    ordered_json e = ordered_json::object();
    e["rank"] = row.rank ? ordered_json(*row.rank) : ordered_json(nullptr);
    e["id"] = entry.method.id;
    e["method"] = entry.method.name;
    e["category"] = entry.method.category;
    e["adapter"] = entry.method.adapter;
    e["folder"] = entry.method.folder;
    e["temporal_sigma"] = FiniteNumber(entry.method.temporal_sigma, "temporal_sigma");
    ordered_json ssme = ordered_json::object(), ssme_reason = ordered_json::object();
    ordered_json cd = ordered_json::object(), cd_reason = ordered_json::object();
    ordered_json coverage = ordered_json::object(), ssme_h = ordered_json::object();
    // How many sequences each value averages (protocol 4 leaves out those without one).
    ordered_json ssme_sequences = ordered_json::object(), cd_sequences = ordered_json::object();
    for (const RegionResult& region : entry.summary) {
      ssme_sequences[region.name] = region.sequences_used;
      cd_sequences[region.name] = region.cd ? region.cd->count : 0;
      ssme[region.name] = OptionalNumber(region.ssme, region.name);
      if (!region.ssme) ssme_reason[region.name] = region.ssme_reason;
      if (region.cd) {
        cd[region.name] = FiniteNumber(region.cd->mean, region.name);
      } else {
        cd[region.name] = nullptr;
        cd_reason[region.name] = region.cd_reason;
      }
      coverage[region.name] = FiniteNumber(region.coverage, region.name);
      ordered_json curve = ordered_json::array();
      for (const std::optional<double>& v : region.ssme_h)
        curve.push_back(OptionalNumber(v, region.name));
      ssme_h[region.name] = std::move(curve);
    }
    e["ssme"] = std::move(ssme);
    e["ssme_reason"] = std::move(ssme_reason);
    e["cd"] = std::move(cd);
    e["cd_reason"] = std::move(cd_reason);
    e["coverage"] = std::move(coverage);
    e["ssme_h"] = std::move(ssme_h);
    e["sequences"] = entry.sequences.size();
    e["ssme_sequences"] = std::move(ssme_sequences);
    e["cd_sequences"] = std::move(cd_sequences);
    size_t missing = 0;
    for (const SequenceResult& sequence : entry.sequences)
      missing += sequence.missing_frames.size();
    e["missing_frames"] = missing;
    e["results"] = "results/" + entry.method.id + ".json";
    // Protocol 8: spread and intervals per region, the comparison with the next rank.
    ordered_json spread[2], ci[2], ci_reason[2];
    for (int cd = 0; cd < 2; ++cd) {
      spread[cd] = ci[cd] = ci_reason[cd] = ordered_json::object();
    }
    for (size_t r = 0; r < entry.summary.size() && r < row.statistics.regions.size(); ++r) {
      const std::string& name = entry.summary[r].name;
      const RegionStatistics& stats = row.statistics.regions[r];
      spread[0][name] = SpreadJson(stats.ssme_spread, name);
      spread[1][name] = SpreadJson(stats.cd_spread, name);
      ci[0][name] = IntervalJson(stats.ssme_ci, name);
      ci[1][name] = IntervalJson(stats.cd_ci, name);
      if (!stats.ssme_ci) ci_reason[0][name] = stats.ssme_ci_reason;
      if (!stats.cd_ci) ci_reason[1][name] = stats.cd_ci_reason;
    }
    e["ssme_spread"] = std::move(spread[0]);
    e["ssme_ci"] = std::move(ci[0]);
    e["ssme_ci_reason"] = std::move(ci_reason[0]);
    e["cd_spread"] = std::move(spread[1]);
    e["cd_ci"] = std::move(ci[1]);
    e["cd_ci_reason"] = std::move(ci_reason[1]);
    if (row.vs_next) {
      ordered_json vs_next = ordered_json::object();
      vs_next["id"] = row.next->method.id;
      vs_next["region"] = board.rank_region;
      vs_next.update(PairedJson(*row.vs_next, "vs_next"));
      e["vs_next"] = std::move(vs_next);
    } else {
      e["vs_next"] = nullptr;
    }
    entries.push_back(std::move(e));
  }
  json["entries"] = std::move(entries);
  json["statistics"] = StatisticsMethodJson();
  return json;
}

}  // namespace ssme
