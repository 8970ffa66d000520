#pragma once

// Primary-ray casting with Embree 3 for the surface sampling step of SSME (protocol 2.1).
//
// Rays live in VIEW space (core/camera.h): the camera frame for a pinhole camera, screen space
// (u, v, depth) for an orthographic one. A mesh is moved to view space once per frame and its
// Embree scene is built (or refitted, TrackedScene) there; barycentric coordinates are invariant
// under that affine map, so a hit in view space is the hit of protocol 2.1.
//   pinhole:       origin 0, direction (x', y', 1), (x', y') = undistort((u - cx)/fx, (v - cy)/fy);
//                  a pixel whose undistortion does not converge is a miss (protocol 2.6).
//   orthographic:  origin (u, v, zmin - 1), direction (0, 0, 1), zmin = the smallest view depth of
//                  the mesh, so every surface point lies in front of the origin.
// The nearest hit is taken, triangles are two-sided (Embree does not cull), tnear = 0.
// Embree reports hit.u, hit.v as the weights of the triangle's 2nd and 3rd vertex; the weights are
// b = (1 - u - v, u, v).

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"

namespace ssme {

// The sample grid of protocol 1: sample (a, b) sits at pixel (u, v) = (s a + (s-1)/2, s b +
// (s-1)/2), for all a, b with u <= W-1, v <= H-1.
struct SampleGrid {
  SampleGrid(int image_width, int image_height, int stride);
  int image_width = 0, image_height = 0;
  int stride = 1;
  int cols = 0, rows = 0;  // sample grid size
  double offset = 0;       // (s-1)/2
  double U(int a) const { return stride * a + offset; }
  double V(int b) const { return stride * b + offset; }
  size_t Index(int a, int b) const { return static_cast<size_t>(b) * cols + a; }
  size_t Size() const { return static_cast<size_t>(cols) * rows; }
};

// Half-open rectangle [a0, a1) x [b0, b1) of the sample grid.
struct SampleRect {
  int a0 = 0, a1 = 0, b0 = 0, b1 = 0;
  bool Empty() const { return a0 >= a1 || b0 >= b1; }
  bool Contains(int a, int b) const { return a >= a0 && a < a1 && b >= b0 && b < b1; }
  int64_t Area() const { return Empty() ? 0 : int64_t{a1 - a0} * (b1 - b0); }
};

inline constexpr uint32_t kNoHit = std::numeric_limits<uint32_t>::max();

// Nearest hit of one sample ray: triangle index (kNoHit for a miss) and Embree's (u, v).
struct RayHit {
  uint32_t prim = kNoHit;
  float u = 0, v = 0;
};

// A mesh in view space with its Embree scene. Build quality medium (SAH): per frame of bench_ssme
// it builds ~1 ms slower than low (Morton) and casts ~14% faster; high (spatial splits) casts no
// faster and builds 4x slower. Not copyable.
class ViewScene {
 public:
  // kRefit: the BVH may later be refitted to new positions of the same vertices (Refit). Embree
  // then builds a two-level structure (scene quality low, geometry quality refit) whose first build
  // is an SAH build as for kBuildOnly; bench_ssme casts as fast on it.
  enum class Updates { kBuildOnly, kRefit };
  ViewScene(const std::vector<Eigen::Vector3f>& view_vertices,
            const std::vector<Triangle>& triangles, Updates updates = Updates::kBuildOnly);
  ~ViewScene();
  ViewScene(const ViewScene&) = delete;
  ViewScene& operator=(const ViewScene&) = delete;

  // Moves the vertices to `view_vertices` (as many as at construction) and refits the BVH: its
  // boxes are recomputed, its tree is kept. The nearest hits are those of a scene built on
  // `view_vertices`, except where a ray meets two triangles at the same distance (a shared edge):
  // Embree keeps one of them in traversal order, which depends on the tree. Requires kRefit;
  // throws std::logic_error otherwise and std::invalid_argument on another vertex count.
  void Refit(const std::vector<Eigen::Vector3f>& view_vertices);

