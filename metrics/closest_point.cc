#include "metrics/closest_point.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <stdexcept>

#include "core/error.h"

namespace ssme {

// Named, not anonymous: ClosestPointIndex::Impl (external linkage) holds these types, and GCC
// warns about such fields (-Wsubobject-linkage) when this file is part of a unity build.
namespace closest_point_internal {

// A triangle with the quantities of the point-triangle routine that do not depend on p,
// computed once per triangle by exactly the expressions the routine would use (so the results
// are bitwise those of computing them per query).
struct alignas(64) PreparedTriangle {
  // The face-region shortcut reads the first 96 bytes only (two cache lines).
  Eigen::Vector3d a, ab, ac;
  // The inverse of the Gram matrix [ab.ab ab.ac; ab.ac ac.ac] (g00, g01, g11) for the face-region
  // shortcut below, used when `well_shaped`.
  double g00, g01, g11;
  Eigen::Vector3d b, c;
  bool degenerate, well_shaped;
};

struct VertexCloud {
  std::vector<Eigen::Vector3d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t idx, size_t dim) const { return points[idx][dim]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexCloud>,
                                        VertexCloud, 3, uint32_t>;

}  // namespace closest_point_internal
using closest_point_internal::KdTree;
using closest_point_internal::PreparedTriangle;
using closest_point_internal::VertexCloud;

namespace {

constexpr uint32_t kNoTriangle = std::numeric_limits<uint32_t>::max();

// Closest point of segment AB to p, as weights (1 - t, t) of A and B.
double SegmentParameter(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0)) return 0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

TrianglePoint DegenerateTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d* v[3] = {&a, &b, &c};
  TrianglePoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const int i = e, j = (e + 1) % 3;
    const double t = SegmentParameter(p, *v[i], *v[j]);
    const Eigen::Vector3d q = (1 - t) * *v[i] + t * *v[j];
    const double d2 = (p - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best.point = q;
      best.bary.setZero();
      best.bary[i] = 1 - t;
      best.bary[j] += t;
      static constexpr TriangleRegion kEdges[3] = {TriangleRegion::kEdgeAB, TriangleRegion::kEdgeBC,
                                                   TriangleRegion::kEdgeCA};
      static constexpr TriangleRegion kVerts[3] = {
          TriangleRegion::kVertexA, TriangleRegion::kVertexB, TriangleRegion::kVertexC};
      best.region = t == 0 ? kVerts[i] : t == 1 ? kVerts[j] : kEdges[e];
    }
  }
  return best;
}

}  // namespace

