#include "reports/leaderboard.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"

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
    for (const EntryResult& entry : results) {
      const EvalConfig& a = first.config;
      const EvalConfig& b = entry.config;
      const bool same = entry.benchmark == first.benchmark &&
                        entry.region_names == first.region_names &&
                        a.num_windows == b.num_windows && a.stride == b.stride &&
                        a.min_coverage == b.min_coverage && a.cd_alignment == b.cd_alignment &&
                        a.cd_every == b.cd_every;
      if (!same) {
        throw InputError(fmt::format(
            "results of \"{}\" and \"{}\" are not comparable: they differ in the benchmark, the "
            "regions or the options windows/stride/min_coverage/cd_alignment/cd_every",
            first.method.id, entry.method.id));
      }
    }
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
    board.rows.push_back(row);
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
    // How many sequences each value averages (SPEC 4 leaves out those without one).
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
    entries.push_back(std::move(e));
  }
  json["entries"] = std::move(entries);
  return json;
}

}  // namespace ssme
