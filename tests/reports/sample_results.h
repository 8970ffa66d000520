#pragma once

// Hand-made results for the reports tests: known numbers, nulls with reasons, hostile names; and
// the lines of a rendered text.

#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "benchmark/aggregate.h"
#include "benchmark/results.h"

namespace ssme::test {

// The lines of `text`, without their line ends.
inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

inline RegionResult SampleRegion(const std::string& name, std::optional<double> ssme,
                                 std::optional<double> cd, int num_windows = 3) {
  RegionResult r;
  r.name = name;
  r.ssme = ssme;
  for (int h = 0; h < num_windows; ++h) {
    r.ssme_h.push_back(ssme ? std::optional<double>(*ssme * (0.5 + h * 0.5)) : std::nullopt);
  }
  if (ssme) {
    r.windows_used = num_windows;
  } else {
    r.ssme_reason = "not modelled by the prediction";
  }
  r.counts_per_h.assign(num_windows, ssme ? 1 : 0);
  r.coverage = ssme ? 0.9 : 0.0;
  r.sequences_used = ssme ? 1 : 0;
  if (cd) {
    r.cd = CdStats{*cd, *cd * 0.9, *cd * 0.5, 1};
  } else {
    r.cd_reason = "not modelled by the prediction";
  }
  return r;
}

// Regions face, eyes, nose, mouth, ears (protocol 2.4 default order). values: face SSME and CD; the
// other regions scale them; `ears` false makes ears null.
inline EntryResult SampleEntry(const std::string& name, const std::string& id,
                               const std::string& category, std::optional<double> face_ssme,
                               std::optional<double> face_cd, bool ears = true) {
  EntryResult e;
  e.benchmark = "demo";
  e.method = MethodInfo{name, category, "perspective", id, id, 0};
  e.config.num_windows = 3;
  e.config.tool_version = "test";
  e.region_names = {"face", "eyes", "nose", "mouth", "ears"};
  const double scale[] = {1.0, 0.8, 0.6, 1.2, 1.5};
  for (size_t r = 0; r < e.region_names.size(); ++r) {
    const bool is_null = e.region_names[r] == "ears" && !ears;
    auto mul = [&](std::optional<double> v) {
      return v && !is_null ? std::optional<double>(*v * scale[r]) : std::nullopt;
    };
    e.summary.push_back(SampleRegion(e.region_names[r], mul(face_ssme), mul(face_cd)));
  }
  SequenceResult s;
  s.id = "seq01";
  s.num_frames = 4;
  s.missing_frames = {"000003"};
  s.regions = e.summary;
  for (RegionResult& r : s.regions) r.sequences_used = 0;
  e.sequences = {s};
  return e;
}

// An entry of several sequences (protocol 8 tests): sequence s has, in every region, SSME_h =
// values[s] * the region's scale for every h and CD mean = values[s] / 2; sequence s is "seq<s>",
// in segment "E00<s mod 2>", seen from yaw -40 + 20 s and pitch 15 ((s mod 3) - 1) degrees. The
// summary is the protocol 4.1 aggregate.
inline EntryResult MultiSequenceEntry(const std::string& name, const std::string& id,
                                      const std::string& category,
                                      const std::vector<double>& values) {
  EntryResult e;
  e.benchmark = "demo";
  e.method = MethodInfo{name, category, "perspective", id, id, 0};
  e.config.num_windows = 3;
  e.config.tool_version = "test";
  e.region_names = {"face", "eyes", "nose", "mouth", "ears"};
  const double scale[] = {1.0, 0.8, 0.6, 1.2, 1.5};
  for (size_t s = 0; s < values.size(); ++s) {
    SequenceResult sequence;
    sequence.id = "seq" + std::to_string(s);
    sequence.num_frames = 10;
    sequence.segment = "E00" + std::to_string(s % 2);
    sequence.view = SequenceView{-40.0 + 20.0 * s, 15.0 * (static_cast<int>(s % 3) - 1)};
    for (size_t r = 0; r < e.region_names.size(); ++r) {
      RegionResult region;
      region.name = e.region_names[r];
      region.ssme = values[s] * scale[r];
      region.ssme_h.assign(3, values[s] * scale[r]);
      region.windows_used = 3;
      region.counts_per_h.assign(3, 9);
      region.coverage = 0.9;
      region.cd = CdStats{values[s] / 2, values[s] / 2, 0.1, 1000};
      sequence.regions.push_back(std::move(region));
    }
    e.sequences.push_back(std::move(sequence));
  }
  e.summary = AggregateSequences(e.sequences, e.region_names, 3);
  return e;
}

}  // namespace ssme::test
