#pragma once

// Scan-to-mesh distance ("chamfer distance" in the FlowFace paper) after NoW-style alignment,
// protocol 3. Per evaluated frame t (t = 0, k, 2k, ... with k = frame_step; frames the prediction
// lacks are skipped and listed):
//   1. T0 = Umeyama fit of the 7 predicted keypoints onto the 7 GT keypoints (metrics/alignment.h):
//      similarity, or rigid (no scale); mode none: T = identity and no ICP.
//   2. ICP over the alignment set A (GT vertices g_i, i in A):
//        msd(T) = mean_{i in A} dist(g_i, T(P))^2, q_i = the closest point of g_i on T(P);
//        msd_0 = msd(T0); for k = 1..max_iterations: T_k = umeyama(q -> g) ∘ T_{k-1};
//        stop at the first k with msd_{k-1} - msd_k <= tolerance * msd_{k-1} (a rise included;
//        "<=" so that an exact fit, msd 0, stops). The result is T_k, the last transform
//        (protocol 3.3), iterations = k, converged = true; if no k stops, T_{max_iterations} with
//        converged = false. The re-estimation uses the same mode (similarity or rigid) and the
//        same degeneracy rules as the keypoint step.
//   3. d_i = dist(g_i, T(P)) with the final T for every GT vertex i of an evaluated region (the
//      only distances the statistics pool) and, in CdInput::export_frame, for every GT vertex.
// Closest points are exact point-to-triangle (metrics/closest_point.h) on T(P). Implementation
// choice: the BVH is built once per frame on P and the query is T^{-1}(g): for a similarity
// dist(g, T(P)) = s * dist(T^{-1}(g), P) and the closest point is T(q'), exactly. The ICP loop
// queries through ClosestPointIndex::QueryNear (per-point candidate lists reused while the
// transform moves little; the same answers as a fresh query); the GT vertices outside the
// alignment set seed their query with the answer of the previous vertex when it is within two
// mean GT edge lengths. Cost (bench_chamfer: 7306 GT vertices, 2073 in the alignment set, 10k
// predicted triangles, 143 re-estimations, one core): ~4-8 ms fixed (with the distances of 0 to
// 5233 GT vertices outside the alignment set) + ~0.1 ms per re-estimation.
//
// Statistics per region r and sequence, pooled over the GT vertices of r in all evaluated frames:
// mean, median (even count: the mean of the two middle values) and population std
// (sqrt(mean (d - mean)^2)). One-directional (GT to prediction), as in NoW. A region the
// prediction's topology does not declare gets null with a reason (protocol 3.4); so does a region
// the GT topology lacks, or, with no evaluated frame, every region.
//
// Alignment sets: "region:<name>" (default "region:face"): the GT vertices of that region.
// "now_crop": with L0..L6 the GT keypoints of the frame (protocol 3.1 order),
//   m = (L1 + L2)/2, centre = L4 + 0.3 (m - L4), radius = 1.4 (|L0 - L3| + |m - L4|) / 2,
//   A = the GT vertices with |g - centre| <= radius.
//
// Options (extra statistics, each per region, pooled like the CD):
//   symmetric: (mean GT->P + mean P->GT) / 2. The P->GT direction takes the vertices of T(P) used
//     by a triangle, their distance to the GT surface G, and assigns each to the regions of the GT
//     vertex with the largest barycentric weight of its closest GT triangle (ties: the first of
//     the triangle's vertices, as protocol 2.4 does for pixels). Null when no predicted vertex
//     falls in the region.
//   normal_error: mean over GT vertices of the angle (degrees) between the GT vertex normal
//     (area-weighted: the sum of the adjacent triangles' cross products) and the normal of the
//     T(P) triangle holding the closest point: atan2(|n_g x n_p|, |n_g . n_p|), in [0, 90].
//     Sign-insensitive because triangles are two-sided (protocol 1) and methods differ in winding.
//     Vertices whose GT normal or predicted triangle normal has zero length are left out.
//
// Determinism: per-vertex results are written per index (OpenMP over whole frames, or over one
// frame's vertices) and every sum is taken serially in frame and index order, so results do not
// depend on the thread count.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/sequence.h"
#include "core/topology.h"
#include "metrics/alignment.h"

namespace ssme {

enum class CdAlignment { kSimilarity, kRigid, kNone };

struct CdOptions {
  CdAlignment alignment = CdAlignment::kSimilarity;
  int frame_step = 1;  // evaluate every k-th frame
  int max_iterations = 200;
  double tolerance = 1e-4;
  // Alignment set: "region:<name>" (default "region:face") or "now_crop".
  std::string alignment_set = "region:face";
  bool symmetric = false;     // also report the bidirectional chamfer distance
  bool normal_error = false;  // also report the mean normal angle error (degrees)
  // OpenMP threads (0: default): whole frames in parallel when several are evaluated, else the
  // closest-point queries of the one frame. The results do not depend on it.
  int num_threads = 0;
};

struct CdFrameResult {
  int frame = 0;  // t
  std::string frame_name;
  Sim3d gt_from_pred;  // the final T
  int iterations = 0;  // ICP re-estimations
  bool converged = false;
  double final_msd = 0;          // msd over the alignment set at the final T
  size_t alignment_size = 0;     // |A|
  std::vector<float> distances;  // per GT vertex; only for CdInput::export_frame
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
  const FrameSource* gt = nullptr;          // every frame present
  const FrameSource* pred = nullptr;        // missing frames are skipped (protocol 3.3)
  const Topology* gt_topology = nullptr;    // regions and keypoints7 of the GT
  const Topology* pred_topology = nullptr;  // keypoints7 of the prediction; its regions declare
                                            // which GT regions get a number (protocol 3.4)
  std::vector<std::string> regions;         // GT regions to report, in this order
  int export_frame = -1;                    // keep that frame's per-vertex distances in the result
};

struct CdSequenceResult {
  std::vector<CdRegionResult> regions;  // in the order of CdInput::regions
  std::vector<CdFrameResult> frames;    // evaluated frames; distances only for export_frame
  std::vector<int> skipped_frames;      // evaluated slots the prediction lacks
};

// Throws InputError for degenerate or reflected keypoints, missing keypoints7, an unknown or
// empty alignment set, or inconsistent vertex counts, naming the frame.
CdSequenceResult ComputeCdSequence(const CdInput& input, const CdOptions& options);

// The NoW crop (protocol 3.7) from the seven GT keypoints (protocol 3.1 order): the GT vertex ids
// within the crop sphere, ascending.
std::vector<uint32_t> NowCropVertices(const std::vector<Eigen::Vector3f>& gt_vertices,
                                      const std::vector<Eigen::Vector3d>& gt_keypoints7);

}  // namespace ssme