namespace {

// Ericson's tests for vertex X (= B or C) and then edge AX, in his order. The two calls are
// mirror images (B <-> C): ax = X - A, ay = the other edge from A, x_ap = ax . (p - A),
// y_ap = ay . (p - A), x_xp = ax . (p - X), y_xp = ay . (p - X); k = 1 for B, 2 for C. Sets
// *area (Ericson's vc for B, vb for C; the face test needs both) and returns true with *r
// filled if p is in one of the two regions.
bool VertexOrEdgeRegion(const Eigen::Vector3d& a, const Eigen::Vector3d& x,
                        const Eigen::Vector3d& ax, double x_ap, double y_ap, double x_xp,
                        double y_xp, int k, TriangleRegion vertex, TriangleRegion edge,
                        double* area, TrianglePoint* r) {
  if (x_xp >= 0 && y_xp <= x_xp) {
    r->point = x;
    r->bary.setZero();
    r->bary[k] = 1;
    r->region = vertex;
    return true;
  }
  *area = x_ap * y_xp - x_xp * y_ap;
  if (*area <= 0 && x_ap >= 0 && x_xp <= 0) {
    const double t = x_ap / (x_ap - x_xp);
    r->point = a + t * ax;
    r->bary.setZero();
    r->bary[0] = 1 - t;
    r->bary[k] = t;
    r->region = edge;
    return true;
  }
  return false;
}

PreparedTriangle Prepare(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c) {
  PreparedTriangle t{a, b - a, c - a, 0, 0, 0, b, c, false, false};
  // Near-zero area relative to the edges (sin^2 of the angle at A <= 1e-12): the face region is
  // meaningless and the closest point is that of the edges.
  const double aa = t.ab.squaredNorm(), cc = t.ac.squaredNorm();
  const double det = t.ab.cross(t.ac).squaredNorm();  // Gram determinant, without cancellation
  t.degenerate = det <= 1e-12 * aa * cc;
  // The shortcut's (v, w) lose ~1e-16 / sin^2(A) relative accuracy: only for sin^2(A) > 1e-6
  // (A > 0.06 degrees); slivers take Ericson's tests.
  t.well_shaped = det > 1e-6 * aa * cc;
  if (t.well_shaped) {
    t.g00 = cc / det;
    t.g01 = -t.ab.dot(t.ac) / det;
    t.g11 = aa / det;
  }
  return t;
}

// Ericson, Real-Time Collision Detection, 5.1.5 (ClosestPtPointTriangle), given
// d1 = ab . (p - a) and d2 = ac . (p - a). Out of line: the inlined caller handles the common
// face case.
[[gnu::noinline]] TrianglePoint EricsonRegions(const Eigen::Vector3d& p, const PreparedTriangle& t,
                                               double d1, double d2) {
  const Eigen::Vector3d &a = t.a, &b = t.b, &c = t.c, &ab = t.ab, &ac = t.ac;
  TrianglePoint r;
  if (d1 <= 0 && d2 <= 0) {
    r.point = a;
    r.bary = {1, 0, 0};
    r.region = TriangleRegion::kVertexA;
    return r;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  double vc, vb;
  if (VertexOrEdgeRegion(a, b, ab, d1, d2, d3, d4, 1, TriangleRegion::kVertexB,
                         TriangleRegion::kEdgeAB, &vc, &r)) {
    return r;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (VertexOrEdgeRegion(a, c, ac, d2, d1, d6, d5, 2, TriangleRegion::kVertexC,
                         TriangleRegion::kEdgeCA, &vb, &r)) {
    return r;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    r.point = b + w * (c - b);
    r.bary = {0, 1 - w, w};
    r.region = TriangleRegion::kEdgeBC;
    return r;
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  r.point = a + v * ab + w * ac;
  r.bary = {1 - v - w, v, w};
  r.region = TriangleRegion::kFace;
  return r;
}

// The routine of ClosestPointOnTriangle, inlined into the query loops.
[[gnu::always_inline]] inline TrianglePoint ClosestPointPrepared(const Eigen::Vector3d& p,
                                                                 const PreparedTriangle& t) {
  if (t.degenerate) return DegenerateTriangle(p, t.a, t.b, t.c);
  const Eigen::Vector3d ap = p - t.a;
  const double d1 = t.ab.dot(ap), d2 = t.ac.dot(ap);
  // The common case first (about 9 in 10 ICP queries, ~1/3 of the work of the region tests):
  // the orthogonal projection a + v ab + w ac, (v, w) = Gram^-1 (d1, d2), lies in the triangle,
  // so it is the closest point. It agrees with Ericson's face formula up to rounding; points
  // outside (or on the boundary) go through his region tests.
  if (t.well_shaped) {
    const double v = t.g00 * d1 + t.g01 * d2, w = t.g01 * d1 + t.g11 * d2;
    if (v > 0 && w > 0 && v + w < 1) {
      TrianglePoint r;
      r.point = t.a + v * t.ab + w * t.ac;
      r.bary = {1 - v - w, v, w};
      r.region = TriangleRegion::kFace;
      return r;
    }
  }
  return EricsonRegions(p, t, d1, d2);
}

}  // namespace

TrianglePoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return ClosestPointPrepared(p, Prepare(a, b, c));
}

namespace {

// One Embree device for the process: creating one per mesh would start a thread pool each time.
RTCDevice SharedDevice() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (d == nullptr) throw std::runtime_error("closest point: rtcNewDevice failed");
    return d;
  }();
  return device;
}

struct QueryState {
  // Per triangle (centroid, radius) of a sphere holding it: a cheap lower bound of the distance.
  QueryState(const std::vector<Eigen::Vector4d>& spheres_, const PreparedTriangle* prepared_,
             const Eigen::Vector3d& p_)
      : spheres(&spheres_), prepared(prepared_), p(p_), margin(1e-6 * p_.cwiseAbs().maxCoeff()) {}

