#pragma once

// Topology descriptors (protocol 5.14) for a new mesh topology, made from one neutral mesh of it
// by transferring the labels of a labelled reference mesh (the synthetic GT face in
// ssme_topology): regions and keypoints7, without hand-made masks.
//
//   1. Similarity alignment of the reference onto the target: the Umeyama fit (protocol 3.2) of
//      the reference keypoints7 onto 7 given target vertices, refined by a symmetric trimmed
//      point-to-plane similarity ICP with the keypoint pairs held; or, without keypoints, the
//      best of 48 starts (the 24 rotations of the cube between the two meshes' principal axes,
//      and the same 24 about the meshes' own axes; scale from the ratio of their RMS radii),
//      each screened by a point-to-point similarity ICP on surface samples, the best 3 refined
//      by the point-to-plane ICP; the lowest residual wins. The ICP pairs run both ways (reference
//      samples to the target, target samples to the reference); a pair whose closest point lies
//      on the other mesh's boundary is dropped (that part is beyond the other mesh: a neck, ears),
//      then the closest 85% of each direction are kept. The residual is their RMS distance.
//   2. Non-rigid registration of the aligned reference onto the target: optimal-step non-rigid
//      ICP (Amberg, Romdhani, Vetter, CVPR 2007) with the per-vertex affine transforms carried
//      by an embedded deformation graph (Sumner, Schmid, Pauly, SIGGRAPH 2007): nodes every 2.5
//      reference edge lengths along the surface, each vertex moved by its 4 geodesically nearest
//      nodes. Stiffness on the node transforms' differences decreases in steps; each step
//      re-solves the sparse normal equations (Eigen SimplicialLDLT, one symbolic factorisation)
//      with fresh closest points until the transforms settle. A correspondence counts only if it
//      lies inside the target (not on its boundary), within 15% of the reference's RMS radius,
//      with normals within 60 degrees, and is mutual (the target point's own closest point on
//      the reference lies near the vertex); a connected part of the reference (not the largest)
//      with fewer than half its vertices matched is absent from the target. The given keypoints
//      add landmark pairs. At the end the matched vertices move onto their target points.
//   3. Labels. Forward: each target vertex takes the regions whose barycentric mass at its
//      closest point on the deformed reference (point to triangle, absent parts left out) is at
//      least 1/2; none if that point is farther than `max_label_distance` edge lengths, or lies
//      on the reference's boundary farther than one target edge length (the target vertex is
//      beyond the reference: a scalp, a neck). Reverse: each deformed reference vertex lying on
//      the target (within a quarter reference edge) gives its regions to the target vertex of
//      largest barycentric weight at its closest target point (the rule of protocol 2.4), those
//      regions that vertex's forward closest point has within one edge. The mass rule, not the
//      largest weight, because a target vertex at the centre of a reference triangle (the
//      1-to-3 split of the FLAME-like mesh) would otherwise take a near-tie at random; the
//      reverse pass keeps regions narrower than the target's triangles (the lip contours, one
//      vertex wide) on coarser targets. keypoints7 are the given vertices, or the deformed
//      reference keypoints projected onto their closest target triangles.
//
// Every length is relative (to the meshes' sizes and edge lengths): the target may be in any
// unit and pose. Numbers only: files are read and written by the caller.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"
#include "metrics/alignment.h"

