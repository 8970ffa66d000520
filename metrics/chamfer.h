#pragma once

// Scan-to-mesh distance ("chamfer distance" in the FlowFace paper) after NoW-style alignment,
// SPEC 3:
//   1. T0 = similarity (or rigid) Umeyama fit of the 7 predicted keypoints onto the 7 GT keypoints.
//   2. ICP: q_i = closest point of GT vertex g_i (alignment set) on the surface T(P);
//      msd = mean |g_i - q_i|^2; stop when msd decreased by less than tolerance * previous msd
//      (or rose) or after max_iterations re-estimations; else T <- umeyama(q -> g) ∘ T.
//   3. d_i = distance of GT vertex i to the closest point on T(P) with the final T.
//   Per region and sequence: mean, median and population std pooled over all vertices of all
//   evaluated frames. One-directional (GT to prediction), as in NoW.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/sequence.h"
#include "core/topology.h"

namespace ssme {

enum class CdAlignment { kSimilarity, kRigid, kNone };

struct CdOptions {
  CdAlignment alignment = CdAlignment::kSimilarity;
  int frame_step = 1;  // evaluate every k-th frame
  int max_iterations = 200;
  double tolerance = 1e-4;
  // Alignment set: "region:<name>" (default "region:face") or "now_crop" (issue 4.5).
  std::string alignment_set = "region:face";
  bool symmetric = false;       // also report the bidirectional chamfer distance
  bool normal_error = false;    // also report the mean normal angle error (degrees)
};

// Similarity y = scale * R x + t.
struct Sim3d {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
};

struct CdFrameResult {
  int frame = 0;
  Sim3d gt_from_pred;
  int iterations = 0;  // ICP re-estimations
  bool converged = false;
  double final_msd = 0;
  std::vector<float> distances;  // per GT vertex
};

struct CdStats {
  double mean = 0, median = 0, std = 0;
  uint64_t count = 0;
};

struct CdRegionResult {
  std::string name;
  std::optional<CdStats> cd;  // null when the prediction does not declare the region
  std::optional<double> symmetric_cd;
  std::optional<double> normal_error_deg;
  std::string null_reason;
};

struct CdInput {
  const FrameSource* gt = nullptr;    // every frame present
  const FrameSource* pred = nullptr;  // missing frames are skipped (SPEC 3.3)
  const Topology* gt_topology = nullptr;    // regions and keypoints7 of the GT
  const Topology* pred_topology = nullptr;  // keypoints7 of the prediction; its regions declare
                                            // which GT regions get a number (SPEC 3.4)
  std::vector<std::string> regions;         // GT regions to report, in this order
  int export_frame = -1;  // keep that frame's per-vertex distances in the result (issue 4.4)
};

struct CdSequenceResult {
  std::vector<CdRegionResult> regions;  // in the order of CdInput::regions
  std::vector<CdFrameResult> frames;    // evaluated frames; distances only for export_frame
};

// Throws InputError for degenerate or reflected keypoints, missing keypoints7, or inconsistent
// vertex counts, naming the frame.
CdSequenceResult ComputeCdSequence(const CdInput& input, const CdOptions& options);

}  // namespace ssme
