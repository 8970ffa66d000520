#pragma once

// Statistics of an entry over its sequences (protocol 8), computed from the per-sequence results
// alone, so that a run, a merge and a leaderboard rebuilt from results files give the same numbers:
//   * spread: the five-number summary of the per-sequence SSME-bar and CD mean (8.1);
//   * bootstrap intervals of the summary SSME-bar and CD mean of protocol 4.1, recomputed on
//     resampled multisets of the entry's sequences (8.2);
//   * the paired comparison of two entries on the sequences both have (8.3);
//   * the summary SSME-bar by the view direction of the sequence's camera relative to the head
//     and by segment (8.4).
// metrics/statistics.h holds the stream, the quantile rule and the sign-flip test.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "adapters/ground_truth.h"
#include "benchmark/results.h"
#include "metrics/statistics.h"

namespace ssme {

// Width of the yaw and pitch bins, degrees; bin k holds angles in [w k - w/2, w k + w/2).
inline constexpr double kViewBinDegrees = 15;

// The view direction of a camera relative to the head at the first frame (protocol 8.4). The
// head's axes come from the seven GT keypoints L0..L6 of that frame in the world frame (after the
// head pose, protocol 5.5): x = unit(eye_left - eye_right) with eye_right = (L0 + L1) / 2,
// eye_left = (L2 + L3) / 2 (towards the subject's left); u = (eye_left + eye_right) / 2 -
// (L5 + L6) / 2, y = unit(u - (u.x) x) (up); z = x cross y (out of the face). v = -R^T e3 (the
// camera's optical axis reversed, world frame; R = cam_from_world rotation); yaw =
// atan2(v.x, v.z) (positive: the camera sees the subject's left cheek), pitch = asin(v.y)
// (positive: from above), in degrees. Null with `reason` when fewer than 7 keypoints are given or
// the eyes coincide or are collinear with the mouth.
std::optional<SequenceView> ViewOfCamera(const Eigen::Matrix3d& cam_from_world_rotation,
                                         const std::vector<Eigen::Vector3d>& keypoints,
                                         std::string* reason);

// ViewOfCamera for GT sequence `s`: its KRT camera and the keypoints7 of its first frame.
std::optional<SequenceView> SequenceViewOf(const GtDataset& gt, size_t s, std::string* reason);

// The bin of an angle: floor(degrees / kViewBinDegrees + 1/2).
int ViewBin(double degrees);

struct RegionStatistics {
  std::optional<Spread> ssme_spread;  // per-sequence SSME-bar of the sequences that have one
  std::optional<Spread> cd_spread;    // per-sequence CD mean
  std::optional<Interval> ssme_ci;    // bootstrap percentile interval of the summary SSME-bar
  std::optional<Interval> cd_ci;      // ... of the summary CD mean
  std::string ssme_ci_reason, cd_ci_reason;
};

// The 4.1 summary SSME-bar of a subset of an entry's sequences, per region.
struct BreakdownBin {
  std::string segment;  // segment breakdown: the segment name
  int bin = 0;          // view breakdowns: the bin index k
  double from = 0, to = 0;
  size_t sequences = 0;
  std::vector<std::optional<double>> ssme;  // per region, in region_names order
  std::vector<std::string> ssme_reason;     // beside each null
};

struct EntryStatistics {
  std::vector<RegionStatistics> regions;  // in region_names order
  std::vector<BreakdownBin> yaw, pitch;   // non-empty bins in ascending order
  std::vector<BreakdownBin> segments;     // in order of first appearance
  size_t sequences_without_view = 0;      // in no yaw / pitch bin
  size_t sequences_without_segment = 0;   // results written without segments
};

// Per-sequence values: the SSME-bar, or the CD mean (cd), of region r; null when undefined.
std::optional<double> SequenceValue(const SequenceResult& sequence, size_t r, bool cd);

// The protocol 4.1 summary SSME-bar (cd: CD mean) of region r over the multiset that holds
// sequence s counts[s] times. With every count 1 it is the summary value itself.
std::optional<double> ResampledSummary(const std::vector<SequenceResult>& sequences, size_t r,
                                       bool cd, const uint32_t* counts, int num_windows);

EntryStatistics ComputeEntryStatistics(const EntryResult& entry);

// A paired comparison of per-sequence values d_s = a_s - b_s (protocol 8.3).
struct PairedComparison {
  size_t pairs = 0;
  std::optional<double> mean_difference;  // null without pairs (reason)
  std::optional<Interval> ci;             // bootstrap of the mean over resampled pairs
  std::string ci_reason;
  SignFlipTest test;
  std::string reason;
  bool Significant() const { return mean_difference && test.p < 1 - kConfidenceLevel; }
};
PairedComparison ComparePaired(const std::vector<double>& differences);

struct RegionComparison {
  std::string region;
  PairedComparison ssme, cd;
};

struct EntryComparison {
  std::vector<std::string> common, only_a, only_b;  // sequence ids (a's order, then b's)
  std::vector<RegionComparison> regions;            // a's region names that b also has
};

// d_s = value of a - value of b on the sequences of both (matched by id), per region of a that b
// has, over the sequences where both values are defined.
EntryComparison CompareEntries(const EntryResult& a, const EntryResult& b);
// The same for one region and metric (cd: CD mean), e.g. adjacent leaderboard ranks.
PairedComparison CompareEntriesOn(const EntryResult& a, const EntryResult& b,
                                  const std::string& region, bool cd);

}  // namespace ssme
