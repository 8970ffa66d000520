#include "reports/run_comparison.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "reports/tables.h"
#include "reports/terminal_table.h"

namespace ssme {
namespace {

// Every entry of a run must be comparable with its first and have its own id.
void CheckRunConsistent(const std::vector<EntryResult>& run, const std::string& label) {
  std::set<std::string> ids;
  for (const EntryResult& entry : run) {
    if (!ids.insert(entry.method.id).second) {
      throw InputError(
          fmt::format("{}: two results have the entry id \"{}\"", label, entry.method.id));
    }
    CheckComparable(run.front(), entry);
  }
}

ValueDelta SsmeDelta(const RegionResult* a, const RegionResult* b) {
  ValueDelta d;
  d.a = a->ssme;
  d.b = b->ssme;
  if (!d.a) d.a_reason = a->ssme_reason;
  if (!d.b) d.b_reason = b->ssme_reason;
  return d;
}

ValueDelta CdDelta(const RegionResult* a, const RegionResult* b) {
  ValueDelta d;
  if (a->cd) d.a = a->cd->mean;
  if (b->cd) d.b = b->cd->mean;
  if (!d.a) d.a_reason = a->cd_reason;
  if (!d.b) d.b_reason = b->cd_reason;
  return d;
}

ValueDelta CurveDelta(const RegionResult* a, const RegionResult* b, size_t h) {
  ValueDelta d;
  d.a = a->ssme_h.at(h);
  d.b = b->ssme_h.at(h);
  if (!d.a) d.a_reason = a->ssme ? "no sequence has a defined SSME_h" : a->ssme_reason;
  if (!d.b) d.b_reason = b->ssme ? "no sequence has a defined SSME_h" : b->ssme_reason;
  return d;
}

ordered_json DeltaJson(const ValueDelta& d, const std::string& what) {
  ordered_json json = ordered_json::object();
  json["a"] = OptionalNumber(d.a, what);
  if (!d.a) json["a_reason"] = d.a_reason;
  json["b"] = OptionalNumber(d.b, what);
  if (!d.b) json["b_reason"] = d.b_reason;
  json["difference"] = OptionalNumber(d.Difference(), what);
  return json;
}

// The largest |A - B| of a curve and its h (1-based), when some h has both values.
std::optional<std::pair<double, size_t>> LargestCurveDifference(const RegionDelta& region) {
  std::optional<std::pair<double, size_t>> largest;
  for (size_t h = 0; h < region.ssme_h.size(); ++h) {
    const std::optional<double> d = region.ssme_h[h].Difference();
    if (d && (!largest || std::abs(*d) > std::abs(largest->first))) largest = {{*d, h + 1}};
  }
  return largest;
}

std::string RunNumber(const std::optional<double>& value) {
  return value ? fmt::format("{:.3f}", *value) : "-";
}
std::string RunDifference(const std::optional<double>& value) {
  return value ? fmt::format("{:+.3f}", *value) : "-";
}

// The runs, what differs between them and the entries of one run only; `text` escapes a name
// (MarkdownEscape, or as is).
template <typename Escape>
std::string RunHeader(const RunComparison& c, Escape text) {
  std::string out = fmt::format("A: {} ({} entries)\nB: {} ({} entries)\n", text(c.label_a),
                                c.entries_a, text(c.label_b), c.entries_b);
  if (c.config_differences.empty()) {
    out += "Options and benchmark: the same.\n";
  } else {
    out += "Differences of the runs:\n";
    for (const ConfigDifference& d : c.config_differences) {
      out += fmt::format("  {}: {} (A) vs {} (B)\n", d.field, text(d.a), text(d.b));
    }
  }
  auto list = [&](const std::vector<std::string>& ids) {
    std::string joined;
    for (const std::string& id : ids) joined += (joined.empty() ? "" : ", ") + text(id);
    return joined;
  };
  if (!c.only_a.empty()) out += "Only in A: " + list(c.only_a) + "\n";
  if (!c.only_b.empty()) out += "Only in B: " + list(c.only_b) + "\n";
  return out;
}

}  // namespace

RunComparison CompareRuns(const std::vector<EntryResult>& a, const std::vector<EntryResult>& b,
                          const std::string& label_a, const std::string& label_b) {
  RunComparison c;
  c.label_a = label_a;
  c.label_b = label_b;
  c.entries_a = a.size();
  c.entries_b = b.size();
  if (a.empty() || b.empty()) {
    throw InputError(fmt::format("{}: no results to compare", a.empty() ? label_a : label_b));
  }
  CheckRunConsistent(a, label_a);
  CheckRunConsistent(b, label_b);
  c.first_a = &a.front();
  c.first_b = &b.front();
  c.config_differences = ConfigDifferences(a.front(), b.front(), true);
  for (const std::string& region : a.front().region_names) {
    const auto& other = b.front().region_names;
    if (std::find(other.begin(), other.end(), region) != other.end()) c.regions.push_back(region);
  }
  std::map<std::string, const EntryResult*> in_b;
  for (const EntryResult& entry : b) in_b[entry.method.id] = &entry;
  std::set<std::string> in_a;
  for (const EntryResult& entry : a) {
    in_a.insert(entry.method.id);
    const auto it = in_b.find(entry.method.id);
    if (it == in_b.end()) {
      c.only_a.push_back(entry.method.id);
      continue;
    }
    EntryDelta delta;
    delta.a = &entry;
    delta.b = it->second;
    for (const std::string& name : c.regions) {
      const RegionResult* ra = FindRegion(entry, name);
      const RegionResult* rb = FindRegion(*it->second, name);
      RegionDelta region;
      region.region = name;
      region.ssme = SsmeDelta(ra, rb);
      region.cd = CdDelta(ra, rb);
      const size_t windows = std::min(ra->ssme_h.size(), rb->ssme_h.size());
      for (size_t h = 0; h < windows; ++h) region.ssme_h.push_back(CurveDelta(ra, rb, h));
      delta.regions.push_back(std::move(region));
    }
    c.entries.push_back(std::move(delta));
  }
  for (const EntryResult& entry : b) {
    if (!in_a.count(entry.method.id)) c.only_b.push_back(entry.method.id);
  }
  if (c.entries.empty()) {
    throw InputError(fmt::format("{} and {} have no entry id in common", label_a, label_b));
  }
  return c;
}

ordered_json RunComparisonJson(const RunComparison& c) {
  ordered_json json = ordered_json::object();
  json["schema"] = kRunComparisonSchema;
  json["difference"] = "a - b";
  auto run = [](const std::string& label, const EntryResult& first, size_t entries) {
    ordered_json r = ordered_json::object();
    r["run"] = label;
    r["benchmark"] = first.benchmark;
    r["config"] = ConfigToJson(first.config);
    r["entries"] = entries;
    return r;
  };
  json["a"] = run(c.label_a, *c.first_a, c.entries_a);
  json["b"] = run(c.label_b, *c.first_b, c.entries_b);
  ordered_json differences = ordered_json::array();
  for (const ConfigDifference& d : c.config_differences) {
    differences.push_back({{"field", d.field}, {"a", d.a}, {"b", d.b}});
  }
  json["config_differences"] = std::move(differences);
  json["regions"] = c.regions;
  json["only_a"] = c.only_a;
  json["only_b"] = c.only_b;
  ordered_json entries = ordered_json::array();
  for (const EntryDelta& entry : c.entries) {
    ordered_json e = ordered_json::object();
    e["id"] = entry.a->method.id;
    e["method"] = entry.a->method.name;
    e["category"] = entry.a->method.category;
    ordered_json regions = ordered_json::object();
    for (const RegionDelta& region : entry.regions) {
      ordered_json r = ordered_json::object();
      r["ssme"] = DeltaJson(region.ssme, region.region + " ssme");
      r["cd"] = DeltaJson(region.cd, region.region + " cd");
      ordered_json curve_a = ordered_json::array(), curve_b = ordered_json::array(),
                   curve_d = ordered_json::array();
      for (const ValueDelta& d : region.ssme_h) {
        curve_a.push_back(OptionalNumber(d.a, region.region + " ssme_h"));
        curve_b.push_back(OptionalNumber(d.b, region.region + " ssme_h"));
        curve_d.push_back(OptionalNumber(d.Difference(), region.region + " ssme_h"));
      }
      r["ssme_h"] = {{"a", curve_a}, {"b", curve_b}, {"difference", curve_d}};
      regions[region.region] = std::move(r);
    }
    e["regions"] = std::move(regions);
    entries.push_back(std::move(e));
  }
  json["entries"] = std::move(entries);
  return json;
}

std::string RunComparisonText(const RunComparison& c, size_t width) {
  std::string out = RunHeader(c, [](const std::string& s) { return s; });
  out +=
      "Summary values of A and B (docs/protocol.md 4.1) and A - B (negative: A is lower);\n"
      "max |h|: the difference of SSME_h of largest magnitude over h.\n\n";
  size_t id_width = 5;
  for (const EntryDelta& entry : c.entries) {
    id_width = std::max(id_width, TerminalWidth(entry.a->method.id));
  }
  size_t region_width = 6;
  for (const std::string& region : c.regions) region_width = std::max(region_width, region.size());
  // 6 number columns of 8 and one of 9, two spaces between columns.
  const size_t fixed = region_width + 6 * 8 + 9 + 2 * 8;
  id_width = std::min(id_width, width > fixed + 5 ? width - fixed : size_t{5});
  auto cut = [&](const std::string& id) {
    return PadTerminalWidth(FitTerminalWidth(id, id_width), id_width, false);
  };
  out += fmt::format("{:<{}}  {:<{}}  {:>8}  {:>8}  {:>8}  {:>9}  {:>8}  {:>8}  {:>8}\n", "entry",
                     id_width, "region", region_width, "SSME A", "SSME B", "A - B", "max |h|",
                     "CD A", "CD B", "A - B");
  for (const EntryDelta& entry : c.entries) {
    for (const RegionDelta& region : entry.regions) {
      const auto largest = LargestCurveDifference(region);
      out += fmt::format(
          "{}  {:<{}}  {:>8}  {:>8}  {:>8}  {:>9}  {:>8}  {:>8}  {:>8}\n", cut(entry.a->method.id),
          region.region, region_width, RunNumber(region.ssme.a), RunNumber(region.ssme.b),
          RunDifference(region.ssme.Difference()), largest ? RunDifference(largest->first) : "-",
          RunNumber(region.cd.a), RunNumber(region.cd.b), RunDifference(region.cd.Difference()));
    }
  }
  return out;
}

std::string RunComparisonMarkdown(const RunComparison& c) {
  std::string out = "# Comparison of two runs\n";
  // One paragraph per line; the differences as a list.
  std::stringstream header(RunHeader(c, MarkdownEscape));
  for (std::string line; std::getline(header, line);) {
    const bool item = line.rfind("  ", 0) == 0;
    out += item ? "- " + line.substr(2) + "\n" : "\n" + line + "\n";
  }
  out += "\n";
  out +=
      "SSME in px, CD in mm; A - B negative: A is lower (better). Largest SSME_h difference: "
      "the h = 1..N_H with the largest |A - B| (docs/protocol.md 4.1).\n\n";
  out +=
      "| entry | method | region | SSME-bar A | SSME-bar B | A - B | largest SSME_h A - B (h) | "
      "CD A | CD B | A - B |\n";
  out += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const EntryDelta& entry : c.entries) {
    for (const RegionDelta& region : entry.regions) {
      const auto largest = LargestCurveDifference(region);
      out += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
          MarkdownEscape(entry.a->method.id), MarkdownEscape(entry.a->method.name),
          MarkdownEscape(region.region), RunNumber(region.ssme.a), RunNumber(region.ssme.b),
          RunDifference(region.ssme.Difference()),
          largest ? fmt::format("{:+.3f} ({})", largest->first, largest->second) : "-",
          RunNumber(region.cd.a), RunNumber(region.cd.b), RunDifference(region.cd.Difference()));
    }
  }
  return out;
}

}  // namespace ssme
