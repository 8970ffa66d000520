#pragma once

// Exact closest point on a triangle mesh (point-to-triangle, not point-to-vertex;
// protocol 3.3, 3.4).
//
// For a query p and mesh M = union of triangles T_f, returns q = argmin_{x in M} |p - x|, the
// triangle f containing q, barycentrics b with q = b0 A + b1 B + b2 C, and |p - q|. Distances are
// computed in double. Ties between triangles at the same distance go to the smallest triangle id,
// so the answer does not depend on the BVH traversal order or on the search radius seed.
//
// Search: Embree 3's rtcPointQuery over a BVH of the triangles (built with
// RTC_BUILD_QUALITY_LOW: 4x faster to build here, queries as fast), with our own point-triangle
// routine in the callback (Debian's Embree ships no closest-point helper). The initial radius is
// an upper bound of the distance: the distance to the nearest vertex used by a triangle
// (nanoflann KD-tree) and its triangles, or the distance to a hint triangle (e.g. the answer for
// a neighbouring point), inflated by a margin that covers the float rounding of the BVH.
// Candidates whose bounding sphere is strictly farther than the best so far are skipped before
// the exact test. QueryNear (the ICP loop) avoids the BVH for points that moved little.
// Cost (bench_chamfer, one core, shared machine): ~1.2 ms to index 10k triangles, ~0.7 us per
// fresh query, ~50 ns per QueryNear hit.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/mesh.h"

namespace ssme {

// Voronoi region of the triangle's closest point (Ericson, Real-Time Collision Detection, 5.1.5).
enum class TriangleRegion { kVertexA, kVertexB, kVertexC, kEdgeAB, kEdgeBC, kEdgeCA, kFace };

struct TrianglePoint {
  Eigen::Vector3d point;
  Eigen::Vector3d bary;  // weights of A, B, C; non-negative, sum 1
  TriangleRegion region = TriangleRegion::kFace;
};

// Closest point of triangle ABC to p. Ericson's region method, preceded by a shortcut for the
// common face case: if the orthogonal projection A + v AB + w AC of p onto the plane
// ((v, w) from the inverse Gram matrix of AB, AC) has v > 0, w > 0, v + w < 1, it is the answer
// (the same point as Ericson's face formula up to rounding, ~1e-16 relative); the shortcut is
// only taken when |AB x AC|^2 > 1e-6 |AB|^2 |AC|^2, where (v, w) are accurate. For a degenerate
// (zero-area, or near-zero relative to its edges: |AB x AC|^2 <= 1e-12 |AB|^2 |AC|^2) triangle
// the face region is meaningless, and the answer is the closest point of its three edges (a
// segment of zero length being its end point), which is exact for a segment or a point.
TrianglePoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct ClosestPoint {
  Eigen::Vector3d point;
  uint32_t triangle = 0;
  Eigen::Vector3d bary;  // on the triangle's vertices in their stored order
  double distance = 0;
};

// Immutable after construction; Query is thread-safe.
class ClosestPointIndex {
 public:
  // Throws InputError if there are no triangles, an index is out of range or a vertex is not
  // finite.
  ClosestPointIndex(std::vector<Eigen::Vector3d> vertices, std::vector<Triangle> triangles);
  ~ClosestPointIndex();
  ClosestPointIndex(const ClosestPointIndex&) = delete;
  ClosestPointIndex& operator=(const ClosestPointIndex&) = delete;

  ClosestPoint Query(const Eigen::Vector3d& p) const;
  // Same answer; seeds the radius with the distance to hint_triangle (must be a valid id).
  ClosestPoint Query(const Eigen::Vector3d& p, uint32_t hint_triangle) const;

  // A triangle, its exact distance from NearCache::centre and the unit gradient of the
  // distance to it there ((centre - closest point) / distance, in float; NaN where the
  // distance is too small for it to be accurate). 24 bytes: the lists stay in cache.
  struct NearTriangle {
    double distance;
    float direction[3];
    uint32_t triangle;
  };
  // Per-query-point state of QueryNear: a ball (centre, radius) around an earlier query and every
  // triangle within distance `radius` of the centre, ascending by (distance, id).
  struct NearCache {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = -1;         // < 0: empty
    double slack = 0;           // absolute allowance for rounding in the bound tests
    double gradient_floor = 0;  // and for the error of the cached gradients
    uint32_t last = 0;          // the triangle of the previous answer
    std::vector<NearTriangle> triangles;
  };
  // Same answer as Query(p) (exact, same tie rule), for a point that moves little between calls
  // (ICP). With u = dist(p, last) and m = |p - centre|: if m + u <= radius, every triangle within
  // u of p is in the list, and since dist(p, g) >= dist(centre, g) - m only its head (up to
  // dist(centre, g) - m > best so far) is tested, typically 1-2 triangles; otherwise the cache is
  // rebuilt around p with radius u + 1e-3 * (the mesh's diagonal, from the 1st to 99th
  // percentile of its coordinates, so that a few far-away vertices do not inflate it) by a ball
  // query.
  ClosestPoint QueryNear(const Eigen::Vector3d& p, NearCache* cache) const;

  const std::vector<Eigen::Vector3d>& Vertices() const { return vertices_; }
  const std::vector<Triangle>& Triangles() const { return triangles_; }

 private:
  ClosestPoint QueryWithRadius(const Eigen::Vector3d& p, double upper_bound) const;
  // QueryNear's cache miss: collects the triangles around p afresh.
  ClosestPoint RebuildNear(const Eigen::Vector3d& p, double upper_bound, NearCache* cache) const;
  double SeedBound(const Eigen::Vector3d& p) const;
  double TriangleDistance(const Eigen::Vector3d& p, uint32_t f) const;

  struct Impl;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Triangle> triangles_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ssme