  void* handle() const { return scene_; }  // RTCScene
  bool empty() const { return empty_; }    // no vertices or no triangles: every ray misses
  // Bounds of the view-space vertices.
  const Eigen::Vector3d& min() const { return min_; }
  const Eigen::Vector3d& max() const { return max_; }
  // Box of (x/z, y/z) over the vertices; valid only if all_in_front() (every z > 0).
  bool all_in_front() const { return all_in_front_; }
  const Eigen::Vector2d& normalized_min() const { return nmin_; }
  const Eigen::Vector2d& normalized_max() const { return nmax_; }

 private:
  void SetBounds(const std::vector<Eigen::Vector3f>& view_vertices);

  void* scene_ = nullptr;
  void* geometry_ = nullptr;  // RTCGeometry, owned by the scene; kept for Refit
  size_t num_vertices_ = 0;
  bool refittable_ = false;
  bool empty_ = true;
  bool all_in_front_ = false;
  Eigen::Vector3d min_, max_;
  Eigen::Vector2d nmin_, nmax_;
};

// The scene of one mesh (fixed triangles, moving vertices) through a sequence: Update gives the
// scene of the next frame. A refit costs ~1/6 of an SAH build on bench_ssme's meshes and casts as
// fast, but its tree is the one built for an earlier frame, which suits that frame's shape: a
// tree built on a degenerate frame (a tracker's collapsed output, say) would make later casts slow,
// never wrong. So the scene is rebuilt on the first frame, when kRebuildFrames frames have passed
// since the last build, and when the vertices' bounding box has grown or shrunk by more than 2x
// along an axis since then; otherwise it is refitted.
class TrackedScene {
 public:
  static constexpr int kRebuildFrames = 16;
  // `triangles` must outlive the TrackedScene.
  explicit TrackedScene(const std::vector<Triangle>& triangles) : triangles_(triangles) {}
  const ViewScene& Update(const std::vector<Eigen::Vector3f>& view_vertices);
  int builds() const { return builds_; }
  int refits() const { return refits_; }

 private:
  const std::vector<Triangle>& triangles_;
  std::optional<ViewScene> scene_;
  Eigen::Vector3d built_extent_;  // of the vertices at the last build
  int since_build_ = 0;
  int builds_ = 0, refits_ = 0;
};

// Per sample pixel, the view direction (x', y') of a distorted pinhole camera (NaN where the
// undistortion fails). Rebuilt only when the intrinsics change (the GT camera is fixed).
class RayTable {
 public:
  // Returns the table for `camera` (distortion must be non-zero), recomputing it if the intrinsics
  // differ from the cached ones.
  const std::vector<Eigen::Vector2f>& Get(const PinholeCamera& camera, const SampleGrid& grid,
                                          int num_threads);