  // One Embree point query of radius Radius(radius) around p with `callback`.
  void Run(RTCScene scene, double radius, RTCPointQueryFunction callback) {
    RTCPointQuery query;
    query.x = static_cast<float>(p.x());
    query.y = static_cast<float>(p.y());
    query.z = static_cast<float>(p.z());
    query.time = 0;
    query.radius = Radius(radius);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(scene, &query, &context, callback, this);
  }

  const std::vector<Eigen::Vector4d>* spheres;
  const PreparedTriangle* prepared;
  Eigen::Vector3d p;
  // Absolute radius margin for the float rounding of the query point; Radius adds that of the
  // BVH boxes within the radius.
  double margin;
  TrianglePoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  uint32_t best_triangle = kNoTriangle;

  // Tests triangle f; keeps the closer (ties: the smaller id). Returns the distance to f.
  double Visit(uint32_t f, Eigen::Vector3d* point = nullptr) {
    const TrianglePoint q = ClosestPointPrepared(p, prepared[f]);
    if (point != nullptr) *point = q.point;
    const double d2 = (p - q.point).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && f < best_triangle)) {
      best_d2 = d2;
      best = q;
      best_triangle = f;
    }
    return std::sqrt(d2);
  }
  // A search radius that still contains every triangle at distance <= d in exact arithmetic. A
  // box bound that the float rounding of a vertex moves past a point q within d of p is a
  // coordinate of magnitude <= |q| <= |p| + d, moved by <= 2^-24 of it: the margin is local, so
  // a far-away vertex elsewhere (a broken prediction) does not widen every query.
  float Radius(double d) const { return static_cast<float>(d * (1 + 1e-5 + 1e-6) + margin); }

  // QueryNear's collection: every triangle within `collect_radius` (exact), and the best.
  double collect_radius = -1;
  double direction_min = 0;  // the smallest distance with a usable gradient
  std::vector<ClosestPointIndex::NearTriangle>* collected = nullptr;
};

bool CollectCallback(RTCPointQueryFunctionArguments* args) {
  QueryState* state = static_cast<QueryState*>(args->userPtr);
  const Eigen::Vector4d& s = (*state->spheres)[args->primID];
  const double lower = (state->p - s.head<3>()).norm() - s[3];
  if (lower > state->collect_radius * (1 + 1e-9)) return false;
  Eigen::Vector3d q;
  const double d = state->Visit(args->primID, &q);
  if (d <= state->collect_radius) {
    // The unit gradient of dist(., triangle) at the centre, where it is well determined.
    // NaN (no usable gradient) makes the bound test false: the triangle is tested exactly.
    const bool has = d >= state->direction_min && state->prepared[args->primID].well_shaped;
    const Eigen::Vector3f direction =
        has ? Eigen::Vector3f(((state->p - q) / d).cast<float>())
            : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    state->collected->push_back({d, {direction.x(), direction.y(), direction.z()}, args->primID});
  }
  return false;
}

bool PointQueryCallback(RTCPointQueryFunctionArguments* args) {
  QueryState* state = static_cast<QueryState*>(args->userPtr);
  const Eigen::Vector4d& s = (*state->spheres)[args->primID];
  const double lower = (state->p - s.head<3>()).norm() - s[3];
  // Strictly farther than the best: cannot win, not even a tie. The slack covers rounding.
  if (lower > 0 && lower * lower > state->best_d2 * (1 + 1e-9)) return false;
  state->Visit(args->primID);
  const float radius = state->Radius(std::sqrt(state->best_d2));
  if (radius < args->query->radius) {
    args->query->radius = radius;
    return true;
  }
  return false;
}

