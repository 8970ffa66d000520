#include "benchmark/statistics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "benchmark/aggregate.h"
#include "core/error.h"

namespace ssme {
namespace {

constexpr double kDegrees = 180 / std::numbers::pi;

std::string FewSequencesReason(size_t with_value) {
  return with_value == 0
             ? "no sequence has a value"
             : "only 1 sequence has a value: resampling it gives no interval (protocol 8.2)";
}

// Copies of the sequences' ids and regions only (no error-map images) for the subset summaries.
std::vector<SequenceResult> Subset(const std::vector<SequenceResult>& sequences,
                                   const std::vector<size_t>& indices) {
  std::vector<SequenceResult> out;
  out.reserve(indices.size());
  for (size_t s : indices) {
    SequenceResult copy;
    copy.id = sequences[s].id;
    copy.regions = sequences[s].regions;
    out.push_back(std::move(copy));
  }
  return out;
}

BreakdownBin SubsetSummary(const EntryResult& entry, const std::vector<size_t>& indices) {
  BreakdownBin bin;
  bin.sequences = indices.size();
  std::vector<RegionResult> summary;
  try {
    summary = AggregateSequences(Subset(entry.sequences, indices), entry.region_names,
                                 entry.config.num_windows);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("results of \"{}\": {}", entry.method.id, e.what()));
  }
  for (const RegionResult& region : summary) {
    bin.ssme.push_back(region.ssme);
    bin.ssme_reason.push_back(region.ssme ? "" : region.ssme_reason);
  }
  return bin;
}

std::vector<BreakdownBin> ViewBreakdown(const EntryResult& entry, bool pitch) {
  std::map<int, std::vector<size_t>> bins;
  for (size_t s = 0; s < entry.sequences.size(); ++s) {
    const std::optional<SequenceView>& view = entry.sequences[s].view;
    if (view) bins[ViewBin(pitch ? view->pitch : view->yaw)].push_back(s);
  }
  std::vector<BreakdownBin> out;
  for (const auto& [k, indices] : bins) {
    BreakdownBin bin = SubsetSummary(entry, indices);
    bin.bin = k;
    bin.from = kViewBinDegrees * k - kViewBinDegrees / 2;
    bin.to = kViewBinDegrees * k + kViewBinDegrees / 2;
    out.push_back(std::move(bin));
  }
  return out;
}

int RegionIndex(const EntryResult& entry, const std::string& region) {
  const auto it = std::find(entry.region_names.begin(), entry.region_names.end(), region);
  return it == entry.region_names.end() ? -1 : static_cast<int>(it - entry.region_names.begin());
}

}  // namespace

std::optional<SequenceView> ViewOfCamera(const Eigen::Matrix3d& cam_from_world_rotation,
                                         const std::vector<Eigen::Vector3d>& keypoints,
                                         std::string* reason) {
  auto fail = [&](const std::string& why) -> std::optional<SequenceView> {
    if (reason != nullptr) *reason = why;
    return std::nullopt;
  };
  if (keypoints.size() < 7) return fail("the GT topology has no keypoints7 (protocol 8.4)");
  const Eigen::Vector3d eye_right = (keypoints[0] + keypoints[1]) / 2;
  const Eigen::Vector3d eye_left = (keypoints[2] + keypoints[3]) / 2;
  const Eigen::Vector3d mouth = (keypoints[5] + keypoints[6]) / 2;
  const Eigen::Vector3d across = eye_left - eye_right;
  const double width = across.norm();
  if (!(width > 0) || !std::isfinite(width)) {
    return fail("the GT eye keypoints of the first frame coincide: no head axes (protocol 8.4)");
  }
  const Eigen::Vector3d x = across / width;
  const Eigen::Vector3d u = (eye_left + eye_right) / 2 - mouth;
  const Eigen::Vector3d up = u - u.dot(x) * x;
  if (!(up.norm() > 1e-6 * width)) {
    return fail(
        "the GT eye and mouth keypoints of the first frame are collinear: no head axes "
        "(protocol 8.4)");
  }
  const Eigen::Vector3d y = up.normalized();
  const Eigen::Vector3d z = x.cross(y);
  const Eigen::Vector3d v = -cam_from_world_rotation.row(2).transpose();
  const Eigen::Vector3d head(v.dot(x), v.dot(y), v.dot(z));
  const Eigen::Vector3d d = head.normalized();
  SequenceView view;
  view.yaw = std::atan2(d.x(), d.z()) * kDegrees;
  view.pitch = std::asin(std::clamp(d.y(), -1.0, 1.0)) * kDegrees;
  return view;
}