 private:
  std::array<double, 12> key_{};
  int key_cols_ = -1, key_rows_ = -1, key_stride_ = -1;
  std::vector<Eigen::Vector2f> table_;
};

struct CastStats {
  SampleRect rect;    // hits are written for every sample inside it; outside it every ray misses
  uint64_t rays = 0;  // rays given to Embree
};

// Casts the sample rays of `camera` against `scene` (whose vertices are in this camera's view
// space). Rays are cast only inside the projection of the mesh's bounds (pinhole: the box of the
// vertices' (x/z, y/z) when every vertex has z > 0, which bounds the projection of every triangle;
// otherwise the whole image; orthographic: the box of the vertices' (u, v)), widened by one pixel
// so float rounding in Embree cannot lose a hit. 8x8 tiles, each one coherent ray stream of four
// 16-ray SOA packets (rtcIntersectNM: Embree's stream API, like rtcIntersect1M, without its
// AOS-to-SOA copies), OpenMP over tiles, FTZ/DAZ on. `hits` must have grid.Size() entries;
// entries inside the returned rect are overwritten, others are left untouched.
CastStats CastRays(const ViewScene& scene, const Camera& camera, const SampleGrid& grid,
                   RayTable* ray_table, int num_threads, std::vector<RayHit>* hits);

// One mesh of a GT / prediction pair; `hits` must have grid.Size() entries.
struct CastTarget {
  const ViewScene* scene = nullptr;  // prediction only: nullptr if the frame has no prediction
  const Camera* camera = nullptr;
  RayTable* ray_table = nullptr;
  std::vector<RayHit>* hits = nullptr;
};
struct PairCastStats {
  CastStats gt, pred;
};

// The GT's and the prediction's rays of one frame. protocol 2.1 needs the prediction's hit only at
// the samples the GT hit, so the prediction's rays are cast exactly there:
//   gt:   as CastRays(gt).
//   pred: rect = (the rect CastRays(pred) would use) clipped to gt.rect (empty without a
//         prediction); inside it, a miss where the GT missed (or hit an unwanted triangle, see
//         below), else the prediction's nearest hit as CastRays computes it. Entries outside it
//         are left untouched.
// The casts share one loop over the GT's 8x8 tiles: a tile's GT rays are cast, then the
// prediction's rays at the tile's samples the GT hit, so the GT hits are read from the tile just
// cast rather than from memory.
// With `gt_triangles_wanted` (one entry per GT triangle), the prediction's rays are cast only at
// the samples whose GT hit lies on a triangle with a non-zero entry; the other samples of the rect
// get a prediction miss (the SSME uses this to skip GT pixels that belong to no region).
PairCastStats CastGtAndPrediction(const CastTarget& gt, const CastTarget& pred,
                                  const SampleGrid& grid, int num_threads,
                                  const uint8_t* gt_triangles_wanted = nullptr);

// CastGtAndPrediction a band of rows at a time, into the caller's storage for the band, so the
// caller can use a band's hits while they are in cache (the SSME casts a block of rows and
// evaluates it at once, with no frame-sized hit arrays). Made once per frame, before any parallel
// region (a distorted camera's RayTable may be rebuilt here, with `num_threads` threads); the
// CastTargets' hits are not used. Then CastRows may run on several threads at once for disjoint
// bands, each thread with its own Streams.
//
// Several predictions of one GT share its rays: with M prediction targets, each GT tile is cast
// once and then each prediction's rays at the tile's samples the GT hit, in the order of `preds`.
// Prediction m gets exactly the hits (and rays) a PairCast of the GT and prediction m alone gives:
// the same rect, the same rays in the same packets.
class PairCast {
 public:
  PairCast(const CastTarget& gt, const CastTarget& pred, const SampleGrid& grid, int num_threads,
           const uint8_t* gt_triangles_wanted = nullptr);
  PairCast(const CastTarget& gt, const std::vector<CastTarget>& preds, const SampleGrid& grid,
           int num_threads, const uint8_t* gt_triangles_wanted = nullptr);
  ~PairCast();
  PairCast(const PairCast&) = delete;
  PairCast& operator=(const PairCast&) = delete;

  size_t num_predictions() const;
  const SampleRect& gt_rect() const;  // as CastGtAndPrediction's
  // Prediction m's, as CastGtAndPrediction's (empty: no predicted rays).
  const SampleRect& pred_rect(size_t m = 0) const;

  class Streams;  // one thread's ray streams
  struct StreamsDeleter {
    void operator()(Streams* streams) const;
  };
  using StreamsPtr = std::unique_ptr<Streams, StreamsDeleter>;
  StreamsPtr NewStreams() const;

  // The casts of CastGtAndPrediction for the sample rows [row0, row1) of the GT rect, in 8x8
  // tiles from (gt_rect().a0, max(row0, gt_rect().b0)), with FTZ/DAZ on. Sample (a, b)'s hits
  // are written to gt_rows[(b - row0) * grid.cols + a] and likewise pred_rows[m] (unused if
  // pred_rect(m) is empty), for a inside the rects, as CastGtAndPrediction writes them. The rays
  // given to Embree are added to rays[0] (GT) and rays[1 + m] (prediction m).
  void CastRows(int row0, int row1, Streams* streams, RayHit* gt_rows, RayHit* const* pred_rows,
                uint64_t* rays) const;
  // The same with one prediction.
  void CastRows(int row0, int row1, Streams* streams, RayHit* gt_rows, RayHit* pred_rows,
                uint64_t rays[2]) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ssme