// The diagonal of the box from the 1st to the 99th percentile of each coordinate (the whole box
// below 100 vertices).
double RobustDiagonal(const std::vector<Eigen::Vector3d>& vertices) {
  const size_t n = vertices.size();
  const size_t cut = n >= 100 ? n / 100 : 0;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::vector<double> values(n);
  for (int axis = 0; axis < 3; ++axis) {
    for (size_t i = 0; i < n; ++i) values[i] = vertices[i][axis];
    std::nth_element(values.begin(), values.begin() + cut, values.end());
    const double lo = values[cut];
    std::nth_element(values.begin(), values.begin() + (n - 1 - cut), values.end());
    size[axis] = values[n - 1 - cut] - lo;
  }
  return size.norm();
}

}  // namespace

struct ClosestPointIndex::Impl {
  RTCScene scene = nullptr;
  VertexCloud cloud;                   // the vertices used by a triangle
  std::vector<uint32_t> cloud_vertex;  // cloud index -> vertex id
  // The triangles around each vertex (CSR): vertex v's are ring[ring_begin[v] .. ring_begin[v+1]).
  std::vector<uint32_t> ring_begin, ring;
  std::vector<Eigen::Vector4d> spheres;
  std::vector<PreparedTriangle> prepared;
  std::unique_ptr<KdTree> kdtree;
  // The diagonal of the box holding the 1st to 99th percentile of the vertices' coordinates per
  // axis: the mesh's size, unmoved by a few far-away vertices, which must not make every query
  // of a frame slow.
  double diagonal = 0;
  double near_margin = 0;  // QueryNear's radius slack: 1e-3 of the diagonal

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

ClosestPointIndex::ClosestPointIndex(std::vector<Eigen::Vector3d> vertices,
                                     std::vector<Triangle> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)), impl_(new Impl) {
  if (triangles_.empty()) throw InputError("closest point: the mesh has no triangles");
  for (size_t i = 0; i < vertices_.size(); ++i) {
    if (!vertices_[i].allFinite()) {
      throw InputError(fmt::format("closest point: vertex {} is not finite", i));
    }
  }
  impl_->diagonal = RobustDiagonal(vertices_);
  impl_->near_margin = 1e-3 * impl_->diagonal;
  std::vector<char> used(vertices_.size(), 0);
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (uint32_t v : triangles_[f]) {
      if (v >= vertices_.size()) {
        throw InputError(
            fmt::format("closest point: triangle {} uses vertex {} of {}", f, v, vertices_.size()));
      }
      used[v] = 1;
    }
  }
  for (size_t i = 0; i < vertices_.size(); ++i) {
    if (used[i]) {
      impl_->cloud.points.push_back(vertices_[i]);
      impl_->cloud_vertex.push_back(static_cast<uint32_t>(i));
    }
  }
  impl_->prepared.reserve(triangles_.size());
  for (const Triangle& t : triangles_) {
    impl_->prepared.push_back(Prepare(vertices_[t[0]], vertices_[t[1]], vertices_[t[2]]));
  }
  impl_->spheres.resize(triangles_.size());
  for (size_t f = 0; f < triangles_.size(); ++f) {
    const Triangle& t = triangles_[f];
    const Eigen::Vector3d c = (vertices_[t[0]] + vertices_[t[1]] + vertices_[t[2]]) / 3;
    double r = 0;
    for (uint32_t v : t) r = std::max(r, (vertices_[v] - c).norm());
    impl_->spheres[f] << c, r * (1 + 1e-12);
  }
  impl_->ring_begin.assign(vertices_.size() + 1, 0);
  for (const Triangle& t : triangles_) {
    for (uint32_t v : t) ++impl_->ring_begin[v + 1];
  }
  for (size_t v = 0; v < vertices_.size(); ++v) impl_->ring_begin[v + 1] += impl_->ring_begin[v];
  impl_->ring.resize(3 * triangles_.size());
  {
    std::vector<uint32_t> fill(impl_->ring_begin.begin(), impl_->ring_begin.end() - 1);
    for (uint32_t f = 0; f < triangles_.size(); ++f) {
      for (uint32_t v : triangles_[f]) impl_->ring[fill[v]++] = f;
    }
  }
  impl_->kdtree =
      std::make_unique<KdTree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));

  RTCDevice device = SharedDevice();
  impl_->scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices_.size()));
  for (size_t i = 0; i < vertices_.size(); ++i) {
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(vertices_[i][k]);
  }
  uint32_t* ib = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), triangles_.size()));
  for (size_t f = 0; f < triangles_.size(); ++f) {
    for (int k = 0; k < 3; ++k) ib[3 * f + k] = triangles_[f][k];
  }
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_LOW);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl_->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    throw std::runtime_error("closest point: Embree failed to build the scene");
  }
}