std::optional<SequenceView> SequenceViewOf(const GtDataset& gt, size_t s, std::string* reason) {
  const GtSequence& sequence = gt.sequences.at(s);
  std::vector<Eigen::Vector3d> keypoints;
  if (!gt.topology.keypoints7.empty()) {
    const MeshFrame frame = sequence.source->LoadFrame(0);
    for (const SurfacePoint& point : gt.topology.keypoints7) {
      keypoints.push_back(point.Evaluate(frame.vertices));
    }
  }
  return ViewOfCamera(sequence.camera.cam_from_world.rotation, keypoints, reason);
}

int ViewBin(double degrees) {
  return static_cast<int>(std::floor(degrees / kViewBinDegrees + 0.5));
}

std::optional<double> SequenceValue(const SequenceResult& sequence, size_t r, bool cd) {
  if (r >= sequence.regions.size()) return std::nullopt;
  const RegionResult& region = sequence.regions[r];
  if (cd) return region.cd ? std::optional<double>(region.cd->mean) : std::nullopt;
  return region.ssme;
}

std::optional<double> ResampledSummary(const std::vector<SequenceResult>& sequences, size_t r,
                                       bool cd, const uint32_t* counts, int num_windows) {
  if (cd) {
    double sum = 0;
    uint64_t used = 0;
    for (size_t s = 0; s < sequences.size(); ++s) {
      if (counts[s] == 0) continue;
      if (const std::optional<double> value = SequenceValue(sequences[s], r, true)) {
        sum += counts[s] * *value;
        used += counts[s];
      }
    }
    if (used == 0) return std::nullopt;
    return sum / static_cast<double>(used);
  }
  double sum_h = 0;
  int windows = 0;
  for (int h = 0; h < num_windows; ++h) {
    double sum = 0;
    uint64_t used = 0;
    for (size_t s = 0; s < sequences.size(); ++s) {
      if (counts[s] == 0 || r >= sequences[s].regions.size()) continue;
      const std::vector<std::optional<double>>& curve = sequences[s].regions[r].ssme_h;
      if (static_cast<size_t>(h) < curve.size() && curve[h]) {
        sum += counts[s] * *curve[h];
        used += counts[s];
      }
    }
    if (used > 0) {
      sum_h += sum / static_cast<double>(used);
      ++windows;
    }
  }
  if (windows == 0) return std::nullopt;
  return sum_h / windows;
}

