#include "benchmark/aggregate.h"

#include <fmt/format.h>

#include <stdexcept>

namespace ssme {
namespace {

// The reason shared by every sequence, or `fallback` when they differ (or there are none).
template <typename Get>
std::string CommonReason(const std::vector<SequenceResult>& sequences, size_t r, Get get,
                         const std::string& fallback) {
  std::string common;
  for (size_t s = 0; s < sequences.size(); ++s) {
    const std::string& reason = get(sequences[s].regions[r]);
    if (s == 0) {
      common = reason;
    } else if (reason != common) {
      return fallback;
    }
  }
  return common.empty() ? fallback : common;
}

}  // namespace

std::vector<RegionResult> AggregateSequences(const std::vector<SequenceResult>& sequences,
                                             const std::vector<std::string>& region_names,
                                             int num_windows) {
  for (const SequenceResult& sequence : sequences) {
    if (sequence.regions.size() != region_names.size()) {
      throw std::invalid_argument(fmt::format("sequence {}: {} regions, expected {}", sequence.id,
                                              sequence.regions.size(), region_names.size()));
    }
    for (size_t r = 0; r < region_names.size(); ++r) {
      const RegionResult& region = sequence.regions[r];
      if (region.name != region_names[r] ||
          region.ssme_h.size() != static_cast<size_t>(num_windows)) {
        throw std::invalid_argument(fmt::format(
            "sequence {}: region {} ({} SSME_h values) does not match region {} with N_H = {}",
            sequence.id, region.name, region.ssme_h.size(), region_names[r], num_windows));
      }
    }
  }

  std::vector<RegionResult> summary;
  for (size_t r = 0; r < region_names.size(); ++r) {
    RegionResult out;
    out.name = region_names[r];
    out.ssme_h.assign(num_windows, std::nullopt);
    out.counts_per_h.assign(num_windows, 0);
    for (int h = 0; h < num_windows; ++h) {
      double sum = 0;
      int count = 0;
      for (const SequenceResult& sequence : sequences) {
        const std::optional<double>& value = sequence.regions[r].ssme_h[h];
        if (value) {
          sum += *value;
          ++count;
        }
      }
      out.counts_per_h[h] = count;
      if (count > 0) out.ssme_h[h] = sum / count;
    }
    double sum_h = 0;
    for (const std::optional<double>& value : out.ssme_h) {
      if (value) {
        sum_h += *value;
        ++out.windows_used;
      }
    }
    if (out.windows_used > 0) {
      out.ssme = sum_h / out.windows_used;
    } else {
      out.ssme_reason =
          sequences.empty()
              ? "no sequences evaluated"
              : CommonReason(
                    sequences, r,
                    [](const RegionResult& x) -> const std::string& { return x.ssme_reason; },
                    "no sequence has a defined SSME_h");
    }

    double coverage_sum = 0;
    double cd_mean = 0, cd_median = 0, cd_std = 0;
    uint64_t cd_sequences = 0;
    for (const SequenceResult& sequence : sequences) {
      const RegionResult& region = sequence.regions[r];
      coverage_sum += region.coverage;
      if (region.ssme) ++out.sequences_used;
      if (region.cd) {
        cd_mean += region.cd->mean;
        cd_median += region.cd->median;
        cd_std += region.cd->std;
        ++cd_sequences;
      }
    }
    out.coverage = sequences.empty() ? 0.0 : coverage_sum / sequences.size();
    if (cd_sequences > 0) {
      const double n = static_cast<double>(cd_sequences);
      out.cd = CdStats{cd_mean / n, cd_median / n, cd_std / n, cd_sequences};
    } else {
      out.cd_reason =
          sequences.empty()
              ? "no sequences evaluated"
              : CommonReason(
                    sequences, r,
                    [](const RegionResult& x) -> const std::string& { return x.cd_reason; },
                    "no sequence has a CD value");
    }
    summary.push_back(std::move(out));
  }
  return summary;
}

}  // namespace ssme