ClosestPointIndex::~ClosestPointIndex() = default;

double ClosestPointIndex::SeedBound(const Eigen::Vector3d& p) const {
  uint32_t index = 0;
  double d2 = 0;
  impl_->kdtree->knnSearch(p.data(), 1, &index, &d2);
  // The distance to the nearest vertex bounds the distance to the surface; its triangles give a
  // much tighter bound (usually the answer), which keeps the BVH search local.
  double bound = std::sqrt(d2);
  const uint32_t v = impl_->cloud_vertex[index];
  for (uint32_t k = impl_->ring_begin[v]; k < impl_->ring_begin[v + 1]; ++k) {
    bound = std::min(bound, TriangleDistance(p, impl_->ring[k]));
  }
  return bound;
}

ClosestPoint ClosestPointIndex::Query(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  return QueryWithRadius(p, SeedBound(p));
}

ClosestPoint ClosestPointIndex::Query(const Eigen::Vector3d& p, uint32_t hint_triangle) const {
  if (hint_triangle >= triangles_.size()) {
    throw std::out_of_range(
        fmt::format("closest point: hint triangle {} of {}", hint_triangle, triangles_.size()));
  }
  return QueryWithRadius(p, TriangleDistance(p, hint_triangle));
}

double ClosestPointIndex::TriangleDistance(const Eigen::Vector3d& p, uint32_t f) const {
  return (p - ClosestPointPrepared(p, impl_->prepared[f]).point).norm();
}

ClosestPoint ClosestPointIndex::QueryNear(const Eigen::Vector3d& p, NearCache* cache) const {
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  double upper_bound;  // of dist(p, mesh)
  if (cache->radius >= 0) {
    // The ICP hot path, kept free of the general query machinery.
    const PreparedTriangle* prepared = impl_->prepared.data();
    uint32_t best_triangle = cache->last;
    TrianglePoint best = ClosestPointPrepared(p, prepared[best_triangle]);
    double best_d2 = (p - best.point).squaredNorm();
    double best_d = std::sqrt(best_d2);
    // Every triangle within best_d of p lies within moved + best_d of the centre, hence in the
    // list, if moved + best_d <= radius (tested squared, with the slack for rounding);
    // dist(p, g) >= dist(centre, g) - moved, so the scan, in ascending dist(centre, g), stops
    // at the first triangle that can neither be nearer than the best so far nor tie with it.
    const double room = cache->radius - best_d - cache->slack;
    const Eigen::Vector3d step = p - cache->centre;
    const double moved2 = step.squaredNorm();
    if (room >= 0 && moved2 <= room * room) {
      const double moved = std::sqrt(moved2);
      // Slack of the gradient bound: its error is ~2 |dq| + |dq| moved / dist(centre, g) for
      // an error dq of the closest point on g, which direction_min and well_shaped keep tiny,
      // plus 1e-7 moved for the float rounding of the gradient.
      const double gradient_slack = cache->slack + 1e-3 * moved + cache->gradient_floor;
      for (const NearTriangle& g : cache->triangles) {
        if (g.distance - moved > best_d + cache->slack) break;
        if (g.triangle == cache->last) continue;
        // dist(., g) is convex (g is): dist(p, g) >= dist(centre, g) + gradient . (p - centre).
        const double along =
            g.direction[0] * step.x() + g.direction[1] * step.y() + g.direction[2] * step.z();
        if (g.distance + along > best_d + gradient_slack) {
          continue;
        }
        const TrianglePoint q = ClosestPointPrepared(p, prepared[g.triangle]);
        const double d2 = (p - q.point).squaredNorm();
        if (d2 < best_d2 || (d2 == best_d2 && g.triangle < best_triangle)) {
          best_d2 = d2;
          best_d = std::sqrt(d2);
          best = q;
          best_triangle = g.triangle;
        }
      }
      cache->last = best_triangle;
      return {best.point, best_triangle, best.bary, best_d};
    }
    upper_bound = best_d;
  } else {
    upper_bound = SeedBound(p);
  }
  return RebuildNear(p, upper_bound, cache);
}