namespace ssme {

struct TransferOptions {
  // Target vertex ids of the 7 NoW keypoints (protocol 3.1 order); empty: automatic alignment.
  std::vector<uint32_t> target_keypoints;
  // NICP stiffness steps (alpha of Amberg et al., on normalised coordinates: the aligned
  // reference has RMS radius 1; per vertex, whatever the node spacing), applied in this order;
  // empty: no non-rigid step (the aligned reference is labelled as it is).
  std::vector<double> stiffness = {50, 20, 8, 3, 1.5, 0.8};
  // Solves per stiffness step at most; a step ends earlier when the transforms change by less
  // than `step_tolerance` (RMS over the graph nodes' 4x3 transforms).
  int max_solves_per_step = 4;
  double step_tolerance = 2e-3;
  // A target vertex farther than this many edge lengths (the larger of the two meshes' median
  // edge lengths) from the deformed reference gets no region.
  double max_label_distance = 1.5;
  // The descriptor's name, and whether it lists the target's triangles (needed for .bin meshes).
  std::string name;
  bool write_triangles = false;
};

struct TransferReport {
  bool automatic = false;       // alignment without keypoints
  int alignment_starts = 0;     // starts tried (1 with keypoints)
  Sim3d target_from_reference;  // the similarity of step 1
  // RMS of the trimmed symmetric surface distances after step 1 and after step 2, and the RMS of
  // the reference keypoints' distances to the given target keypoints after step 1 (0 when
  // automatic); in target units.
  double alignment_rms = 0;
  double registration_rms = 0;
  double keypoint_rms = 0;
  int alignment_iterations = 0;  // ICP iterations of the winning start (and its refinement)
  int nicp_nodes = 0;            // of the deformation graph
  int nicp_steps = 0;            // stiffness steps run
  int nicp_solves = 0;           // sparse solves over all steps
  // Fraction of reference vertices with an accepted correspondence at the last solve.
  double nicp_inlier_fraction = 0;
  double edge_length = 0;     // the length unit of max_label_distance, target units
  double label_distance = 0;  // max_label_distance * edge_length
  // The reference keypoints7 carried by the registration, projected onto the target (also when
  // keypoints were given; then `keypoints7` of the descriptor are the given vertices instead).
  std::vector<SurfacePoint> projected_keypoints;
  // Per reference region (reference order): target vertices labelled; regions left empty are
  // not in the descriptor.
  std::vector<std::string> region_names;
  std::vector<size_t> region_sizes;
  size_t unlabelled_vertices = 0;  // target vertices in no region
};

struct TransferResult {
  Topology topology;
  TransferReport report;
};

// Transfers `reference_topology` (regions and keypoints7 on `reference`) onto `target`. `source`
// names the target in error messages ("neutral.obj"). Throws InputError (prefixed by `source`,
// or by "reference" for a problem of the reference) for meshes without triangles or with
// out-of-range indices, non-finite vertices, degenerate meshes (no area, all points on a line),
// a reference without keypoints7 or with a vertex count other than its descriptor's, and target
// keypoints that are not 7 distinct vertex ids < the target's vertex count, are degenerate
// (collinear, or a mirror image of the reference's, protocol 3.2) or do not fit the reference's
// keypoints by a similarity (RMS residual above a quarter of their spread: not in NoW order).
TransferResult TransferTopology(const TriangleMesh& reference, const Topology& reference_topology,
                                const TriangleMesh& target, const TransferOptions& options,
                                const std::string& source);

// The pieces, for tests and for callers that need only one.

struct SurfaceAlignment {
  Sim3d target_from_reference;
  double rms = 0;  // trimmed symmetric RMS surface distance, target units
  int iterations = 0;
  int starts = 0;
};

// Step 1 without keypoints: the best of the 48 starts (see the header comment).
SurfaceAlignment AlignAutomatically(const TriangleMesh& reference, const TriangleMesh& target,
                                    const std::string& source);

// Step 1 with keypoints: Umeyama fit of `reference_points` onto `target_points` (7 pairs), then
// the ICP refinement with the pairs held.
SurfaceAlignment AlignByKeypoints(const TriangleMesh& reference, const TriangleMesh& target,
                                  const std::vector<Eigen::Vector3d>& reference_points,
                                  const std::vector<Eigen::Vector3d>& target_points,
                                  const std::string& source);

struct NicpResult {
  std::vector<Eigen::Vector3d> vertices;  // the deformed reference, target frame
  int nodes = 0;                          // of the deformation graph
  int steps = 0, solves = 0;
  // Trimmed symmetric RMS surface distance of the smooth deformation (before the matched
  // vertices are moved onto the target), target units.
  double rms = 0;
  double inlier_fraction = 0;
  // Per reference vertex: in a connected component found absent from the target (fewer than
  // half its vertices matched; never the largest component). Such parts pass no labels.
  std::vector<char> absent;
};

// Step 2: deforms `reference_vertices` (already aligned, target frame; the reference's
// triangles) onto `target`. `landmarks` (reference surface points) are pulled towards
// `landmark_targets` (target frame) when non-empty.
NicpResult RegisterNonRigid(const std::vector<Eigen::Vector3d>& reference_vertices,
                            const std::vector<Triangle>& reference_triangles,
                            const TriangleMesh& target, const std::vector<SurfacePoint>& landmarks,
                            const std::vector<Eigen::Vector3d>& landmark_targets,
                            const TransferOptions& options);

// Intersection over union of two vertex sets (duplicates ignored); 1 when both are empty.
double VertexSetIoU(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b);

}  // namespace ssme