EntryStatistics ComputeEntryStatistics(const EntryResult& entry) {
  EntryStatistics stats;
  const std::vector<SequenceResult>& sequences = entry.sequences;
  const size_t n = sequences.size();
  for (size_t r = 0; r < entry.region_names.size(); ++r) {
    RegionStatistics region;
    for (bool cd : {false, true}) {
      std::vector<double> values;
      for (const SequenceResult& sequence : sequences) {
        if (const std::optional<double> value = SequenceValue(sequence, r, cd)) {
          values.push_back(*value);
        }
      }
      std::optional<Interval> ci;
      std::string reason;
      if (values.size() < 2) {
        reason = FewSequencesReason(values.size());
      } else {
        ci = BootstrapInterval(n, [&](const uint32_t* counts) {
          return ResampledSummary(sequences, r, cd, counts, entry.config.num_windows);
        });
        if (!ci) reason = "no resample has a value";
      }
      (cd ? region.cd_spread : region.ssme_spread) = ComputeSpread(std::move(values));
      (cd ? region.cd_ci : region.ssme_ci) = ci;
      (cd ? region.cd_ci_reason : region.ssme_ci_reason) = reason;
    }
    stats.regions.push_back(std::move(region));
  }

  stats.yaw = ViewBreakdown(entry, false);
  stats.pitch = ViewBreakdown(entry, true);
  std::vector<std::string> order;
  std::map<std::string, std::vector<size_t>> by_segment;
  for (size_t s = 0; s < n; ++s) {
    if (!sequences[s].view) ++stats.sequences_without_view;
    const std::string& segment = sequences[s].segment;
    if (segment.empty()) {
      ++stats.sequences_without_segment;
      continue;
    }
    if (!by_segment.count(segment)) order.push_back(segment);
    by_segment[segment].push_back(s);
  }
  for (const std::string& segment : order) {
    BreakdownBin bin = SubsetSummary(entry, by_segment[segment]);
    bin.segment = segment;
    stats.segments.push_back(std::move(bin));
  }
  return stats;
}

PairedComparison ComparePaired(const std::vector<double>& differences) {
  PairedComparison out;
  out.pairs = differences.size();
  out.test = PairedSignFlipTest(differences);
  if (differences.empty()) {
    out.reason = "no sequence has a value in both entries";
    out.ci_reason = out.reason;
    return out;
  }
  out.mean_difference = out.test.mean;
  if (differences.size() < 2) {
    out.ci_reason = "only 1 pair: resampling it gives no interval (protocol 8.3)";
    return out;
  }
  out.ci = BootstrapInterval(differences.size(), [&](const uint32_t* counts) {
    double sum = 0;
    uint64_t used = 0;
    for (size_t s = 0; s < differences.size(); ++s) {
      sum += counts[s] * differences[s];
      used += counts[s];
    }
    return std::optional<double>(sum / static_cast<double>(used));
  });
  return out;
}

PairedComparison CompareEntriesOn(const EntryResult& a, const EntryResult& b,
                                  const std::string& region, bool cd) {
  const int ra = RegionIndex(a, region), rb = RegionIndex(b, region);
  std::vector<double> differences;
  if (ra >= 0 && rb >= 0) {
    std::map<std::string, size_t> index_b;
    for (size_t s = 0; s < b.sequences.size(); ++s) index_b.emplace(b.sequences[s].id, s);
    for (const SequenceResult& sequence : a.sequences) {
      const auto it = index_b.find(sequence.id);
      if (it == index_b.end()) continue;
      const std::optional<double> va = SequenceValue(sequence, ra, cd);
      const std::optional<double> vb = SequenceValue(b.sequences[it->second], rb, cd);
      if (va && vb) differences.push_back(*va - *vb);
    }
  }
  PairedComparison out = ComparePaired(differences);
  if (ra < 0 || rb < 0) {
    out.reason = fmt::format("region \"{}\" is not in both results", region);
  }
  return out;
}

EntryComparison CompareEntries(const EntryResult& a, const EntryResult& b) {
  EntryComparison out;
  std::map<std::string, bool> in_a, in_b;
  for (const SequenceResult& sequence : a.sequences) in_a[sequence.id] = true;
  for (const SequenceResult& sequence : b.sequences) in_b[sequence.id] = true;
  for (const SequenceResult& sequence : a.sequences) {
    (in_b.count(sequence.id) ? out.common : out.only_a).push_back(sequence.id);
  }
  for (const SequenceResult& sequence : b.sequences) {
    if (!in_a.count(sequence.id)) out.only_b.push_back(sequence.id);
  }
  for (const std::string& region : a.region_names) {
    if (RegionIndex(b, region) < 0) continue;
    RegionComparison comparison;
    comparison.region = region;
    comparison.ssme = CompareEntriesOn(a, b, region, false);
    comparison.cd = CompareEntriesOn(a, b, region, true);
    out.regions.push_back(std::move(comparison));
  }
  return out;
}

}  // namespace ssme