ClosestPoint ClosestPointIndex::RebuildNear(const Eigen::Vector3d& p, double upper_bound,
                                            NearCache* cache) const {
  // A ball query around p collecting every triangle within the new radius.
  QueryState state(impl_->spheres, impl_->prepared.data(), p);
  // The margin trades the rebuild rate against the ball size; 1e-3 of the diagonal is the
  // optimum on bench_chamfer (0.7e-3 to 3e-3 and radii growing with the drift cost more).
  cache->centre = p;
  cache->radius = upper_bound + impl_->near_margin;
  cache->triangles.clear();
  state.collect_radius = cache->radius;
  state.direction_min = 1e-6 * impl_->diagonal;
  state.collected = &cache->triangles;
  state.Run(impl_->scene, cache->radius, CollectCallback);
  // The magnitude of the coordinates the cached distances are computed from: the query's and
  // those of the collected triangles (a triangle reaching far away rounds at its own scale).
  double magnitude = p.cwiseAbs().maxCoeff() + cache->radius;
  for (const NearTriangle& g : cache->triangles) {
    const Eigen::Vector4d& sphere = impl_->spheres[g.triangle];
    magnitude = std::max(magnitude, sphere.head<3>().cwiseAbs().maxCoeff() + sphere[3]);
  }
  // Far above the rounding of distances between points of this magnitude (~1e-16 relative;
  // |p| <= |centre| + radius while the cache is used), far below any distance that matters.
  cache->slack = 1e-10 * magnitude;
  cache->gradient_floor = 1e-8 * magnitude;
  if (state.best_triangle == kNoTriangle ||
      state.best_d2 > upper_bound * upper_bound * (1 + 1e-9)) {
    // Not reached (the ball holds a triangle within upper_bound); never return a wrong answer.
    cache->radius = -1;
    return Query(p);
  }
  std::sort(cache->triangles.begin(), cache->triangles.end(),
            [](const NearTriangle& x, const NearTriangle& y) {
              return x.distance < y.distance ||
                     (x.distance == y.distance && x.triangle < y.triangle);
            });
  cache->last = state.best_triangle;
  return {state.best.point, state.best_triangle, state.best.bary, std::sqrt(state.best_d2)};
}

ClosestPoint ClosestPointIndex::QueryWithRadius(const Eigen::Vector3d& p,
                                                double upper_bound) const {
  if (!p.allFinite()) throw InputError("closest point: the query point is not finite");
  QueryState state(impl_->spheres, impl_->prepared.data(), p);
  state.Run(impl_->scene, upper_bound, PointQueryCallback);
  if (state.best_triangle == kNoTriangle) {
    // Not reached for a finite query (the radius bounds the distance); kept so that no input
    // can produce an unset answer.
    for (uint32_t f = 0; f < triangles_.size(); ++f) state.Visit(f);
  }
  ClosestPoint result;
  result.point = state.best.point;
  result.triangle = state.best_triangle;
  result.bary = state.best.bary;
  result.distance = std::sqrt(state.best_d2);
  return result;
}

}  // namespace ssme
