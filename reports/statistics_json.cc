#include "reports/statistics_json.h"

#include <fmt/format.h>

namespace ssme {
namespace {

ordered_json BinJson(const BreakdownBin& bin, bool segment,
                     const std::vector<std::string>& region_names) {
  ordered_json json = ordered_json::object();
  if (segment) {
    json["segment"] = bin.segment;
  } else {
    json["bin"] = bin.bin;
    json["from"] = FiniteNumber(bin.from, "view bin");
    json["to"] = FiniteNumber(bin.to, "view bin");
  }
  json["sequences"] = bin.sequences;
  ordered_json ssme = ordered_json::object(), reasons = ordered_json::object();
  for (size_t r = 0; r < region_names.size() && r < bin.ssme.size(); ++r) {
    ssme[region_names[r]] = OptionalNumber(bin.ssme[r], region_names[r] + " breakdown");
    if (!bin.ssme[r]) reasons[region_names[r]] = bin.ssme_reason[r];
  }
  json["ssme"] = std::move(ssme);
  json["ssme_reason"] = std::move(reasons);
  return json;
}

ordered_json EntryJson(const EntryResult& entry, const std::string& file) {
  ordered_json json = ordered_json::object();
  json["id"] = entry.method.id;
  json["method"] = entry.method.name;
  json["category"] = entry.method.category;
  json["file"] = file;
  return json;
}

std::string Signed(double value, int decimals) { return fmt::format("{:+.{}f}", value, decimals); }

}  // namespace

ordered_json StatisticsMethodJson() {
  ordered_json json = ordered_json::object();
  json["quantiles"] = "linear interpolation between order statistics (type 7)";
  json["confidence"] = kConfidenceLevel;
  json["interval"] = "bootstrap percentile";
  json["bootstrap_resamples"] = kBootstrapResamples;
  json["prng"] = "xoshiro256** seeded by SplitMix64";
  json["seed"] = kStatisticsSeed;
  json["sign_flip_exact_max_pairs"] = kExactSignFlipMaxPairs;
  json["sign_flip_samples"] = kMonteCarloSignFlips;
  json["view_bin_degrees"] = static_cast<int>(kViewBinDegrees);
  return json;
}

ordered_json SpreadJson(const std::optional<Spread>& spread, const std::string& what) {
  if (!spread) return nullptr;
  ordered_json json = ordered_json::object();
  json["sequences"] = spread->count;
  json["min"] = FiniteNumber(spread->min, what);
  json["q1"] = FiniteNumber(spread->q1, what);
  json["median"] = FiniteNumber(spread->median, what);
  json["q3"] = FiniteNumber(spread->q3, what);
  json["max"] = FiniteNumber(spread->max, what);
  return json;
}

ordered_json IntervalJson(const std::optional<Interval>& interval, const std::string& what) {
  if (!interval) return nullptr;
  return ordered_json::array({FiniteNumber(interval->lo, what), FiniteNumber(interval->hi, what)});
}

ordered_json PairedJson(const PairedComparison& comparison, const std::string& what) {
  ordered_json json = ordered_json::object();
  json["pairs"] = comparison.pairs;
  json["mean_difference"] = OptionalNumber(comparison.mean_difference, what);
  if (!comparison.reason.empty()) json["reason"] = comparison.reason;
  json["ci"] = IntervalJson(comparison.ci, what);
  if (!comparison.ci) json["ci_reason"] = comparison.ci_reason;
  json["p"] = FiniteNumber(comparison.test.p, what);
  json["p_method"] = comparison.test.exact ? "exact" : "monte-carlo";
  json["p_count"] = comparison.test.count;
  json["p_total"] = comparison.test.total;
  json["significant"] = comparison.Significant();
  return json;
}

void AppendRegionStatistics(const RegionStatistics& statistics, ordered_json* region) {
  ordered_json& json = *region;
  const char* no_value = "no sequence has a value";
  json["ssme_spread"] = SpreadJson(statistics.ssme_spread, "ssme_spread");
  if (!statistics.ssme_spread) json["ssme_spread_reason"] = no_value;
  json["ssme_ci"] = IntervalJson(statistics.ssme_ci, "ssme_ci");
  if (!statistics.ssme_ci) json["ssme_ci_reason"] = statistics.ssme_ci_reason;
  json["cd_spread"] = SpreadJson(statistics.cd_spread, "cd_spread");
  if (!statistics.cd_spread) json["cd_spread_reason"] = no_value;
  json["cd_ci"] = IntervalJson(statistics.cd_ci, "cd_ci");
  if (!statistics.cd_ci) json["cd_ci_reason"] = statistics.cd_ci_reason;
}

ordered_json BreakdownsJson(const EntryStatistics& statistics,
                            const std::vector<std::string>& region_names) {
  ordered_json json = ordered_json::object();
  for (const auto& [key, bins, segment] :
       {std::tuple{"yaw", &statistics.yaw, false}, std::tuple{"pitch", &statistics.pitch, false},
        std::tuple{"segment", &statistics.segments, true}}) {
    ordered_json list = ordered_json::array();
    for (const BreakdownBin& bin : *bins) list.push_back(BinJson(bin, segment, region_names));
    json[key] = std::move(list);
  }
  json["sequences_without_view"] = statistics.sequences_without_view;
  json["sequences_without_segment"] = statistics.sequences_without_segment;
  return json;
}

ordered_json ComparisonJson(const EntryResult& a, const EntryResult& b,
                            const EntryComparison& comparison, const std::string& file_a,
                            const std::string& file_b) {
  ordered_json json = ordered_json::object();
  json["schema"] = kComparisonSchema;
  json["benchmark"] = a.benchmark;
  json["a"] = EntryJson(a, file_a);
  json["b"] = EntryJson(b, file_b);
  json["difference"] = "a - b";
  json["statistics"] = StatisticsMethodJson();
  ordered_json sequences = ordered_json::object();
  sequences["common"] = comparison.common.size();
  sequences["only_a"] = comparison.only_a;
  sequences["only_b"] = comparison.only_b;
  json["sequences"] = std::move(sequences);
  ordered_json regions = ordered_json::object();
  for (const RegionComparison& region : comparison.regions) {
    ordered_json r = ordered_json::object();
    r["ssme"] = PairedJson(region.ssme, region.region + " ssme");
    r["cd"] = PairedJson(region.cd, region.region + " cd");
    regions[region.region] = std::move(r);
  }
  json["regions"] = std::move(regions);
  return json;
}

std::string IntervalText(const Interval& interval, int decimals) {
  return fmt::format("[{:.{}f}, {:.{}f}]", interval.lo, decimals, interval.hi, decimals);
}

std::string PValueText(const SignFlipTest& test) {
  if (test.exact) return fmt::format("{:.4g} ({}/{}, exact)", test.p, test.count, test.total);
  return fmt::format("{:.4g} (Monte Carlo, {} sign patterns)", test.p, test.total);
}

std::string ComparisonTable(const EntryResult& a, const EntryResult& b,
                            const EntryComparison& comparison) {
  std::string out;
  out += fmt::format("A: {} \"{}\" [{}]\nB: {} \"{}\" [{}]\n", a.method.id, a.method.name,
                     a.method.category, b.method.id, b.method.name, b.method.category);
  out += fmt::format("{} common sequences (only in A: {}, only in B: {}).\n",
                     comparison.common.size(), comparison.only_a.size(), comparison.only_b.size());
  out += fmt::format(
      "Per region: the mean over the common sequences of the per-sequence difference A - B "
      "(negative: A is better), its {:g}% bootstrap percentile interval ({} resamples of the "
      "pairs) and the two-sided paired sign-flip p (exact over the 2^n sign patterns for n <= {}, "
      "else {} random patterns); docs/protocol.md 8.3.\n\n",
      100 * kConfidenceLevel, kBootstrapResamples, kExactSignFlipMaxPairs, kMonteCarloSignFlips);
  out +=
      fmt::format("| region | metric | pairs | mean A - B | {:g}% interval | p | significant |\n",
                  100 * kConfidenceLevel);
  out += "|---|---|---:|---:|---|---|---|\n";
  for (const RegionComparison& region : comparison.regions) {
    for (bool cd : {false, true}) {
      const PairedComparison& c = cd ? region.cd : region.ssme;
      if (!c.mean_difference) {
        out += fmt::format("| {} | {} | 0 | - | - | - | {} |\n", region.region,
                           cd ? "CD (mm)" : "SSME (px)", c.reason);
        continue;
      }
      out += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", region.region,
                         cd ? "CD (mm)" : "SSME (px)", c.pairs, Signed(*c.mean_difference, 3),
                         c.ci ? IntervalText(*c.ci, 3) : "-", PValueText(c.test),
                         c.Significant() ? "yes" : "no");
    }
  }
  const size_t n = comparison.common.size();
  if (n > 0 && n < 6) {
    out += fmt::format(
        "\nWith {} pairs the smallest possible p is 2/2^{} = {:.4g}: no difference can be "
        "significant at 5%; more sequences are needed.\n",
        n, n, 2.0 / static_cast<double>(uint64_t{1} << n));
  }
  return out;
}

}  // namespace ssme
